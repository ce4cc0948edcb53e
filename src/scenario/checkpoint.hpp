// Checkpoints: everything a run needs to continue exactly where it stopped, in one binary file. Doubles
// are written bit for bit (the machine's byte order, checked on reading), so a restarted run repeats the
// uninterrupted one to the last bit. The scheme keeps its state in the cloud's named fields, which are
// part of the cloud, so a checkpoint of the cloud is a checkpoint of the scheme (scheme.hpp).
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "cloud/point_cloud.hpp"
#include "io/vtk_writer.hpp"

namespace mfsoil::scenario {

// What the run was started with: the config text as read and the command-line overrides, so that a
// restart rebuilds the same scenario without the original file.
struct RunInput {
  std::string config_name;  // the file name, for messages
  std::string config_text;
  std::vector<std::pair<std::string, std::string>> overrides;  // --set key=value (and --method) in order
};

// The run loop's own state besides the cloud.
struct RunState {
  long step = 0;           // accepted steps so far
  double time = 0;         // s
  int phase = 0;           // index of the current phase; the number of phases when the program is done
  double top = 0;          // x1 of the top plate, m
  double direction = -1;   // of the current phase: -1 plate moving down (compressing), +1 up
  double phase_from = 0;   // the phase's target quantity when it began (progress estimate)
  std::vector<std::vector<double>> rows;  // curves.csv so far, one row per accepted step (and step 0)
  std::vector<io::PvdEntry> fields;       // ParaView outputs so far
};

struct Checkpoint {
  RunInput input;
  RunState state;
  cloud::PointCloud cloud;
};

// Atomic (io::AtomicFile): a crash never leaves half a checkpoint.
void write_checkpoint(const std::filesystem::path& path, const Checkpoint& checkpoint);
// Throws std::invalid_argument naming the file for anything that is not a complete checkpoint.
Checkpoint read_checkpoint(const std::filesystem::path& path);

// <dir>/checkpoints/checkpoint_<step, 9 digits>.bin, and the one with the highest step in a run folder
// (std::invalid_argument if there is none).
std::filesystem::path checkpoint_path(const std::filesystem::path& run_dir, long step);
std::filesystem::path latest_checkpoint(const std::filesystem::path& run_dir);

}  // namespace mfsoil::scenario
