// KeyReloader: keeps the token keys in use (auth::Authenticator) in step
// with the --auth-keys file.
//
// start() loads the file (an error stops the server's start); then the
// file is loaded again on SIGHUP (reload_now(), from main's signal loop)
// and whenever it changes, checked every --auth-reload-interval (its
// device, inode, size, modification and change times, after following
// symlinks: a Kubernetes secret's symlink swap is a change). A file that
// does not load keeps the keys in use: the error is logged and counted
// (rotsync_auth_key_reloads_total{result="error"}), and the next change
// is tried again. A reload that loads replaces the keys at once: tokens of
// a removed kid are refused from the next call, including cached ones.
//
// Thread-safety: reload_now() from any thread; the reloading itself runs
// on the object's own thread. The destructor stops and joins it.
#pragma once

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <absl/status/statusor.h>

#include "server/auth/authenticator.h"
#include "server/rotsyncd/file_fingerprint.h"

namespace rotsync::metrics {
class Metrics;
}

namespace rotsync::rotsyncd {

class KeyReloader {
 public:
  // interval 0: on SIGHUP only. `authenticator` and `metrics` (may be
  // null) outlive the reloader.
  static absl::StatusOr<std::unique_ptr<KeyReloader>> start(std::string path,
                                                            std::chrono::milliseconds interval,
                                                            auth::Authenticator& authenticator,
                                                            metrics::Metrics* metrics);
  ~KeyReloader();
  KeyReloader(const KeyReloader&) = delete;
  KeyReloader& operator=(const KeyReloader&) = delete;

  // Loads the file again now (SIGHUP), whether it changed or not.
  void reload_now();
  // Loads that succeeded and failed since start (not counting start's).
  std::uint64_t reloads() const;
  std::uint64_t failures() const;

 private:

  KeyReloader(std::string path, std::chrono::milliseconds interval,
              auth::Authenticator& authenticator, metrics::Metrics* metrics);
  void run();
  void reload(const char* why);

  const std::string path_;
  const std::chrono::milliseconds interval_;
  auth::Authenticator& authenticator_;
  metrics::Metrics* const metrics_;
  FileFingerprint seen_;  // reloader thread only (and start)

  mutable std::mutex mu_;
  std::condition_variable cv_;
  bool stopping_ = false;      // guarded by mu_
  bool poked_ = false;         // guarded by mu_
  std::uint64_t reloads_ = 0;  // guarded by mu_
  std::uint64_t failures_ = 0; // guarded by mu_
  std::thread thread_;
};

}  // namespace rotsync::rotsyncd
