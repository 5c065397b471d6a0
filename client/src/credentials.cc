#include "rotsync/client/credentials.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cctype>
#include <chrono>
#include <cstring>
#include <ctime>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <grpcpp/security/credentials.h>

#include "absl/status/status.h"
#include "credentials_internal.h"

namespace rotsync::client {
namespace {

constexpr std::string_view kSpace = " \t\r\n\f\v";

std::string_view trimmed(std::string_view s) {
  const std::size_t first = s.find_first_not_of(kSpace);
  if (first == std::string_view::npos) return {};
  const std::size_t last = s.find_last_not_of(kSpace);
  return s.substr(first, last - first + 1);
}

// Overwrites a string that held a secret before it is freed or reused.
void wipe(std::string& s) {
  if (!s.empty()) explicit_bzero(s.data(), s.size());
  s.clear();
}

std::string quoted_path(const std::string& kind, const std::string& path) {
  return kind + " '" + path + "'";
}

absl::Status errno_status(int err, const std::string& what) {
  switch (err) {
    case ENOENT:
    case ENOTDIR:
      return absl::NotFoundError(what + ": does not exist");
    case EACCES:
    case EPERM:
      return absl::PermissionDeniedError(what + ": cannot be read (permission denied)");
    default:
      return absl::ErrnoToStatus(err, what);
  }
}

// Reads a whole regular file of at most `max_bytes` bytes. `st` receives
// the fstat() of the file that was read.
absl::StatusOr<std::string> read_small_file(const std::string& what, const std::string& path,
                                            std::size_t max_bytes, struct stat* st) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) return errno_status(errno, what);
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  if (::fstat(fd, st) != 0) return errno_status(errno, what);
  if (!S_ISREG(st->st_mode)) return absl::InvalidArgumentError(what + ": is not a regular file");
  if (static_cast<std::uint64_t>(st->st_size) > max_bytes) {
    return absl::InvalidArgumentError(what + ": is larger than " + std::to_string(max_bytes) +
                                      " bytes");
  }
  std::string text(static_cast<std::size_t>(st->st_size) + 1, '\0');
  std::size_t got = 0;
  for (;;) {
    if (got == text.size()) {
      // It grew while being read.
      wipe(text);
      return absl::InvalidArgumentError(what + ": is larger than " + std::to_string(max_bytes) +
                                        " bytes");
    }
    const ssize_t n = ::read(fd, text.data() + got, text.size() - got);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      wipe(text);
      return errno_status(err, what);
    }
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
    if (got > max_bytes) {
      wipe(text);
      return absl::InvalidArgumentError(what + ": is larger than " + std::to_string(max_bytes) +
                                        " bytes");
    }
  }
  text.resize(got);
  return text;
}

bool same_time(const timespec& a, const timespec& b) {
  return a.tv_sec == b.tv_sec && a.tv_nsec == b.tv_nsec;
}

bool same_file(const struct stat& a, const struct stat& b) {
  return a.st_dev == b.st_dev && a.st_ino == b.st_ino && a.st_size == b.st_size &&
         same_time(a.st_mtim, b.st_mtim) && same_time(a.st_ctim, b.st_ctim);
}

std::int64_t ns_of(const timespec& t) {
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

constexpr std::size_t kMaxTokenFileBytes = 64 * 1024;
constexpr std::int64_t kRacyWindowNs = 1'000'000'000;

class TokenFile {
 public:
  explicit TokenFile(std::string path) : path_(std::move(path)), what_(quoted_path("token file", path_)) {}
  TokenFile(const TokenFile&) = delete;
  TokenFile& operator=(const TokenFile&) = delete;
  ~TokenFile() { wipe(token_); }

  absl::StatusOr<std::string> get() {
    std::lock_guard lock(mutex_);
    struct stat now {};
    if (::stat(path_.c_str(), &now) != 0) return forget(errno_status(errno, what_));
    if (!S_ISREG(now.st_mode)) {
      return forget(absl::InvalidArgumentError(what_ + ": is not a regular file"));
    }
    if (have_ && same_file(now, read_stat_) &&
        read_at_ns_ - ns_of(read_stat_.st_mtim) >= kRacyWindowNs) {
      return token_;
    }
    struct stat st {};
    absl::StatusOr<std::string> text = read_small_file(what_, path_, kMaxTokenFileBytes, &st);
    if (!text.ok()) return forget(text.status());
    timespec read_at{};
    ::clock_gettime(CLOCK_REALTIME, &read_at);
    const std::string_view token = trimmed(*text);
    if (token.empty()) {
      wipe(*text);
      return forget(absl::InvalidArgumentError(what_ + ": is empty"));
    }
    wipe(token_);
    token_.assign(token);
    wipe(*text);
    read_stat_ = st;
    read_at_ns_ = ns_of(read_at);
    have_ = true;
    return token_;
  }

 private:
  absl::Status forget(absl::Status s) {
    wipe(token_);
    have_ = false;
    return s;
  }

  const std::string path_;
  const std::string what_;
  std::mutex mutex_;
  bool have_ = false;          // guarded by mutex_
  std::string token_;          // guarded by mutex_
  struct stat read_stat_ {};   // guarded by mutex_: of the file token_ came from
  std::int64_t read_at_ns_ = 0;  // guarded by mutex_: when it was read (CLOCK_REALTIME)
};

constexpr std::size_t kMaxPemBytes = 1 << 20;

absl::StatusOr<std::string> read_pem(const std::string& field, const std::string& path) {
  const std::string what = "TlsFiles." + field + " '" + path + "'";
  struct stat st {};
  absl::StatusOr<std::string> text = read_small_file(what, path, kMaxPemBytes, &st);
  if (!text.ok()) return text.status();
  if (trimmed(*text).empty()) {
    return absl::InvalidArgumentError(what + ": is empty");
  }
  if (text->find("-----BEGIN ") == std::string::npos) {
    wipe(*text);
    return absl::InvalidArgumentError(what + ": holds no PEM block (\"-----BEGIN ...\")");
  }
  return text;
}

}  // namespace

TokenSource static_token(std::string token) {
  std::string t(trimmed(token));
  wipe(token);
  auto shared = std::make_shared<const std::string>(std::move(t));
  return [shared]() -> absl::StatusOr<std::string> { return *shared; };
}

TokenSource token_file(std::string path) {
  auto file = std::make_shared<TokenFile>(std::move(path));
  return [file]() { return file->get(); };
}

absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> tls_credentials(const TlsFiles& files) {
  if (files.cert_chain_path.empty() != files.private_key_path.empty()) {
    return absl::InvalidArgumentError(
        files.cert_chain_path.empty()
            ? "TlsFiles: private_key_path is set but cert_chain_path is not: a client "
              "certificate needs both"
            : "TlsFiles: cert_chain_path is set but private_key_path is not: a client "
              "certificate needs both");
  }
  grpc::SslCredentialsOptions options;
  if (!files.root_ca_path.empty()) {
    absl::StatusOr<std::string> roots = read_pem("root_ca_path", files.root_ca_path);
    if (!roots.ok()) return roots.status();
    options.pem_root_certs = *std::move(roots);
  }
  if (!files.cert_chain_path.empty()) {
    absl::StatusOr<std::string> chain = read_pem("cert_chain_path", files.cert_chain_path);
    if (!chain.ok()) return chain.status();
    absl::StatusOr<std::string> key = read_pem("private_key_path", files.private_key_path);
    if (!key.ok()) return key.status();
    options.pem_cert_chain = *std::move(chain);
    options.pem_private_key = *std::move(key);
  }
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::SslCredentials(options);
  wipe(options.pem_private_key);
  if (credentials == nullptr) {
    return absl::InternalError("grpc::SslCredentials returned no credentials");
  }
  return credentials;
}

namespace internal {
namespace {

bool starts_with_nocase(std::string_view s, std::string_view prefix) {
  if (s.size() < prefix.size()) return false;
  for (std::size_t i = 0; i < prefix.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(s[i])) != prefix[i]) return false;
  }
  return true;
}

bool is_port(std::string_view s) {
  return !s.empty() && s.size() <= 5 &&
         std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

bool loopback_ipv4(const std::string& host) {
  in_addr a{};
  if (::inet_pton(AF_INET, host.c_str(), &a) != 1) return false;
  return (ntohl(a.s_addr) >> 24) == 127;
}

bool loopback_ipv6(const std::string& host) {
  in6_addr a{};
  if (::inet_pton(AF_INET6, host.c_str(), &a) != 1) return false;
  if (IN6_IS_ADDR_LOOPBACK(&a)) return true;
  return IN6_IS_ADDR_V4MAPPED(&a) && a.s6_addr[12] == 127;
}

bool loopback_host(std::string_view host) {
  std::string h(host);
  for (char& c : h) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (h == "localhost" || h == "localhost.") return true;
  return loopback_ipv4(h) || loopback_ipv6(h);
}

// "host", "host:port", "[v6]", "[v6]:port", or a bare IPv6 address.
bool loopback_host_port(std::string_view s) {
  if (s.empty()) return false;
  if (s.front() == '[') {
    const std::size_t close = s.find(']');
    if (close == std::string_view::npos) return false;
    const std::string_view rest = s.substr(close + 1);
    if (!rest.empty() && !(rest.front() == ':' && is_port(rest.substr(1)))) return false;
    return loopback_ipv6(std::string(s.substr(1, close - 1)));
  }
  const std::size_t colons = static_cast<std::size_t>(std::count(s.begin(), s.end(), ':'));
  if (colons > 1) return loopback_ipv6(std::string(s));
  if (colons == 1) {
    const std::size_t colon = s.find(':');
    if (!is_port(s.substr(colon + 1))) return false;
    return loopback_host(s.substr(0, colon));
  }
  return loopback_host(s);
}

// Every address of a comma-separated list (the ipv4: and ipv6: schemes).
bool loopback_list(std::string_view list) {
  if (list.empty()) return false;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = list.find(',', start);
    const std::string_view one =
        list.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    if (!loopback_host_port(one)) return false;
    if (comma == std::string_view::npos) return true;
    start = comma + 1;
  }
}

}  // namespace

bool is_loopback_target(std::string_view target) {
  if (starts_with_nocase(target, "unix:") || starts_with_nocase(target, "unix-abstract:")) {
    return true;
  }
  if (starts_with_nocase(target, "ipv4:") || starts_with_nocase(target, "ipv6:")) {
    std::string_view rest = target.substr(5);
    if (rest.substr(0, 2) == "//") {
      // ipv4:///127.0.0.1:1 (an empty authority).
      rest.remove_prefix(2);
      if (rest.empty() || rest.front() != '/') return false;
      rest.remove_prefix(1);
    }
    return loopback_list(rest);
  }
  if (starts_with_nocase(target, "dns:")) {
    std::string_view rest = target.substr(4);
    if (rest.substr(0, 2) == "//") {
      // dns://AUTHORITY/host:port: the authority is the DNS server to ask,
      // not where the call goes.
      const std::size_t slash = rest.find('/', 2);
      if (slash == std::string_view::npos) return false;
      rest = rest.substr(slash + 1);
    }
    return loopback_host_port(rest);
  }
  // No scheme gRPC knows: it resolves the whole text as dns:///TARGET.
  return loopback_host_port(target);
}

bool is_plaintext(const std::shared_ptr<grpc::ChannelCredentials>& credentials) {
  if (credentials == nullptr) return true;
  const std::shared_ptr<grpc::CallCredentials> probe = grpc::AccessTokenCredentials("probe");
  return grpc::CompositeChannelCredentials(credentials, probe) == nullptr;
}

absl::Status check_token(std::string_view token) {
  if (token.empty()) return absl::UnauthenticatedError("the token source returned an empty token");
  if (token.size() > kMaxTokenBytes) {
    return absl::UnauthenticatedError("the token is " + std::to_string(token.size()) +
                                      " bytes; at most " + std::to_string(kMaxTokenBytes) +
                                      " are sent");
  }
  for (std::size_t i = 0; i < token.size(); ++i) {
    const auto c = static_cast<unsigned char>(token[i]);
    if (c < 0x21 || c > 0x7E) {
      return absl::UnauthenticatedError(
          "the token has a byte that cannot be sent in metadata at position " +
          std::to_string(i) + " (tokens are visible ASCII, 0x21 to 0x7E)");
    }
  }
  return absl::OkStatus();
}

absl::Status attach_token(const TokenSource& source, grpc::ClientContext& context) {
  if (!source) return absl::OkStatus();
  absl::StatusOr<std::string> token = source();
  if (!token.ok()) {
    return absl::UnauthenticatedError(token.status().message().empty()
                                          ? "the token source failed"
                                          : std::string(token.status().message()));
  }
  if (absl::Status s = check_token(*token); !s.ok()) {
    wipe(*token);
    return s;
  }
  std::string value = "Bearer " + *token;
  wipe(*token);
  context.AddMetadata("authorization", value);
  wipe(value);
  return absl::OkStatus();
}

}  // namespace internal
}  // namespace rotsync::client
