#include "io/point_file.hpp"

#include <fmt/format.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string_view>

namespace mfsoil::io {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::optional<double> parse_double(std::string_view s) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || s.empty()) return std::nullopt;
  return v;
}

std::string read_all(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(fmt::format("{}: cannot be read", path.string()));
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// ---- CSV ----

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) return out;
    start = comma + 1;
  }
}

PointFile read_csv(const std::filesystem::path& path) {
  const std::string text = read_all(path);
  PointFile f;
  f.path = path;
  std::array<std::size_t, 3> column{};
  std::size_t columns = 0;
  bool header = false;
  long number = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    std::string_view line = trim(std::string_view(text).substr(pos, end - pos));
    pos = end + 1;
    ++number;
    if (line.empty() || line.front() == '#') continue;
    const auto fail = [&](const std::string& why) {
      throw std::invalid_argument(fmt::format("{}:{}: {}", path.string(), number, why));
    };
    const std::vector<std::string_view> cells = split(line);
    if (!header) {
      std::array<bool, 3> found{};
      for (std::size_t k = 0; k < cells.size(); ++k) {
        std::string name = lower(std::string(cells[k]));
        if (name.size() >= 2 && name.front() == '"' && name.back() == '"') name = name.substr(1, name.size() - 2);
        for (std::size_t a = 0; a < 3; ++a)
          if (name == std::string(1, "xyz"[a])) {
            if (found[a]) fail(fmt::format("the header names column '{}' twice", name));
            found[a] = true;
            column[a] = k;
          }
      }
      if (!found[0] || !found[1] || !found[2])
        fail(fmt::format("the header '{}' must name the columns x, y and z", line));
      columns = cells.size();
      header = true;
      continue;
    }
    if (cells.size() != columns) fail(fmt::format("{} columns, the header has {}", cells.size(), columns));
    Vector3 x;
    for (std::size_t a = 0; a < 3; ++a) {
      const auto v = parse_double(cells[column[a]]);
      if (!v || !std::isfinite(*v)) fail(fmt::format("{} = '{}' is not a finite number", "xyz"[a], cells[column[a]]));
      x[static_cast<Eigen::Index>(a)] = *v;
    }
    f.points.push_back(x);
    f.lines.push_back(number);
  }
  if (!header) throw std::invalid_argument(fmt::format("{}: no header line naming the columns x, y and z", path.string()));
  if (f.points.empty()) throw std::invalid_argument(fmt::format("{}: no points after the header", path.string()));
  return f;
}

// ---- VTU ----

// One XML start tag of the file: its attributes and where its content begins and ends.
struct Tag {
  std::map<std::string, std::string> attributes;
  std::size_t begin = 0;         // the '<'
  std::size_t content = 0;       // after the '>'
  bool self_closing = false;
};

class VtuReader {
 public:
  explicit VtuReader(const std::filesystem::path& path) : path_(path), text_(read_all(path)) {
    // Appended raw data may hold any byte, '<' and '>' included: the XML ends at <AppendedData.
    appended_tag_ = text_.find("<AppendedData");
    xml_end_ = appended_tag_ == std::string::npos ? text_.size() : appended_tag_;
  }

  PointFile read() {
    const Tag file = tag("VTKFile", 0);
    const std::string type = attribute(file, "type", "");
    if (type != "UnstructuredGrid" && type != "PolyData")
      fail(file.begin, fmt::format("VTKFile type '{}': only UnstructuredGrid and PolyData files hold points", type));
    const std::string order = attribute(file, "byte_order", "LittleEndian");
    const bool little = std::endian::native == std::endian::little;
    if (order != (little ? "LittleEndian" : "BigEndian"))
      fail(file.begin, fmt::format("byte_order '{}' is not this machine's", order));
    const std::string header = attribute(file, "header_type", "UInt32");
    if (header != "UInt32" && header != "UInt64") fail(file.begin, fmt::format("header_type '{}' is not UInt32 or UInt64", header));
    header_bytes_ = header == "UInt64" ? 8 : 4;
    const std::string compressor = attribute(file, "compressor", "");
    if (!compressor.empty() && compressor != "vtkZLibDataCompressor")
      fail(file.begin, fmt::format("compressor '{}' is not supported (only vtkZLibDataCompressor)", compressor));
    compressed_ = !compressor.empty();

    const Tag piece = tag("Piece", file.content);
    if (text_.find("<Piece", piece.content) < xml_end_) fail(piece.begin, "more than one Piece: give one");
    const auto n = parse_double(attribute(piece, "NumberOfPoints", ""));
    if (!n || *n < 1 || *n != std::floor(*n)) fail(piece.begin, "NumberOfPoints must be a whole number >= 1");
    const auto count = static_cast<std::size_t>(*n);
    const Tag points = tag("Points", piece.content);
    const Tag array = tag("DataArray", points.content);
    const std::string value_type = attribute(array, "type", "");
    if (value_type != "Float64" && value_type != "Float32")
      fail(array.begin, fmt::format("the Points array is of type '{}'; Float32 or Float64 expected", value_type));
    if (attribute(array, "NumberOfComponents", "1") != "3") fail(array.begin, "the Points array must have 3 components");
    const std::size_t value_size = value_type == "Float64" ? 8 : 4;
    const std::size_t values = 3 * count;

    PointFile f;
    f.path = path_;
    f.points.resize(count);
    const std::string format = attribute(array, "format", "");
    std::vector<unsigned char> bytes;
    if (format == "ascii") {
      read_ascii(array, f.points);
      return f;
    }
    if (format == "binary") {
      const std::size_t end = text_.find("</DataArray>", array.content);
      bytes = decode_base64_array(std::string_view(text_).substr(array.content, end - array.content), array.begin);
    } else if (format == "appended") {
      bytes = appended_array(array);
    } else {
      fail(array.begin, fmt::format("DataArray format '{}' is not ascii, binary or appended", format));
    }
    if (bytes.size() != values * value_size)
      fail(array.begin, fmt::format("the Points array holds {} bytes; {} points of 3 x {} bytes need {}", bytes.size(), count,
                                    value_size, values * value_size));
    for (std::size_t k = 0; k < values; ++k) {
      double v;
      if (value_size == 8) {
        std::memcpy(&v, bytes.data() + 8 * k, 8);
      } else {
        float w;
        std::memcpy(&w, bytes.data() + 4 * k, 4);
        v = w;
      }
      f.points[k / 3][static_cast<Eigen::Index>(k % 3)] = v;
    }
    return f;
  }

 private:
  [[noreturn]] void fail(std::size_t offset, const std::string& why) const {
    const long line = 1 + std::count(text_.begin(), text_.begin() + static_cast<std::ptrdiff_t>(std::min(offset, text_.size())), '\n');
    throw std::invalid_argument(fmt::format("{}:{}: {}", path_.string(), line, why));
  }

  static std::string attribute(const Tag& t, const std::string& name, const std::string& fallback) {
    const auto it = t.attributes.find(name);
    return it == t.attributes.end() ? fallback : it->second;
  }

  // The first start tag <name ...> at or after `from` and before `limit` (by default the XML part), with
  // its attributes.
  Tag tag(const std::string& name, std::size_t from, std::size_t limit = std::string::npos) const {
    const std::size_t xml_end = limit == std::string::npos ? xml_end_ : limit;
    std::size_t at = from;
    for (;;) {
      at = text_.find("<" + name, at);
      if (at >= xml_end || at + 1 + name.size() >= text_.size()) fail(from, fmt::format("no <{}> element", name));
      const char next = text_[at + 1 + name.size()];
      if (std::isspace(static_cast<unsigned char>(next)) || next == '>' || next == '/') break;
      at += 1;
    }
    Tag t;
    t.begin = at;
    std::size_t p = at + 1 + name.size();
    for (;;) {
      while (p < xml_end && std::isspace(static_cast<unsigned char>(text_[p]))) ++p;
      if (p >= xml_end) fail(at, fmt::format("<{}> is not closed", name));
      if (text_[p] == '>') break;
      if (text_[p] == '/' && p + 1 < xml_end && text_[p + 1] == '>') {
        t.self_closing = true;
        ++p;
        break;
      }
      const std::size_t eq = text_.find('=', p);
      if (eq >= xml_end) fail(at, fmt::format("malformed attributes in <{}>", name));
      const std::string key(trim(std::string_view(text_).substr(p, eq - p)));
      std::size_t q = eq + 1;
      while (q < xml_end && std::isspace(static_cast<unsigned char>(text_[q]))) ++q;
      if (q >= xml_end || (text_[q] != '"' && text_[q] != '\'')) fail(at, fmt::format("attribute '{}' of <{}> is not quoted", key, name));
      const std::size_t close = text_.find(text_[q], q + 1);
      if (close >= xml_end) fail(at, fmt::format("attribute '{}' of <{}> is not closed", key, name));
      t.attributes[key] = text_.substr(q + 1, close - q - 1);
      p = close + 1;
    }
    t.content = p + 1;
    return t;
  }

  void read_ascii(const Tag& array, std::vector<Vector3>& points) const {
    const std::size_t end = text_.find("</DataArray>", array.content);
    if (end >= xml_end_) fail(array.begin, "the Points array is not closed");
    std::size_t p = array.content, k = 0;
    const std::size_t values = 3 * points.size();
    while (true) {
      while (p < end && std::isspace(static_cast<unsigned char>(text_[p]))) ++p;
      if (p >= end) break;
      std::size_t q = p;
      while (q < end && !std::isspace(static_cast<unsigned char>(text_[q]))) ++q;
      const auto v = parse_double(std::string_view(text_).substr(p, q - p));
      if (!v) fail(p, fmt::format("'{}' in the Points array is not a number", text_.substr(p, std::min<std::size_t>(q - p, 40))));
      if (k >= values) fail(p, fmt::format("the Points array holds more than the {} values of {} points", values, points.size()));
      points[k / 3][static_cast<Eigen::Index>(k % 3)] = *v;
      ++k;
      p = q;
    }
    if (k != values) fail(array.begin, fmt::format("the Points array holds {} values; {} points need {}", k, points.size(), values));
  }

  static int sextet(char c) {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  }

  // Base64 text without whitespace; each encoded block (a header, a data block) ends with its own
  // padding, so blocks are decoded one at a time: `chars` characters from `from`.
  std::vector<unsigned char> base64(std::string_view s, std::size_t from, std::size_t chars, std::size_t where) const {
    if (from + chars > s.size() || chars % 4 != 0) fail(where, "the base64 data is shorter than its header says");
    std::vector<unsigned char> out;
    out.reserve(chars / 4 * 3);
    for (std::size_t i = from; i < from + chars; i += 4) {
      int v[4];
      int pad = 0;
      for (int k = 0; k < 4; ++k) {
        const char c = s[i + static_cast<std::size_t>(k)];
        if (c == '=') {
          v[k] = 0;
          ++pad;
        } else if ((v[k] = sextet(c)) < 0 || pad > 0) {
          fail(where, fmt::format("'{}' is not base64", c));
        }
      }
      const unsigned word = static_cast<unsigned>(v[0]) << 18 | static_cast<unsigned>(v[1]) << 12 | static_cast<unsigned>(v[2]) << 6 | static_cast<unsigned>(v[3]);
      out.push_back(static_cast<unsigned char>(word >> 16));
      if (pad < 2) out.push_back(static_cast<unsigned char>(word >> 8));
      if (pad < 1) out.push_back(static_cast<unsigned char>(word));
    }
    return out;
  }
  static std::size_t base64_length(std::size_t bytes) { return (bytes + 2) / 3 * 4; }

  std::uint64_t word(const unsigned char* p) const {
    if (header_bytes_ == 8) {
      std::uint64_t v;
      std::memcpy(&v, p, 8);
      return v;
    }
    std::uint32_t v;
    std::memcpy(&v, p, 4);
    return v;
  }

  // The compressed header [blocks, block size, last block size, compressed sizes...] and its blocks.
  std::vector<unsigned char> inflate(const std::vector<std::uint64_t>& header, const unsigned char* data, std::size_t available,
                                     std::size_t where) const {
    if (header.size() < 3) fail(where, "the compressed header is cut short");
    const std::uint64_t blocks = header.at(0), block = header.at(1), last = header.at(2);
    std::vector<unsigned char> out;
    std::size_t offset = 0;
    for (std::uint64_t b = 0; b < blocks; ++b) {
      const std::uint64_t size = (b + 1 == blocks && last != 0) ? last : block;
      const std::uint64_t packed = header[3 + b];
      if (offset + packed > available) fail(where, "the compressed data is shorter than its header says");
      const std::size_t start = out.size();
      out.resize(start + size);
      uLongf length = static_cast<uLongf>(size);
      if (::uncompress(out.data() + start, &length, data + offset, static_cast<uLong>(packed)) != Z_OK || length != size)
        fail(where, fmt::format("zlib block {} of the Points array does not inflate to {} bytes", b, size));
      offset += packed;
    }
    return out;
  }

  std::vector<std::uint64_t> words(const std::vector<unsigned char>& bytes, std::size_t count) const {
    std::vector<std::uint64_t> out(count);
    for (std::size_t k = 0; k < count; ++k) out[k] = word(bytes.data() + k * header_bytes_);
    return out;
  }

  // Inline binary or appended base64: uncompressed, the header and the data are one base64 block;
  // compressed, the header is a block of its own, then the compressed data.
  std::vector<unsigned char> decode_base64_array(std::string_view raw, std::size_t where) const {
    std::string s;
    s.reserve(raw.size());
    for (const char c : raw)
      if (!std::isspace(static_cast<unsigned char>(c))) s.push_back(c);
    const std::size_t w = header_bytes_;
    if (!compressed_) {
      const std::uint64_t bytes = word(base64(s, 0, base64_length(w), where).data());
      if (bytes > s.size()) fail(where, "the base64 data is shorter than its header says");
      std::vector<unsigned char> all = base64(s, 0, base64_length(w + bytes), where);
      return {all.begin() + static_cast<std::ptrdiff_t>(w), all.begin() + static_cast<std::ptrdiff_t>(w + bytes)};
    }
    const std::uint64_t blocks = word(base64(s, 0, base64_length(3 * w), where).data());
    if (blocks > s.size()) fail(where, "the base64 data is shorter than its header says");
    const std::size_t header_chars = base64_length((3 + blocks) * w);
    const std::vector<std::uint64_t> header = words(base64(s, 0, header_chars, where), 3 + blocks);
    std::uint64_t packed = 0;
    for (std::uint64_t b = 0; b < blocks; ++b) packed += header[3 + b];
    const std::vector<unsigned char> data = base64(s, header_chars, base64_length(packed), where);
    return inflate(header, data.data(), data.size(), where);
  }

  std::vector<unsigned char> appended_array(const Tag& array) const {
    if (appended_tag_ == std::string::npos) fail(array.begin, "a DataArray is appended but the file has no AppendedData");
    const Tag appended = tag("AppendedData", appended_tag_, text_.size());  // it opens the binary part
    const std::string encoding = attribute(appended, "encoding", "");
    const std::size_t underscore = text_.find('_', appended.content);
    const std::size_t end = text_.rfind("</AppendedData>");
    if (underscore == std::string::npos || end == std::string::npos || end < underscore)
      fail(appended.begin, "the AppendedData section is malformed");
    const auto offset = parse_double(attribute(array, "offset", ""));
    if (!offset || *offset < 0) fail(array.begin, "an appended DataArray needs an offset");
    const std::size_t start = underscore + 1 + static_cast<std::size_t>(*offset);
    if (start > end) fail(array.begin, "the offset of the Points array lies beyond the AppendedData");
    if (encoding == "base64") return decode_base64_array(std::string_view(text_).substr(start, end - start), array.begin);
    if (encoding != "raw") fail(appended.begin, fmt::format("AppendedData encoding '{}' is not raw or base64", encoding));
    const auto* data = reinterpret_cast<const unsigned char*>(text_.data()) + start;
    const std::size_t available = end - start, w = header_bytes_;
    if (available < w) fail(array.begin, "the appended Points array is cut short");
    if (!compressed_) {
      const std::uint64_t bytes = word(data);
      if (w + bytes > available) fail(array.begin, "the appended Points array is cut short");
      return {data + w, data + w + bytes};
    }
    if (available < 3 * w) fail(array.begin, "the appended Points array is cut short");
    const std::uint64_t blocks = word(data);
    if (blocks > available / w || (3 + blocks) * w > available) fail(array.begin, "the appended Points array is cut short");
    std::vector<std::uint64_t> header(3 + blocks);
    for (std::size_t k = 0; k < header.size(); ++k) header[k] = word(data + k * w);
    const std::size_t skip = (3 + blocks) * w;
    return inflate(header, data + skip, available - skip, array.begin);
  }

  std::filesystem::path path_;
  std::string text_;
  std::size_t appended_tag_ = std::string::npos, xml_end_ = 0;
  std::size_t header_bytes_ = 4;
  bool compressed_ = false;
};

}  // namespace

std::string PointFile::where(std::size_t point) const {
  if (point < lines.size()) return fmt::format("{}:{}", path.string(), lines[point]);
  return path.string();
}

PointFile read_point_file(const std::filesystem::path& path) {
  const std::string ext = lower(path.extension().string());
  if (ext == ".csv") return read_csv(path);
  if (ext == ".vtu") return VtuReader(path).read();
  throw std::invalid_argument(fmt::format("{}: the extension must be .csv or .vtu", path.string()));
}

}  // namespace mfsoil::io
