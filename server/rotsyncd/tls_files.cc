#include "server/rotsyncd/tls_files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <utility>
#include <vector>

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/x509.h>
#include <spdlog/spdlog.h>

#include "server/metrics/metrics.h"

namespace rotsync::rotsyncd {
namespace {

struct BioFree {
  void operator()(BIO* b) const { BIO_free(b); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};
struct PkeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};

using Bio = std::unique_ptr<BIO, BioFree>;

Bio memory(const std::string& text) {
  return Bio(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
}

absl::Status problem(const char* setting, const std::string& where, const std::string& what) {
  ERR_clear_error();
  return absl::FailedPreconditionError(std::string(setting) + " " + where + ": " + what);
}

// Certificates in a PEM text; 0 when none parses.
int count_certificates(const std::string& text) {
  Bio bio = memory(text);
  int n = 0;
  while (bio) {
    std::unique_ptr<X509, X509Free> c(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
    if (!c) break;
    ++n;
  }
  ERR_clear_error();  // the end of the text reads as an error
  return n;
}

absl::StatusOr<std::string> read_file(const char* setting, const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) return problem(setting, path, std::string("cannot be read: ") + std::strerror(errno));
  // A certificate chain or a key is a few kilobytes, a CA bundle a few
  // hundred: anything over 4 MiB is not one.
  constexpr std::size_t kMax = 4u << 20;
  std::string text;
  char buf[16384];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      ::close(fd);
      return problem(setting, path, std::string("read error: ") + std::strerror(errno));
    }
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    if (text.size() > kMax) {
      ::close(fd);
      return problem(setting, path, "is over 4 MiB");
    }
  }
  ::close(fd);
  return text;
}

// Writes `text` to `path` (new, mode 0600).
absl::Status write_private(const std::string& path, const std::string& text) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) return absl::InternalError("cannot create " + path + ": " + std::strerror(errno));
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      ::close(fd);
      return absl::InternalError("cannot write " + path + ": " + std::strerror(errno));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) return absl::InternalError("cannot write " + path);
  return absl::OkStatus();
}

}  // namespace

absl::Status check_tls_pem(const TlsPem& pem, const std::string& where) {
  Bio cert_bio = memory(pem.cert_chain);
  std::unique_ptr<X509, X509Free> leaf(
      cert_bio ? PEM_read_bio_X509(cert_bio.get(), nullptr, nullptr, nullptr) : nullptr);
  if (!leaf) return problem("--tls-cert", where, "holds no PEM certificate");
  Bio key_bio = memory(pem.private_key);
  std::unique_ptr<EVP_PKEY, PkeyFree> key(
      key_bio ? PEM_read_bio_PrivateKey(key_bio.get(), nullptr, nullptr, nullptr) : nullptr);
  if (!key) return problem("--tls-key", where, "holds no unencrypted PEM private key");
  if (X509_check_private_key(leaf.get(), key.get()) != 1) {
    return problem("--tls-key", where, "does not match the certificate of --tls-cert");
  }
  if (!pem.client_ca.empty() && count_certificates(pem.client_ca) == 0) {
    return problem("--tls-client-ca", where, "holds no PEM certificate");
  }
  ERR_clear_error();
  return absl::OkStatus();
}

TlsFiles::TlsFiles(const config::ServerConfig& config, metrics::Metrics* metrics, std::string dir)
    : cert_(config.tls_cert),
      key_(config.tls_key),
      ca_(config.tls_client_ca),
      interval_(std::chrono::duration_cast<std::chrono::milliseconds>(config.tls_reload_interval)),
      metrics_(metrics),
      dir_(std::move(dir)) {}

absl::StatusOr<std::unique_ptr<TlsFiles>> TlsFiles::start(const config::ServerConfig& config,
                                                          metrics::Metrics* metrics) {
  const char* tmp = std::getenv("TMPDIR");
  std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/rotsyncd-tls-XXXXXX";
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  if (::mkdtemp(buf.data()) == nullptr) {  // mode 0700
    return absl::InternalError("cannot make a private directory for the TLS files (" +
                               pattern + "): " + std::strerror(errno));
  }
  std::unique_ptr<TlsFiles> files(new TlsFiles(config, metrics, buf.data()));
  files->seen_ = files->fingerprints();
  auto pem = files->read();
  if (!pem.ok()) return pem.status();
  if (auto s = check_tls_pem(*pem, "(" + config.tls_cert + ", " + config.tls_key + ")"); !s.ok()) {
    return s;
  }
  if (auto s = files->publish(*pem); !s.ok()) return s;
  files->thread_ = std::thread([f = files.get()] { f->run(); });
  return files;
}

TlsFiles::~TlsFiles() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  std::error_code ec;
  std::filesystem::remove_all(dir_, ec);
}

std::string TlsFiles::client_ca_path() const {
  return ca_.empty() ? std::string() : dir_ + "/current/ca.pem";
}

std::uint64_t TlsFiles::reloads() const {
  std::lock_guard lock(mu_);
  return reloads_;
}

std::uint64_t TlsFiles::failures() const {
  std::lock_guard lock(mu_);
  return failures_;
}

TlsFiles::Seen TlsFiles::fingerprints() const {
  return {FileFingerprint::of(cert_), FileFingerprint::of(key_), FileFingerprint::of(ca_)};
}

absl::StatusOr<TlsPem> TlsFiles::read() const {
  TlsPem pem;
  auto cert = read_file("--tls-cert", cert_);
  if (!cert.ok()) return cert.status();
  pem.cert_chain = std::move(*cert);
  auto key = read_file("--tls-key", key_);
  if (!key.ok()) return key.status();
  pem.private_key = std::move(*key);
  if (!ca_.empty()) {
    auto ca = read_file("--tls-client-ca", ca_);
    if (!ca.ok()) return ca.status();
    pem.client_ca = std::move(*ca);
  }
  return pem;
}

absl::Status TlsFiles::publish(const TlsPem& pem) {
  const unsigned next = generation_ + 1;
  const std::string gen = dir_ + "/g" + std::to_string(next);
  if (::mkdir(gen.c_str(), 0700) != 0) {
    return absl::InternalError("cannot make " + gen + ": " + std::strerror(errno));
  }
  if (auto s = write_private(gen + "/cert.pem", pem.cert_chain); !s.ok()) return s;
  if (auto s = write_private(gen + "/key.pem", pem.private_key); !s.ok()) return s;
  if (!pem.client_ca.empty()) {
    if (auto s = write_private(gen + "/ca.pem", pem.client_ca); !s.ok()) return s;
  }
  // One rename switches all three files at once.
  const std::string link = dir_ + "/current.new";
  ::unlink(link.c_str());
  if (::symlink(("g" + std::to_string(next)).c_str(), link.c_str()) != 0 ||
      ::rename(link.c_str(), (dir_ + "/current").c_str()) != 0) {
    return absl::InternalError("cannot switch the TLS files in " + dir_ + ": " +
                               std::strerror(errno));
  }
  // The generation before the previous one: gRPC may still be reading the
  // previous one.
  if (next > 2) {
    std::error_code ec;
    std::filesystem::remove_all(dir_ + "/g" + std::to_string(next - 2), ec);
  }
  generation_ = next;
  served_ = pem;
  return absl::OkStatus();
}

void TlsFiles::run() {
  for (;;) {
    {
      std::unique_lock lock(mu_);
      if (cv_.wait_for(lock, interval_, [this] { return stopping_; })) return;
    }
    const Seen now = fingerprints();
    if (now == seen_) continue;
    seen_ = now;
    reload();
  }
}

void TlsFiles::reload() {
  auto pem = read();
  absl::Status s = pem.ok() ? check_tls_pem(*pem, "(changed on disk)") : pem.status();
  if (s.ok() && pem->cert_chain == served_.cert_chain && pem->private_key == served_.private_key &&
      pem->client_ca == served_.client_ca) {
    return;  // touched, not changed
  }
  if (s.ok()) s = publish(*pem);
  if (!s.ok()) {
    // A file caught halfway through its rotation, or a mistake: the
    // certificate in use stays, and the next change is tried again.
    spdlog::error("TLS files not reloaded: {}; the certificate in use stays",
                  std::string(s.message()));
    if (metrics_) metrics_->tls_reloaded(false);
    std::lock_guard lock(mu_);
    ++failures_;
    return;
  }
  spdlog::info("TLS files reloaded from {}, {}{}: new connections get them", cert_, key_,
               ca_.empty() ? "" : ", " + ca_);
  if (metrics_) metrics_->tls_reloaded(true);
  std::lock_guard lock(mu_);
  ++reloads_;
}

}  // namespace rotsync::rotsyncd
