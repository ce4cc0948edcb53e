#include "material/umat_runner.hpp"

#include <dlfcn.h>
#include <fmt/format.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

namespace mfsoil::umat {
namespace {

// The Abaqus/Standard UMAT: 37 arguments by reference and the hidden length of CMNAME (size_t since
// gfortran 8).
using UmatFunction = void (*)(double* stress, double* statev, double* ddsdde, double* sse, double* spd, double* scd,
                              double* rpl, double* ddsddt, double* drplde, double* drpldt, double* stran,
                              double* dstran, double* time, double* dtime, double* temp, double* dtemp,
                              double* predef, double* dpred, char* cmname, int* ndi, int* nshr, int* ntens,
                              int* nstatv, double* props, int* nprops, double* coords, double* drot, double* pnewdt,
                              double* celent, double* dfgrd0, double* dfgrd1, int* noel, int* npt, int* layer,
                              int* kspt, int* jstep, int* kinc, std::size_t cmname_length);

constexpr std::size_t kCmnameLength = 80;

// The library, loaded in this process.
class Loaded {
 public:
  explicit Loaded(const Library& library) : library_(library), props_(library.props) {
    if (!std::filesystem::exists(library.path))
      throw RunnerError(fmt::format("the library '{}' does not exist", library.path));
    handle_ = dlopen(library.path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle_) throw RunnerError(fmt::format("the library '{}' cannot be loaded: {}", library.path, dlerror()));
    dlerror();
    void* symbol = dlsym(handle_, "umat_");
    if (!symbol) {
      dlclose(handle_);
      throw RunnerError(fmt::format("the library '{}' exports no umat_ (a Fortran SUBROUTINE UMAT compiled by gfortran, "
                                    "or a C function umat_ with the same arguments)",
                                    library.path));
    }
    std::memcpy(&function_, &symbol, sizeof symbol);  // POSIX: a data pointer to dlsym's function
    cmname_ = library.cmname.substr(0, kCmnameLength);
    cmname_.resize(kCmnameLength, ' ');
    if (props_.empty()) props_.push_back(0.0);  // a valid address for NPROPS = 0
  }
  ~Loaded() { dlclose(handle_); }
  void* handle() const { return handle_; }
  Loaded(const Loaded&) = delete;
  Loaded& operator=(const Loaded&) = delete;

  void call(Frame& f, std::span<double> statev) {
    int ndi = 3, nshr = 3, ntens = 6, nstatv = library_.nstatv;
    int nprops = static_cast<int>(library_.props.size());
    double no_statev = 0.0;  // a valid address for NSTATV = 0
    function_(f.stress, statev.empty() ? &no_statev : statev.data(), f.ddsdde, &f.sse, &f.spd, &f.scd, &f.rpl,
              f.ddsddt, f.drplde, &f.drpldt, f.stran, f.dstran, f.time, &f.dtime, &f.temp, &f.dtemp, f.predef,
              f.dpred, cmname_.data(), &ndi, &nshr, &ntens, &nstatv, props_.data(), &nprops, f.coords, f.drot,
              &f.pnewdt, &f.celent, f.dfgrd0, f.dfgrd1, &f.noel, &f.npt, &f.layer, &f.kspt, f.jstep, &f.kinc,
              kCmnameLength);
  }

 private:
  const Library& library_;
  std::vector<double> props_;
  std::string cmname_;
  void* handle_ = nullptr;
  UmatFunction function_ = nullptr;
};

class InProcess final : public Runner {
 public:
  explicit InProcess(const Library& library) : library_(library), loaded_(library_) {}
  void call(Frame& frame, std::span<double> statev) override { loaded_.call(frame, statev); }

 private:
  Library library_;
  Loaded loaded_;
};

// ---- the worker process ----

// Every reply of the worker starts with one of these.
enum Status : std::int32_t { ok = 0, exited = 1, load_failed = 2 };

bool send_all(int fd, std::span<const iovec> parts) {
  std::vector<iovec> left(parts.begin(), parts.end());
  std::size_t first = 0;
  while (first < left.size()) {
    msghdr m{};
    m.msg_iov = left.data() + first;
    m.msg_iovlen = left.size() - first;
    const ssize_t n = sendmsg(fd, &m, MSG_NOSIGNAL);  // no SIGPIPE when the other side has gone
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    auto done = static_cast<std::size_t>(n);
    while (first < left.size() && done >= left[first].iov_len) done -= left[first++].iov_len;
    if (first < left.size()) {
      left[first].iov_base = static_cast<char*>(left[first].iov_base) + done;
      left[first].iov_len -= done;
    }
  }
  return true;
}

bool receive_all(int fd, void* data, std::size_t size) {
  auto* p = static_cast<char*>(data);
  while (size > 0) {
    const ssize_t n = recv(fd, p, size, MSG_WAITALL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

int worker_socket = -1;        // in the worker: for the exit handler
void* worker_library = nullptr;  // and the UMAT's library, whose gfortran units it flushes

// A UMAT that calls exit() (gfortran's STOP does) runs the handlers the worker inherited from mfsoil
// (MPI_Finalize, destructors of mfsoil's statics). This one, registered last, runs first: it tells
// mfsoil the exit status and leaves at once.
extern "C" void worker_exiting(int status, void*) {
  // What a Fortran UMAT wrote before it stopped may still sit in a unit's buffer: gfortran's FLUSH of
  // every unit, if the library brought gfortran's runtime.
  if (void* flush = worker_library ? dlsym(worker_library, "_gfortran_flush_i4") : nullptr) {
    void (*flush_all)(int*) = nullptr;
    std::memcpy(&flush_all, &flush, sizeof flush);
    flush_all(nullptr);
  }
  const std::int32_t reply[2] = {exited, status};
  (void)!send(worker_socket, reply, sizeof reply, MSG_NOSIGNAL);
  _exit(status);
}

[[noreturn]] void serve(const Library& library, int socket, int output, pid_t parent) {
  // The UMAT's output goes to `output`, read by mfsoil when the UMAT fails; mfsoil's Ctrl-C ends the run
  // after its step, not the worker in the middle of it; a crash kills the worker by its signal (not a
  // handler inherited from mfsoil or a sanitizer); the worker ends with mfsoil.
  dup2(output, STDOUT_FILENO);
  dup2(output, STDERR_FILENO);
  if (socket != 3) {
    dup2(socket, 3);
    socket = 3;
  }
  close_range(4, ~0U, 0);  // no lock or file of mfsoil's is held by the worker
  for (const int s : {SIGINT, SIGTERM}) std::signal(s, SIG_IGN);
  for (const int s : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) std::signal(s, SIG_DFL);
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (getppid() != parent) _exit(0);
  worker_socket = socket;
  on_exit(worker_exiting, nullptr);
  // Unbuffered, so that what a C UMAT prints before it crashes is there to be quoted (gfortran's units
  // are flushed by the exit handler).
  std::setvbuf(stdout, nullptr, _IONBF, 0);

  std::unique_ptr<Loaded> loaded;
  try {
    loaded = std::make_unique<Loaded>(library);
  } catch (const RunnerError& e) {
    const Status s = load_failed;
    const std::string what = e.what();
    const auto length = static_cast<std::int32_t>(what.size());
    const iovec parts[] = {{const_cast<Status*>(&s), sizeof s},
                           {const_cast<std::int32_t*>(&length), sizeof length},
                           {const_cast<char*>(what.data()), what.size()}};
    send_all(socket, parts);
    _exit(0);
  }
  worker_library = loaded->handle();
  const Status hello = ok;
  if (send(socket, &hello, sizeof hello, MSG_NOSIGNAL) != sizeof hello) _exit(0);
  Frame frame;
  std::vector<double> statev(static_cast<std::size_t>(library.nstatv));
  while (receive_all(socket, &frame, sizeof frame) &&
         receive_all(socket, statev.data(), statev.size() * sizeof(double))) {
    loaded->call(frame, statev);
    const Status s = ok;
    const iovec parts[] = {{const_cast<Status*>(&s), sizeof s},
                           {&frame, sizeof frame},
                           {statev.data(), statev.size() * sizeof(double)}};
    if (!send_all(socket, parts)) break;
  }
  _exit(0);  // mfsoil closed the socket
}

class Worker final : public Runner {
 public:
  explicit Worker(const Library& library) : library_(library) {
    int sockets[2];
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sockets) != 0)
      throw RunnerError(fmt::format("cannot start the UMAT's worker process: {}", std::strerror(errno)));
    output_ = memfd_create("mfsoil-umat-output", MFD_CLOEXEC);
    std::fflush(nullptr);  // the worker inherits no unwritten output of mfsoil's
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ < 0) throw RunnerError(fmt::format("cannot start the UMAT's worker process: {}", std::strerror(errno)));
    if (pid_ == 0) {
      close(sockets[0]);
      serve(library_, sockets[1], output_, parent);
    }
    close(sockets[1]);
    socket_ = sockets[0];
    Status hello = exited;
    if (!receive_all(socket_, &hello, sizeof hello) || hello == exited)
      throw RunnerError(death("while loading the library", hello == exited));
    if (hello == load_failed) {
      std::int32_t length = 0;
      std::string what;
      if (receive_all(socket_, &length, sizeof length)) {
        what.resize(static_cast<std::size_t>(std::max(0, length)));
        receive_all(socket_, what.data(), what.size());
      }
      reap();
      throw RunnerError(what);
    }
  }
  ~Worker() override {
    close(socket_);
    reap();
    if (output_ >= 0) close(output_);
  }
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;

  void call(Frame& frame, std::span<double> statev) override {
    if (!gone_.empty()) throw RunnerError(gone_);
    const iovec parts[] = {{&frame, sizeof frame}, {statev.data(), statev.size() * sizeof(double)}};
    Status status = exited;
    if (!send_all(socket_, parts) || !receive_all(socket_, &status, sizeof status) || status != ok ||
        !receive_all(socket_, &frame, sizeof frame) ||
        !receive_all(socket_, statev.data(), statev.size() * sizeof(double))) {
      gone_ = death("in the call", status == exited);
      throw RunnerError(gone_);
    }
    // What the UMAT prints in normal operation is not kept for long: the file is emptied now and
    // then, while the worker waits for the next call.
    if (++calls_ % 4096 == 0) {
      struct stat st {};
      if (fstat(output_, &st) == 0 && st.st_size > (1 << 20)) {
        (void)!ftruncate(output_, 0);
        lseek(output_, 0, SEEK_SET);
      }
    }
  }

 private:
  // Why the worker ended: its exit status (sent by the exit handler when the UMAT called exit(), else
  // from waitpid) or its signal, and the last lines it printed.
  std::string death(const char* when, bool called_exit) {
    std::int32_t code = 0;
    const bool told = called_exit && receive_all(socket_, &code, sizeof code);
    std::string how = "the UMAT's worker process ended";
    int st = 0;
    if (pid_ > 0 && waitpid(pid_, &st, 0) == pid_) {
      pid_ = -1;
      if (WIFSIGNALED(st))
        how = fmt::format("the UMAT's worker process was killed by signal {} ({})", WTERMSIG(st), strsignal(WTERMSIG(st)));
      else if (WIFEXITED(st))
        code = told ? code : WEXITSTATUS(st);
    }
    if (how == "the UMAT's worker process ended")
      how = fmt::format("the UMAT's worker process ended with exit status {} (a Fortran STOP or a call of exit)", code);
    const std::string last = last_output_line();
    return fmt::format("{} {}{}", how, when, last.empty() ? "" : fmt::format("; its last output: '{}'", last));
  }

  // The last two lines the worker printed (a UMAT's message and gfortran's "STOP 1", say), joined.
  std::string last_output_line() const {
    struct stat st {};
    if (output_ < 0 || fstat(output_, &st) != 0 || st.st_size == 0) return "";
    const off_t from = std::max<off_t>(0, st.st_size - 4096);
    std::string text(static_cast<std::size_t>(st.st_size - from), '\0');
    const ssize_t n = pread(output_, text.data(), text.size(), from);
    text.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
    std::vector<std::string> lines;
    std::size_t begin = 0;
    while (begin < text.size()) {
      std::size_t end = text.find('\n', begin);
      if (end == std::string::npos) end = text.size();
      const std::string line = text.substr(begin, end - begin);
      const auto first = line.find_first_not_of(" \t\r");
      if (first != std::string::npos) lines.push_back(line.substr(first, line.find_last_not_of(" \t\r") - first + 1));
      begin = end + 1;
    }
    if (lines.size() > 2) lines.erase(lines.begin(), lines.end() - 2);
    std::string joined;
    for (const std::string& l : lines) joined += (joined.empty() ? "" : " / ") + l;
    if (joined.size() > 300) joined = joined.substr(0, 300) + "...";
    return joined;
  }

  void reap() {
    if (pid_ > 0) waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }

  Library library_;
  pid_t pid_ = -1;
  int socket_ = -1;
  int output_ = -1;
  long calls_ = 0;
  std::string gone_;  // the message of a worker that has ended: every later call fails with it
};

}  // namespace

std::unique_ptr<Runner> make_runner(const Library& library, const std::string& isolation) {
  if (isolation == "none") return std::make_unique<InProcess>(library);
  if (isolation == "process") return std::make_unique<Worker>(library);
  throw std::invalid_argument(fmt::format("UMAT isolation '{}': must be \"process\" or \"none\"", isolation));
}

}  // namespace mfsoil::umat
