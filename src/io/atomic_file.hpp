// Output files appear complete or not at all: data goes to "<path>.partial", renamed onto <path> by
// commit(). A file that is destroyed without commit() (an error, an exception) is removed, so no
// result that looks complete is ever left behind by a failed run. Every failure names the file and the
// reason the system gave (e.g. "No space left on device").
#pragma once

#include <filesystem>
#include <memory>
#include <ostream>
#include <string>

namespace mfsoil::io {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path);  // throws std::runtime_error naming the path
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ostream& stream() { return out_; }
  void commit();  // flush, check the writes, rename onto the final path; throws on failure
  const std::filesystem::path& path() const { return path_; }

 private:
  class Buffer;
  std::filesystem::path path_, partial_;
  std::unique_ptr<Buffer> buffer_;
  std::ostream out_;
  bool committed_ = false;
};

// Creates the parent folder of path if needed; throws std::runtime_error naming it on failure.
void ensure_parent_directory(const std::filesystem::path& path);

}  // namespace mfsoil::io
