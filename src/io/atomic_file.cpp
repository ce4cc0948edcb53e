#include "io/atomic_file.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <streambuf>
#include <system_error>

namespace mfsoil::io {

// A stream buffer on a file descriptor that keeps the errno of the first failed write: std::ofstream
// reports only that a write failed, not why (a full disk, a file size limit, a quota).
class AtomicFile::Buffer : public std::streambuf {
 public:
  explicit Buffer(int fd) : fd_(fd) { setp(data_, data_ + sizeof data_); }
  ~Buffer() override { close(); }
  int error() const { return error_; }
  // Closes the descriptor; false (and error() set) if the system reports a failure.
  bool close() {
    if (fd_ < 0) return error_ == 0;
    if (::close(fd_) != 0 && error_ == 0) error_ = errno;
    fd_ = -1;
    return error_ == 0;
  }

 protected:
  int_type overflow(int_type ch) override {
    if (!drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(ch, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(ch);
      pbump(1);
    }
    return traits_type::not_eof(ch);
  }
  int sync() override { return drain() ? 0 : -1; }

 private:
  bool drain() {
    const char* p = pbase();
    auto n = static_cast<std::size_t>(pptr() - pbase());
    while (n > 0 && error_ == 0) {
      const ssize_t w = ::write(fd_, p, n);
      if (w < 0) {
        if (errno != EINTR) error_ = errno;
        continue;
      }
      p += w;
      n -= static_cast<std::size_t>(w);
    }
    setp(data_, data_ + sizeof data_);
    return error_ == 0;
  }
  int fd_;
  int error_ = 0;
  char data_[1 << 16];
};

void ensure_parent_directory(const std::filesystem::path& path) {
  const auto parent = path.parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot create folder '{}': {}", parent.string(), ec.message()));
}

AtomicFile::AtomicFile(std::filesystem::path path)
    : path_(std::move(path)), partial_(path_.string() + ".partial"), out_(nullptr) {
  ensure_parent_directory(path_);
  const int fd = ::open(partial_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(fmt::format("cannot write '{}': {}", partial_.string(), std::strerror(errno)));
  buffer_ = std::make_unique<Buffer>(fd);
  out_.rdbuf(buffer_.get());
  out_.precision(17);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.rdbuf(nullptr);
    buffer_.reset();
    std::error_code ec;
    std::filesystem::remove(partial_, ec);
  }
}

void AtomicFile::commit() {
  out_.flush();
  if (!buffer_->close() || !out_) {
    const int error = buffer_->error();
    throw std::runtime_error(fmt::format("writing '{}' failed: {}", partial_.string(),
                                         error ? std::strerror(error) : "the stream reported an error"));
  }
  std::error_code ec;
  std::filesystem::rename(partial_, path_, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot rename '{}' onto '{}': {}", partial_.string(), path_.string(), ec.message()));
  committed_ = true;
}

}  // namespace mfsoil::io
