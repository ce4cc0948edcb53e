#include "io/output_folder.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>

namespace mfsoil::io {

namespace {

std::string holder_of(int fd) {
  char text[256] = {};
  const ssize_t n = ::pread(fd, text, sizeof text - 1, 0);
  std::string s(text, n > 0 ? static_cast<std::size_t>(n) : 0);
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  const auto space = s.find(' ');
  if (s.empty() || space == std::string::npos) return "a process not known";
  return fmt::format("process {} on host {}", s.substr(0, space), s.substr(space + 1));
}

}  // namespace

OutputFolder::OutputFolder(std::filesystem::path dir, const std::string& option) : dir_(std::move(dir)) {
  namespace fs = std::filesystem;
  const std::string name = fmt::format("{} '{}'", option, dir_.string());
  if (dir_.empty()) throw std::invalid_argument(option + " '': give the name of a folder");
  // The part of the path that exists must be folders; what does not exist is created (and noted, to be
  // removed again if nothing is written into it).
  for (fs::path p = dir_; !p.empty(); p = p.parent_path()) {
    std::error_code ec;
    const fs::file_status st = fs::status(p, ec);
    if (st.type() == fs::file_type::not_found) {
      created_.push_back(p);
      if (p == p.parent_path()) break;
      continue;
    }
    if (ec) throw std::invalid_argument(fmt::format("{}: cannot use '{}': {}", name, p.string(), ec.message()));
    if (!fs::is_directory(st))
      throw std::invalid_argument(p == dir_ ? fmt::format("{}: is a file, not a folder", name)
                                            : fmt::format("{}: '{}' is a file, not a folder", name, p.string()));
    break;
  }
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) {
    remove_created();
    throw std::invalid_argument(fmt::format("{}: cannot create the folder: {}", name, ec.message()));
  }
  const fs::path lock = dir_ / kLockFile;
  // Open and lock; a holder that removes the file between our open and our flock (as the destructor
  // does) leaves us a lock on a file no longer in the folder, so the lock must be on the file the
  // folder holds now.
  for (int attempt = 0;; ++attempt) {
    fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) {
      const int error = errno;
      remove_created();
      throw std::invalid_argument(fmt::format("{}: cannot write in the folder: {}", name, std::strerror(error)));
    }
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int error = errno;
      const std::string holder = error == EWOULDBLOCK ? holder_of(fd_) : "";
      ::close(fd_);
      fd_ = -1;
      remove_created();
      if (error == EWOULDBLOCK)
        throw std::invalid_argument(fmt::format("{}: another mfsoil run ({}) is writing in this folder; wait for it to end "
                                                "or choose another folder",
                                                name, holder));
      throw std::invalid_argument(fmt::format("{}: cannot lock '{}': {}", name, lock.string(), std::strerror(error)));
    }
    struct stat held {}, named {};
    if (::fstat(fd_, &held) == 0 && ::stat(lock.c_str(), &named) == 0 && held.st_ino == named.st_ino &&
        held.st_dev == named.st_dev)
      break;
    ::close(fd_);
    fd_ = -1;
    if (attempt == 100) {
      remove_created();
      throw std::invalid_argument(fmt::format("{}: the lock file '{}' keeps changing", name, lock.string()));
    }
  }
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0) std::strcpy(host, "unknown");
  const std::string text = fmt::format("{} {}\n", ::getpid(), host);
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size())) {
    const int error = errno;
    ::unlink(lock.c_str());
    ::close(fd_);
    fd_ = -1;
    remove_created();
    throw std::invalid_argument(fmt::format("{}: cannot write in the folder: {}", name, std::strerror(error)));
  }
}

OutputFolder::~OutputFolder() {
  if (fd_ >= 0) {
    ::unlink((dir_ / kLockFile).c_str());  // while still holding the lock: see the constructor
    ::close(fd_);
  }
  remove_created();
}

void OutputFolder::remove_created() const {
  for (const auto& p : created_) {
    std::error_code ec;
    std::filesystem::remove(p, ec);  // only if empty
  }
}

}  // namespace mfsoil::io
