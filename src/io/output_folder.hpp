// The output folder of a run, held by one process at a time. It is created if needed (with the folders
// above it), and a lock is taken in it: the file `mfsoil.lock`, locked with flock(2) and holding the
// process id and host of its holder. The kernel releases a flock when its process ends however it ends,
// so the lock of a process that was killed is stale by itself and the next run takes it over; a second
// run in a folder that is held is refused with the holder named. On destruction the lock is released
// and the lock file removed, and the folders it created are removed again if they are still empty (a
// run refused for bad input leaves no empty folder behind).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace mfsoil::io {

class OutputFolder {
 public:
  // option: the command-line option that named the folder ("--out", "--restart"), for the messages.
  // Throws std::invalid_argument, one line naming the option and the folder, for an empty name, a path
  // that is or runs through a file, a folder that cannot be created or written (with the system's
  // reason), and a folder another run holds (with its process id and host).
  OutputFolder(std::filesystem::path dir, const std::string& option);
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  const std::filesystem::path& path() const { return dir_; }
  static constexpr const char* kLockFile = "mfsoil.lock";

 private:
  void remove_created() const;
  std::filesystem::path dir_;
  std::vector<std::filesystem::path> created_;  // innermost first
  int fd_ = -1;
};

}  // namespace mfsoil::io
