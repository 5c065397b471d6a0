// RotsyncdProcess: a real rotsyncd for tests, started as a child process.
//
//   auto server = RotsyncdProcess::start({.extra_args = {"--tick-hz", "120"}});
//   ASSERT_TRUE(server.ok()) << server.status();
//   auto client = Client::connect((*server)->address());
//
// The contract relied on (rotsyncd's ready line): once it is serving,
// rotsyncd prints exactly one line on stdout and flushes it, a JSON object
//   {"event":"ready","listen":"127.0.0.1:41234",
//    "metrics_listen":"127.0.0.1:41235","pid":1234,"tls":false}
// and logs only to stderr. start() waits for that line (poll() on the pipe,
// bounded by ready_timeout); if the process exits first, or says nothing in
// time, start() fails with rotsyncd's stderr in the message.
//
// By default the server listens on 127.0.0.1:0 for gRPC and for metrics,
// so the kernel picks free ports and tests can run in parallel. The trust
// settings (tokens, TLS, mTLS) have fields of their own; keys and
// certificates for them come from tests/support/test_credentials.h:
//
//   RotsyncdOptions o;
//   o.auth_keys = keys->jwks_path();
//   o.tls_cert = cert->cert_path;
//   o.tls_key = cert->key_path;
//   auto server = RotsyncdProcess::start(o);
//
// Thread-safety: one thread at a time per object.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace rotsync::testing {

// The path of build/bin/rotsyncd as CMake knew it (ROTSYNCD_PATH), or empty
// when the build has no rotsyncd target.
std::string default_rotsyncd_path();

struct RotsyncdOptions {
  std::string binary = default_rotsyncd_path();
  // Added after the default listen flags (a later flag wins, so a test can
  // override --listen too).
  std::vector<std::string> extra_args;
  // Pass "--listen 127.0.0.1:0 --metrics-listen 127.0.0.1:0" first.
  bool ephemeral_ports = true;
  std::chrono::milliseconds ready_timeout{10'000};

  // Each non-empty one adds its flag, before extra_args.
  std::string auth_keys;      // --auth-keys: a JWK Set file (calls need tokens)
  std::string auth_leeway;    // --auth-leeway, e.g. "0s"
  std::string tls_cert;       // --tls-cert (with tls_key: TLS)
  std::string tls_key;        // --tls-key
  std::string tls_client_ca;  // --tls-client-ca
  std::string tls_client_auth;  // --tls-client-auth: none, request, require
  std::vector<std::string> backend_principals;  // --auth-backend-principals
};

// How a process ended.
struct ExitStatus {
  bool exited = false;  // by exit(): `code` is set
  int code = -1;
  int signal = 0;       // killed by this signal (when !exited)
  bool timed_out = false;  // did not end in time and was SIGKILLed
  bool clean() const noexcept { return exited && code == 0; }
  std::string to_string() const;
};

class RotsyncdProcess {
 public:
  static absl::StatusOr<std::unique_ptr<RotsyncdProcess>> start(
      RotsyncdOptions options = {});

  RotsyncdProcess(const RotsyncdProcess&) = delete;
  RotsyncdProcess& operator=(const RotsyncdProcess&) = delete;
  // SIGKILL and reap, if still running.
  ~RotsyncdProcess();

  // From the ready line: "127.0.0.1:41234".
  const std::string& address() const noexcept { return address_; }
  const std::string& metrics_address() const noexcept {
    return metrics_address_;
  }
  pid_t pid() const noexcept { return pid_; }
  // The whole ready line, without the newline.
  const std::string& ready_line() const noexcept { return ready_line_; }
  // The ready line's "tls": whether gRPC is served over TLS.
  bool tls() const noexcept { return tls_; }

  // SIGTERM, then wait up to `timeout` for the process to exit; SIGKILL if
  // it does not (timed_out is then set). Returns how it ended. Later calls
  // return the same status.
  ExitStatus terminate(
      std::chrono::milliseconds timeout = std::chrono::milliseconds(10'000));
  // Sends a signal without waiting.
  void signal(int sig) const;
  // SIGSTOP, returning once the kernel reports the process stopped (a hung
  // server: connections are accepted, nothing is answered); resume() sends
  // SIGCONT.
  void pause();
  void resume();

  // What rotsyncd wrote on stderr so far (its logs).
  std::string stderr_text() const;

 private:
  RotsyncdProcess() = default;
  // Waits up to timeout for the child; false if it is still running.
  bool wait_for_exit(std::chrono::milliseconds timeout);

  pid_t pid_ = -1;
  int stdout_fd_ = -1;  // read end of rotsyncd's stdout
  std::string stderr_path_;
  std::string address_;
  std::string metrics_address_;
  std::string ready_line_;
  bool tls_ = false;
  bool reaped_ = false;
  ExitStatus exit_status_;
};

}  // namespace rotsync::testing
