#include "tests/support/rotsyncd_process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "absl/status/status.h"

extern char** environ;

namespace rotsync::testing {
namespace {

using Clock = std::chrono::steady_clock;

std::string errno_text(const char* what) {
  return std::string(what) + ": " + std::strerror(errno);
}

int remaining_ms(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
      deadline - Clock::now());
  return left.count() <= 0 ? 0 : static_cast<int>(left.count());
}

ExitStatus decode(int wait_status) {
  ExitStatus s;
  if (WIFEXITED(wait_status)) {
    s.exited = true;
    s.code = WEXITSTATUS(wait_status);
  } else if (WIFSIGNALED(wait_status)) {
    s.signal = WTERMSIG(wait_status);
  }
  return s;
}

// Closes an fd when it goes out of scope (error paths of start()).
struct FdGuard {
  int fd = -1;
  ~FdGuard() {
    if (fd >= 0) ::close(fd);
  }
  int release() {
    const int f = fd;
    fd = -1;
    return f;
  }
};

}  // namespace

std::string default_rotsyncd_path() {
  // The environment wins so that a test binary can be pointed at another
  // build's server by hand.
  if (const char* env = std::getenv("ROTSYNCD_PATH"); env && *env) return env;
#ifdef ROTSYNCD_PATH
  return ROTSYNCD_PATH;
#else
  return {};
#endif
}

std::string ExitStatus::to_string() const {
  if (exited) return "exit status " + std::to_string(code);
  std::string s = "killed by signal " + std::to_string(signal);
  if (timed_out) s += " (did not exit in time)";
  return s;
}

absl::StatusOr<std::unique_ptr<RotsyncdProcess>> RotsyncdProcess::start(
    RotsyncdOptions options) {
  if (options.binary.empty()) {
    return absl::FailedPreconditionError(
        "no rotsyncd binary: the build has no rotsyncd target (ROTSYNCD_PATH "
        "unset)");
  }
  if (::access(options.binary.c_str(), X_OK) != 0) {
    return absl::FailedPreconditionError(
        errno_text(("rotsyncd binary " + options.binary).c_str()));
  }

  std::unique_ptr<RotsyncdProcess> p(new RotsyncdProcess());

  // stderr goes to a file, not a pipe: nobody reads it while the test runs,
  // and a full pipe would block the server's logging.
  const char* tmpdir = std::getenv("TMPDIR");
  std::string path = std::string(tmpdir && *tmpdir ? tmpdir : "/tmp") +
                     "/rotsyncd-stderr-XXXXXX";
  FdGuard err_fd{::mkostemp(path.data(), O_CLOEXEC)};
  if (err_fd.fd < 0) return absl::InternalError(errno_text("mkostemp"));
  p->stderr_path_ = path;

  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) {
    return absl::InternalError(errno_text("pipe2"));
  }
  FdGuard out_read{pipe_fds[0]};
  FdGuard out_write{pipe_fds[1]};

  std::vector<std::string> args = {options.binary};
  if (options.ephemeral_ports) {
    args.insert(args.end(), {"--listen", "127.0.0.1:0", "--metrics-listen",
                             "127.0.0.1:0"});
  }
  const auto add = [&args](const char* flag, const std::string& value) {
    if (!value.empty()) args.insert(args.end(), {flag, value});
  };
  add("--auth-keys", options.auth_keys);
  add("--auth-leeway", options.auth_leeway);
  add("--tls-cert", options.tls_cert);
  add("--tls-key", options.tls_key);
  add("--tls-client-ca", options.tls_client_ca);
  add("--tls-client-auth", options.tls_client_auth);
  std::string principals;
  for (const std::string& name : options.backend_principals) {
    principals += (principals.empty() ? "" : ",") + name;
  }
  add("--auth-backend-principals", principals);
  args.insert(args.end(), options.extra_args.begin(), options.extra_args.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out_write.fd, 1);
  posix_spawn_file_actions_adddup2(&actions, err_fd.fd, 2);

  // The test may block signals (gRPC's threads, a signal-waiting thread);
  // the server must start with a clean mask and default dispositions, or
  // terminate() could not stop it.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t empty;
  sigemptyset(&empty);
  posix_spawnattr_setsigmask(&attr, &empty);
  sigset_t defaults;
  sigemptyset(&defaults);
  for (int sig : {SIGTERM, SIGINT, SIGPIPE, SIGHUP}) sigaddset(&defaults, sig);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);

  pid_t pid = -1;
  const int rc = ::posix_spawn(&pid, options.binary.c_str(), &actions, &attr,
                               argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) {
    return absl::InternalError("posix_spawn " + options.binary + ": " +
                               std::strerror(rc));
  }
  p->pid_ = pid;
  // Our copy of the write end must go, or EOF would never come when the
  // server exits.
  ::close(out_write.release());
  p->stdout_fd_ = out_read.release();

  const auto fail = [&](const std::string& why) {
    return absl::UnavailableError("rotsyncd (" + options.binary + ") " + why +
                                  "; its stderr:\n" + p->stderr_text());
  };

  const Clock::time_point deadline = Clock::now() + options.ready_timeout;
  std::string buffer;
  for (;;) {
    const std::size_t newline = buffer.find('\n');
    if (newline != std::string::npos) {
      p->ready_line_ = buffer.substr(0, newline);
      break;
    }
    pollfd pfd{p->stdout_fd_, POLLIN, 0};
    const int ready = ::poll(&pfd, 1, remaining_ms(deadline));
    if (ready < 0) {
      if (errno == EINTR) continue;
      return absl::InternalError(errno_text("poll"));
    }
    if (ready == 0) {
      return fail("printed no ready line within " +
                  std::to_string(options.ready_timeout.count()) + " ms" +
                  (buffer.empty() ? "" : " (stdout so far: '" + buffer + "')"));
    }
    char chunk[4096];
    const ssize_t n = ::read(p->stdout_fd_, chunk, sizeof chunk);
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      return absl::InternalError(errno_text("read"));
    }
    if (n == 0) {
      // stdout closed: the server has exited (or is exiting).
      p->wait_for_exit(std::chrono::milliseconds(2000));
      return fail("ended before it was ready (" +
                  (p->reaped_ ? p->exit_status_.to_string()
                              : std::string("closed stdout")) +
                  ")");
    }
    buffer.append(chunk, static_cast<std::size_t>(n));
  }

  const nlohmann::json doc =
      nlohmann::json::parse(p->ready_line_, nullptr, /*allow_exceptions=*/false);
  if (!doc.is_object() || doc.value("event", "") != "ready" ||
      !doc.contains("listen") || !doc["listen"].is_string() ||
      !doc.contains("metrics_listen") || !doc["metrics_listen"].is_string()) {
    return fail("printed a line that is not the ready line: '" +
                p->ready_line_ + "'");
  }
  p->address_ = doc["listen"].get<std::string>();
  p->metrics_address_ = doc["metrics_listen"].get<std::string>();
  p->tls_ = doc.contains("tls") && doc["tls"].is_boolean() && doc["tls"].get<bool>();
  if (doc.contains("pid") && doc["pid"].is_number_integer() &&
      doc["pid"].get<long long>() != p->pid_) {
    return fail("reported pid " + doc["pid"].dump() + ", spawned " +
                std::to_string(p->pid_));
  }
  return p;
}

RotsyncdProcess::~RotsyncdProcess() {
  if (pid_ > 0 && !reaped_) {
    ::kill(pid_, SIGKILL);
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
  }
  if (stdout_fd_ >= 0) ::close(stdout_fd_);
  if (!stderr_path_.empty()) ::unlink(stderr_path_.c_str());
}

bool RotsyncdProcess::wait_for_exit(std::chrono::milliseconds timeout) {
  if (reaped_) return true;
  const Clock::time_point deadline = Clock::now() + timeout;
  // A pidfd becomes readable when the process exits: a bounded wait with no
  // polling loop (Linux 5.3+). Without one, fall back to short sleeps.
  const int pidfd = static_cast<int>(::syscall(SYS_pidfd_open, pid_, 0));
  for (;;) {
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      reaped_ = true;
      exit_status_ = decode(status);
      break;
    }
    if (r < 0 && errno != EINTR) break;  // not our child any more
    const int left = remaining_ms(deadline);
    if (left == 0) break;
    if (pidfd >= 0) {
      pollfd pfd{pidfd, POLLIN, 0};
      ::poll(&pfd, 1, left);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(std::min(left, 5)));
    }
  }
  if (pidfd >= 0) ::close(pidfd);
  return reaped_;
}

ExitStatus RotsyncdProcess::terminate(std::chrono::milliseconds timeout) {
  if (reaped_) return exit_status_;
  ::kill(pid_, SIGTERM);
  if (!wait_for_exit(timeout)) {
    ::kill(pid_, SIGKILL);
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    reaped_ = true;
    exit_status_ = decode(status);
    exit_status_.timed_out = true;
  }
  return exit_status_;
}

void RotsyncdProcess::signal(int sig) const {
  if (!reaped_) ::kill(pid_, sig);
}

void RotsyncdProcess::pause() {
  if (reaped_) return;
  ::kill(pid_, SIGSTOP);
  int status = 0;
  // Stopping is asynchronous; without this wait a request sent right after
  // kill() could still be answered.
  while (::waitpid(pid_, &status, WUNTRACED) < 0 && errno == EINTR) {
  }
  if (!WIFSTOPPED(status)) {
    reaped_ = true;
    exit_status_ = decode(status);
  }
}

void RotsyncdProcess::resume() {
  if (!reaped_) ::kill(pid_, SIGCONT);
}

std::string RotsyncdProcess::stderr_text() const {
  std::ifstream in(stderr_path_);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace rotsync::testing
