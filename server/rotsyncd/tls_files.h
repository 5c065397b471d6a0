// TlsFiles: the certificate files gRPC serves, as copies rotsyncd checked.
//
// gRPC's file-watcher certificate provider re-reads its files every few
// seconds and takes whatever it finds. In gRPC 1.51 an empty file (a
// rotation caught halfway: `cp` and `>` truncate before they write) aborts
// the process, and a key that does not match its certificate breaks every
// new handshake until the files are mended. So rotsyncd does not point gRPC
// at the operator's files: it reads them itself (at start, then whenever
// they change, checked every --tls-reload-interval), checks them (each a
// PEM that parses, the key matching the certificate, the CA file holding
// certificates), and only then writes them as a new generation into a
// private directory (mode 0700, removed at exit) and switches a symlink to
// it. gRPC watches the files behind that symlink, every second.
//
// A bad version (empty, unparsable, a mismatched pair) keeps the
// certificate in use: it is logged, counted in
// rotsync_tls_reloads_total{result="error"}, and the next good version is
// served. Connections already open keep the certificate they started with.
// (gRPC reads the key and the chain one after the other: a switch that
// falls exactly between the two reads gives it a mismatched pair for one
// of its one-second refreshes; with a rotation a day that is a handshake
// failure window of microseconds a year.)
//
// Key material is never logged. Thread-safety: the checking runs on the
// object's own thread; the destructor stops and joins it.
#pragma once

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <absl/status/status.h>
#include <absl/status/statusor.h>

#include "server/config/server_config.h"
#include "server/rotsyncd/file_fingerprint.h"

namespace rotsync::metrics {
class Metrics;
}

namespace rotsync::rotsyncd {

// The three PEM texts of a TLS setup, checked: FAILED_PRECONDITION naming
// the setting (--tls-cert, --tls-key, --tls-client-ca) and `where`.
struct TlsPem {
  std::string cert_chain;
  std::string private_key;
  std::string client_ca;  // empty: none
};
absl::Status check_tls_pem(const TlsPem& pem, const std::string& where);

class TlsFiles {
 public:
  // Reads and checks config's --tls-cert, --tls-key and --tls-client-ca
  // (an error stops the start), writes the first generation and starts
  // watching. Precondition: config.tls_cert is set.
  static absl::StatusOr<std::unique_ptr<TlsFiles>> start(const config::ServerConfig& config,
                                                         metrics::Metrics* metrics);
  ~TlsFiles();
  TlsFiles(const TlsFiles&) = delete;
  TlsFiles& operator=(const TlsFiles&) = delete;

  // What gRPC's provider reads (stable paths through the symlink).
  std::string cert_path() const { return dir_ + "/current/cert.pem"; }
  std::string key_path() const { return dir_ + "/current/key.pem"; }
  std::string client_ca_path() const;  // empty without --tls-client-ca
  // How often gRPC should re-read them.
  static constexpr unsigned kGrpcRefreshSeconds = 1;

  // Versions taken and refused since start (not counting start's).
  std::uint64_t reloads() const;
  std::uint64_t failures() const;

 private:
  TlsFiles(const config::ServerConfig& config, metrics::Metrics* metrics, std::string dir);
  absl::StatusOr<TlsPem> read() const;
  absl::Status publish(const TlsPem& pem);
  void run();
  void reload();
  struct Seen {
    FileFingerprint cert, key, ca;
    bool operator==(const Seen&) const = default;
  };
  Seen fingerprints() const;

  const std::string cert_, key_, ca_;  // the operator's files
  const std::chrono::milliseconds interval_;
  metrics::Metrics* const metrics_;
  const std::string dir_;  // the private directory
  unsigned generation_ = 0;
  Seen seen_;
  TlsPem served_;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  bool stopping_ = false;       // guarded by mu_
  std::uint64_t reloads_ = 0;   // guarded by mu_
  std::uint64_t failures_ = 0;  // guarded by mu_
  std::thread thread_;
};

}  // namespace rotsync::rotsyncd
