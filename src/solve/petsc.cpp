#include "solve/petsc.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>
#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#endif

#include "solve/petsc_calls.hpp"

namespace mfsoil::solve {
namespace {

// Under AddressSanitizer the allocations of PETSc's and MPI's start and end are hidden from
// LeakSanitizer: OpenMPI keeps them until exit by design, and many come from its plug-ins, which
// MPI_Finalize unloads before the leak check, so that no suppression by library name can match them
// (scripts/lsan.supp covers the rest).
#if defined(__SANITIZE_ADDRESS__)
struct HiddenFromLeakCheck {
  HiddenFromLeakCheck() { __lsan_disable(); }
  ~HiddenFromLeakCheck() { __lsan_enable(); }
};
#else
struct HiddenFromLeakCheck {};
#endif

struct Session {
  std::vector<std::string> words{"mfsoil"};  // argv for PetscInitialize: the program, then PETSc's options
  std::vector<char*> argv;                   // PETSc keeps a pointer to it
  bool started = false, finished = false;
  int rank = 0, ranks = 1;  // of PETSC_COMM_WORLD, known once started
  PetscLogEvent program_action = 0;
  PetscClassId class_id = 0;  // of the program's own events
  // The program's stages and events by name, each registered once (PETSc would register a name twice).
  std::map<std::string, PetscLogStage> stages;
  std::map<std::string, PetscLogEvent> events;
  std::string error;  // PETSc's message of the last error
  std::string session_dir;  // OpenMPI's private session directory base, if this process made one
  // Options of the scenarios' texts by (name, origin), and whether a solver used them.
  std::map<std::pair<std::string, std::string>, bool> given;
};
Session& session() {
  static Session s;
  return s;
}

// PETSc calls its error handler once where an error arises (PETSC_ERROR_INITIAL) and again in every
// caller it returns through; the first message says what went wrong.
PetscErrorCode record_error(MPI_Comm, int, const char* function, const char*, PetscErrorCode code,
                            PetscErrorType type, const char* message, void*) {
  if (type == PETSC_ERROR_INITIAL) {
    std::string text = message != nullptr ? message : "";
    if (text.empty()) {
      const char* generic = nullptr;
      PetscErrorMessage(code, &generic, nullptr);
      if (generic != nullptr) text = generic;
    }
    session().error = fmt::format("{} (in {})", text, function);
  }
  return code;
}

// solve::owned_rows of rank r of `size`.
Rows rows_of_rank(int r, int size, Eigen::Index rows, int block) {
  const Eigen::Index blocks = (rows + block - 1) / block, share = blocks / size, extra = blocks % size;
  const Eigen::Index first = r * share + std::min<Eigen::Index>(r, extra), count = share + (r < extra ? 1 : 0);
  return {std::min(block * first, rows), std::min(block * (first + count), rows)};
}

bool is_option(const char* word) {
  return word[0] == '-' && std::isalpha(static_cast<unsigned char>(word[1])) != 0 && word[2] != '\0';
}
bool is_value(const char* word) {
  return word[0] != '-' || std::isdigit(static_cast<unsigned char>(word[1])) != 0 || word[1] == '.';
}

// The names (without the dash) of the options nobody has used in a database.
std::vector<std::string> left(PetscOptions db) {
  PetscInt n = 0;
  char **names = nullptr, **values = nullptr;
  petsc::check(PetscOptionsLeftGet(db, &n, &names, &values));
  std::vector<std::string> out(names, names + n);
  petsc::check(PetscOptionsLeftRestore(db, &n, &names, &values));
  return out;
}

}  // namespace

std::vector<char*> take_petsc_options(int argc, char** argv) {
  std::vector<char*> own;
  Session& s = session();
  for (int k = 0; k < argc; ++k) {
    if (k == 0 || !is_option(argv[k])) {
      own.push_back(argv[k]);
      continue;
    }
    s.words.emplace_back(argv[k]);
    if (k + 1 < argc && is_value(argv[k + 1])) s.words.emplace_back(argv[++k]);
  }
  return own;
}

std::vector<std::string> unused_petsc_options() {
  Session& s = session();
  std::vector<std::string> out;
  if (s.finished) return out;
  if (!s.started) {
    for (std::size_t k = 1; k < s.words.size(); ++k)
      if (is_option(s.words[k].c_str())) out.push_back(s.words[k]);
  } else {
    for (const std::string& name : left(nullptr)) out.push_back("-" + name);
  }
  for (const auto& [key, used] : s.given)
    if (!used) out.push_back(fmt::format("-{} ({})", key.first, key.second));
  return out;
}

void finish_petsc() {
  Session& s = session();
  if (!s.started || s.finished) return;
  s.finished = true;
  {
    [[maybe_unused]] const HiddenFromLeakCheck hidden;
    PetscFinalize();
  }
  if (!s.session_dir.empty()) {
    std::error_code ignored;
    std::filesystem::remove_all(s.session_dir, ignored);
  }
}

bool under_mpirun() { return std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr || std::getenv("PMIX_RANK") != nullptr; }

void start_petsc_under_mpirun() {
  if (under_mpirun()) petsc::start();
}

int rank() {
  if (!session().started && under_mpirun()) petsc::start();
  return session().rank;
}

int ranks() {
  if (!session().started && under_mpirun()) petsc::start();
  return session().ranks;
}

void on_first_rank(const std::function<void()>& f) {
  if (ranks() == 1) return f();
  // What the first rank's f threw: 0 nothing, 1 std::invalid_argument, 2 any other std::exception.
  int kind = 0;
  std::string message;
  std::exception_ptr thrown;
  if (rank() == 0) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      kind = 1, message = e.what(), thrown = std::current_exception();
    } catch (const std::exception& e) {
      kind = 2, message = e.what(), thrown = std::current_exception();
    }
  }
  int length = static_cast<int>(message.size());
  MPI_Bcast(&kind, 1, MPI_INT, 0, PETSC_COMM_WORLD);
  if (kind == 0) return;
  MPI_Bcast(&length, 1, MPI_INT, 0, PETSC_COMM_WORLD);
  message.resize(static_cast<std::size_t>(length));
  MPI_Bcast(message.data(), length, MPI_CHAR, 0, PETSC_COMM_WORLD);
  if (thrown) std::rethrow_exception(thrown);
  if (kind == 1) throw std::invalid_argument(message);
  throw std::runtime_error(message);
}

Rows owned_rows(Eigen::Index rows, int block) { return rows_of_rank(rank(), ranks(), rows, block); }

void gather_on_all_ranks(std::span<double> values, int per_item, Rows mine) {
  if (ranks() == 1) return;
  const long long range[2] = {static_cast<long long>(mine.begin) * per_item,
                              static_cast<long long>(mine.end - mine.begin) * per_item};
  std::vector<long long> all(2 * static_cast<std::size_t>(ranks()));
  MPI_Allgather(range, 2, MPI_LONG_LONG, all.data(), 2, MPI_LONG_LONG, PETSC_COMM_WORLD);
  std::vector<int> displacements, counts;
  for (std::size_t r = 0; r < all.size(); r += 2) {
    displacements.push_back(static_cast<int>(all[r]));
    counts.push_back(static_cast<int>(all[r + 1]));
  }
  MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, values.data(), counts.data(), displacements.data(), MPI_DOUBLE,
                 PETSC_COMM_WORLD);
}

void sum_over_ranks(Eigen::VectorXd& values) {
  if (ranks() == 1) return;
  MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
}

void first_told_of_ranks(std::string& text, long& number) {
  if (ranks() == 1) return;
  int teller = text.empty() ? ranks() : rank();
  MPI_Allreduce(MPI_IN_PLACE, &teller, 1, MPI_INT, MPI_MIN, PETSC_COMM_WORLD);
  if (teller == ranks()) return;
  int length = static_cast<int>(text.size());
  MPI_Bcast(&length, 1, MPI_INT, teller, PETSC_COMM_WORLD);
  text.resize(static_cast<std::size_t>(length));
  MPI_Bcast(text.data(), length, MPI_CHAR, teller, PETSC_COMM_WORLD);
  MPI_Bcast(&number, 1, MPI_LONG, teller, PETSC_COMM_WORLD);
}

int largest_of_ranks(int value) {
  if (ranks() == 1) return value;
  int largest = value;
  MPI_Allreduce(&value, &largest, 1, MPI_INT, MPI_MAX, PETSC_COMM_WORLD);
  return largest;
}

void expect_same_on_all_ranks(int value, const std::string& what) {
  if (ranks() == 1) return;
  int low = value, high = value;
  MPI_Allreduce(&value, &low, 1, MPI_INT, MPI_MIN, PETSC_COMM_WORLD);
  MPI_Allreduce(&value, &high, 1, MPI_INT, MPI_MAX, PETSC_COMM_WORLD);
  if (low == high) return;
  if (rank() == 0) fmt::print(stderr, "mfsoil: failed: the ranks differ in {}; the run ends on every rank\n", what);
  std::fflush(stderr);
  MPI_Abort(PETSC_COMM_WORLD, 1);
}

void end_every_rank(const std::string& what) {
  fmt::print(stderr, "mfsoil: failed: rank {} of {}: {}; the run ends on every rank\n", rank(), ranks(), what);
  std::fflush(stderr);
  MPI_Abort(PETSC_COMM_WORLD, 1);
  std::_Exit(1);  // not reached: MPI_Abort ends the process
}

ProfiledStage::ProfiledStage(const char* name) {
  if (!petsc::running()) return;
  pushed_ = true;
  Session& s = session();
  auto found = s.stages.find(name);
  if (found == s.stages.end()) {
    PetscLogStage stage = 0;
    petsc::check(PetscLogStageRegister(name, &stage));
    found = s.stages.emplace(name, stage).first;
  }
  petsc::check(PetscLogStagePush(found->second));
}

ProfiledStage::~ProfiledStage() {
  if (pushed_ && petsc::running()) PetscLogStagePop();
}

ProfiledEvent::ProfiledEvent(const char* name) {
  if (!petsc::running()) return;
  Session& s = session();
  auto found = s.events.find(name);
  if (found == s.events.end()) {
    PetscLogEvent event = 0;
    petsc::check(PetscLogEventRegister(name, s.class_id, &event));
    found = s.events.emplace(name, event).first;
  }
  event_ = found->second;
  PetscLogEventBegin(event_, nullptr, nullptr, nullptr, nullptr);
}

ProfiledEvent::~ProfiledEvent() {
  if (event_ >= 0 && petsc::running()) PetscLogEventEnd(event_, nullptr, nullptr, nullptr, nullptr);
}

namespace petsc {

std::exception_ptr kept_from_callback() {
  std::exception_ptr thrown = std::current_exception();
  if (ranks() == 1) return thrown;
  try {
    std::rethrow_exception(thrown);
  } catch (const std::runtime_error&) {
    return thrown;
  } catch (const std::exception& e) {
    end_every_rank(e.what());
  } catch (...) {
    end_every_rank("an exception of unknown type");
  }
}

void start() {
  Session& s = session();
  if (s.started) {
    if (s.finished) throw std::logic_error("PETSc was used after finish_petsc");
    return;
  }
  s.started = true;
  // Not started by mpirun: one rank (MPI's singleton start). OpenMPI then starts no runtime daemon and
  // probes no network transport (0.14 s instead of 0.65 s here); what the environment sets wins.
  if (!under_mpirun()) {
    setenv("OMPI_MCA_ess_singleton_isolated", "1", 0);
    setenv("OMPI_MCA_pml", "ob1", 0);
    // Every singleton of a user shares the session directory /tmp/ompi.<host>.<uid>/jf.0, which the
    // first to finish removes while another may be creating it ("A call to mkdir was unable to create
    // the desired directory", orte_init failed: seen when tests ran side by side). A private base per
    // process, removed at the end, takes it out of the race.
    if (std::getenv("OMPI_MCA_orte_tmpdir_base") == nullptr) {
      const char* base = std::getenv("TMPDIR");
      std::string pattern = std::string(base != nullptr && *base != '\0' ? base : "/tmp") + "/mfsoil-mpi-XXXXXX";
      if (mkdtemp(pattern.data()) != nullptr) {
        s.session_dir = pattern;
        setenv("OMPI_MCA_orte_tmpdir_base", pattern.c_str(), 1);
      }
    }
  }
  for (std::string& w : s.words) s.argv.push_back(w.data());
  s.argv.push_back(nullptr);
  int argc = static_cast<int>(s.words.size());
  char** argv = s.argv.data();
  {
    [[maybe_unused]] const HiddenFromLeakCheck hidden;
    if (PetscInitialize(&argc, &argv, nullptr, nullptr) != 0) throw Failure("PETSc could not be started");
  }
  // The program's own handling of signals and errors: PETSc's signal handler would turn a crash into
  // its own abort (hiding the sanitizers' reports), its error handler prints a trace for what the
  // caller reports in one line.
  PetscPopSignalHandler();
  PetscPushErrorHandler(record_error, nullptr);
  PetscClassIdRegister("mfsoil", &s.class_id);
  PetscLogEventRegister("ProgramAction", s.class_id, &s.program_action);
  MPI_Comm_rank(PETSC_COMM_WORLD, &s.rank);
  MPI_Comm_size(PETSC_COMM_WORLD, &s.ranks);
  std::atexit(finish_petsc);
}

PetscLogEvent program_action_event() { return session().program_action; }

bool running() {
  const Session& s = session();
  return s.started && !s.finished;
}

void check(PetscErrorCode code) {
  if (code == 0) return;
  std::string message = std::move(session().error);
  session().error.clear();
  throw Failure(message.empty() ? fmt::format("PETSc error {}", code) : message);
}

void copy_in(const Eigen::VectorXd& from, Vec to) {
  PetscInt begin = 0, end = 0;
  check(VecGetOwnershipRange(to, &begin, &end));
  PetscScalar* v = nullptr;
  check(VecGetArray(to, &v));
  Eigen::Map<Eigen::VectorXd>(v, end - begin) = from.segment(begin, end - begin);
  check(VecRestoreArray(to, &v));
}
void copy_out(Vec from, Eigen::VectorXd& to) {
  PetscInt n = 0;
  check(VecGetSize(from, &n));
  const auto object = reinterpret_cast<PetscObject>(from);
  MPI_Comm comm = MPI_COMM_NULL;
  check(PetscObjectGetComm(object, &comm));
  int size = 1;
  MPI_Comm_size(comm, &size);
  Vec all = from;
  // Decided by the communicator, the same on every rank (a rank may own all rows, or none).
  if (size > 1) {  // distributed: every rank gathers the whole vector
    // The gather and its whole vector, made on the vector's first gather and kept with it (every rank
    // gathers the same vectors in the same order, so that all make it at once: it is collective).
    PetscObject kept = nullptr;
    check(PetscObjectQuery(object, "mfsoil_gather", &kept));
    if (kept == nullptr) {
      VecScatter made = nullptr;
      check(VecScatterCreateToAll(from, &made, &all));
      const PetscErrorCode code = PetscObjectCompose(object, "mfsoil_gather", reinterpret_cast<PetscObject>(made));
      const PetscErrorCode also = PetscObjectCompose(object, "mfsoil_gathered", reinterpret_cast<PetscObject>(all));
      VecScatterDestroy(&made);  // the vector keeps its own references
      VecDestroy(&all);
      check(code);
      check(also);
      check(PetscObjectQuery(object, "mfsoil_gather", &kept));
    }
    const auto gather = reinterpret_cast<VecScatter>(kept);
    check(PetscObjectQuery(object, "mfsoil_gathered", &kept));
    all = reinterpret_cast<Vec>(kept);
    check(VecScatterBegin(gather, from, all, INSERT_VALUES, SCATTER_FORWARD));
    check(VecScatterEnd(gather, from, all, INSERT_VALUES, SCATTER_FORWARD));
  }
  const PetscScalar* v = nullptr;
  check(VecGetArrayRead(all, &v));
  to = Eigen::Map<const Eigen::VectorXd>(v, n);
  check(VecRestoreArrayRead(all, &v));
}

Rows owned_range(MPI_Comm comm, PetscInt rows, int block) {
  int size = 1, r = 0;
  MPI_Comm_size(comm, &size);
  MPI_Comm_rank(comm, &r);
  return rows_of_rank(r, size, rows, block);
}

PetscInt owned_rows(MPI_Comm comm, PetscInt rows, int block) {
  const Rows owned = owned_range(comm, rows, block);
  return static_cast<PetscInt>(owned.end - owned.begin);
}

Vec new_vector(MPI_Comm comm, PetscInt rows, int block) {
  Vec v = nullptr;
  check(VecCreate(comm, &v));
  try {
    check(VecSetSizes(v, owned_rows(comm, rows, block), rows));
    check(VecSetBlockSize(v, block));
    check(VecSetType(v, VECSTANDARD));
  } catch (...) {
    VecDestroy(&v);
    throw;
  }
  return v;
}

std::vector<std::pair<std::string, std::string>> options_in_force() {
  char* all = nullptr;
  check(PetscOptionsGetAll(nullptr, &all));
  std::istringstream text(all);
  PetscFree(all);
  std::vector<std::pair<std::string, std::string>> out;
  for (std::string word; text >> word;) {
    if (is_option(word.c_str())) out.emplace_back(word.substr(1), "");
    else if (!out.empty() && is_value(word.c_str())) out.back().second = word;
  }
  return out;
}

Options::Options(const std::vector<OptionsText>& texts, bool with_command_line, bool count_usage)
    : count_usage_(count_usage) {
  start();
  check(PetscOptionsCreate(&db_));
  try {
    for (const OptionsText& t : texts) {
      if (!t.origin.empty()) {
        PetscOptions names = nullptr;
        check(PetscOptionsCreate(&names));
        const PetscErrorCode code = PetscOptionsInsertString(names, t.text.c_str());
        if (code == 0)
          for (const std::string& name : left(names)) given_.emplace_back(name, t.origin);
        PetscOptionsDestroy(&names);
        check(code);
      }
      check(PetscOptionsInsertString(db_, t.text.c_str()));
    }
    if (with_command_line) {
      // Everything PETSc read at its start: the command line, PETSC_OPTIONS, petscrc files.
      char* all = nullptr;
      check(PetscOptionsGetAll(nullptr, &all));
      const PetscErrorCode code = PetscOptionsInsertString(db_, all);
      PetscFree(all);
      check(code);
    }
  } catch (...) {
    PetscOptionsDestroy(&db_);
    throw;
  }
}

Options::~Options() {
  if (!running()) return;
  if (!count_usage_) {
    PetscOptionsDestroy(&db_);
    return;
  }
  // What this solver used of the program's options counts as used there, for unused_petsc_options.
  for (const std::string& name : left(nullptr)) {
    PetscBool used = PETSC_FALSE;
    PetscOptionsUsed(db_, name.c_str(), &used);
    if (used) {
      PetscBool found = PETSC_FALSE;
      PetscOptionsHasName(nullptr, nullptr, ("-" + name).c_str(), &found);
    }
  }
  for (const auto& [name, origin] : given_) {
    PetscBool used = PETSC_FALSE;
    PetscOptionsUsed(db_, name.c_str(), &used);
    bool& record = session().given[{name, origin}];
    record = record || used;
  }
  PetscOptionsDestroy(&db_);
}

Options::Scope::Scope(const Options& options) : options_(options) {
  if (options_.depth_ == 0) check(PetscOptionsPush(options_.db_));
  ++options_.depth_;
}
Options::Scope::~Scope() {
  if (--options_.depth_ == 0) PetscOptionsPop();
}

}  // namespace petsc
}  // namespace mfsoil::solve
