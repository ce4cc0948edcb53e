// The build's paths for the tests and benchmarks (MFSOIL_BIN, MFSOIL_SOURCE_DIR, MFSOIL_UMAT_DIR, which
// CMake defines as calls of these functions; the file is included on the command line). Found when the
// program runs, from where its executable lies in the build folder, rather than compiled in: a compiled-in
// path differs from one clone of the repository to the next, and ccache could then not reuse any test's
// object file between clones (the test command's builds took most of CI's time).
#pragma once

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace mfsoil::build_paths {

// The build folder: the nearest folder above the running executable that holds CMakeCache.txt.
inline const std::filesystem::path& build_dir() {
  static const std::filesystem::path dir = [] {
    std::filesystem::path at = std::filesystem::read_symlink("/proc/self/exe").parent_path();
    for (; !at.empty() && at != at.root_path(); at = at.parent_path())
      if (std::filesystem::exists(at / "CMakeCache.txt")) return at;
    std::fputs("build_paths: no CMakeCache.txt above the executable\n", stderr);
    std::abort();
  }();
  return dir;
}

inline const char* bin() {
  static const std::string path = (build_dir() / "src/app/mfsoil").string();
  return path.c_str();
}

inline const char* umat_dir() {
  static const std::string path = (build_dir() / "umat").string();
  return path.c_str();
}

// CMAKE_HOME_DIRECTORY of the build's cache: the source tree it was configured from.
inline const char* source_dir() {
  static const std::string path = [] {
    std::ifstream cache(build_dir() / "CMakeCache.txt");
    const std::string key = "CMAKE_HOME_DIRECTORY:INTERNAL=";
    for (std::string line; std::getline(cache, line);)
      if (line.rfind(key, 0) == 0) return line.substr(key.size());
    std::fputs("build_paths: no CMAKE_HOME_DIRECTORY in CMakeCache.txt\n", stderr);
    std::abort();
  }();
  return path.c_str();
}

}  // namespace mfsoil::build_paths
