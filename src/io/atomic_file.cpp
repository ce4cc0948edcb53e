#include "io/atomic_file.hpp"

#include <fmt/format.h>

#include <stdexcept>
#include <system_error>

namespace mfsoil::io {

void ensure_parent_directory(const std::filesystem::path& path) {
  const auto parent = path.parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot create folder '{}': {}", parent.string(), ec.message()));
}

AtomicFile::AtomicFile(std::filesystem::path path) : path_(std::move(path)), partial_(path_.string() + ".partial") {
  ensure_parent_directory(path_);
  out_.open(partial_, std::ios::binary | std::ios::trunc);
  if (!out_) throw std::runtime_error(fmt::format("cannot write '{}'", partial_.string()));
  out_.precision(17);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    std::filesystem::remove(partial_, ec);
  }
}

void AtomicFile::commit() {
  out_.flush();
  if (!out_) throw std::runtime_error(fmt::format("writing '{}' failed", partial_.string()));
  out_.close();
  std::error_code ec;
  std::filesystem::rename(partial_, path_, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot rename '{}' onto '{}': {}", partial_.string(), path_.string(), ec.message()));
  committed_ = true;
}

}  // namespace mfsoil::io
