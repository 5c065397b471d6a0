#include "tests/support/test_credentials.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "absl/status/status.h"

extern char** environ;

namespace rotsync::testing {
namespace {

std::string errno_text(const std::string& what) { return what + ": " + std::strerror(errno); }

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs a program (found on PATH) with stdout and stderr in `log`; an error
// carries the command and what it printed.
absl::Status run(const std::vector<std::string>& args, const std::string& log) {
  std::vector<char*> argv;
  std::vector<std::string> copy = args;
  for (std::string& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = -1;
  const int rc = ::posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  std::string command;
  for (const std::string& a : args) command += (command.empty() ? "" : " ") + a;
  if (rc != 0) return absl::InternalError(command + ": " + std::strerror(rc));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return absl::InternalError(errno_text("waitpid"));
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    return absl::InternalError(command + " failed (wait status " + std::to_string(status) +
                               "):\n" + read_text(log));
  }
  return absl::OkStatus();
}

auth::MintRequest claims(std::string subject, auth::Role role) {
  auth::MintRequest r;
  r.issuer = "rotsync-test";
  r.audience = "rotsync";
  r.subject = std::move(subject);
  r.role = role;
  r.ttl_s = 3600;
  return r;
}

}  // namespace

absl::StatusOr<TempDir> TempDir::make() {
  const char* tmpdir = std::getenv("TMPDIR");
  std::string path = std::string(tmpdir && *tmpdir ? tmpdir : "/tmp") + "/rotsync-test-XXXXXX";
  if (::mkdtemp(path.data()) == nullptr) return absl::InternalError(errno_text("mkdtemp"));
  return TempDir(std::move(path));
}

TempDir::~TempDir() {
  if (path_.empty()) return;
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

absl::Status write_file(const std::string& path, const std::string& text, unsigned mode) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) return absl::InternalError(errno_text("open " + path));
  bool ok = ::fchmod(fd, static_cast<mode_t>(mode)) == 0;
  std::size_t done = 0;
  while (ok && done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0;
    if (ok) done += static_cast<std::size_t>(n);
  }
  const std::string why = ok ? "" : errno_text("write " + path);
  ::close(fd);
  return ok ? absl::OkStatus() : absl::InternalError(why);
}

absl::Status replace_file(const std::string& path, const std::string& text, unsigned mode) {
  const std::string temp = path + ".new";
  if (absl::Status s = write_file(temp, text, mode); !s.ok()) return s;
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    return absl::InternalError(errno_text("rename " + temp));
  }
  return absl::OkStatus();
}

auth::MintRequest backend(std::string subject) {
  return claims(std::move(subject), auth::Role::kBackend);
}

auth::MintRequest player(std::string subject, std::vector<std::string> rooms,
                         std::vector<std::string> own) {
  auth::MintRequest r = claims(std::move(subject), auth::Role::kPlayer);
  r.rooms = std::move(rooms);
  r.own = std::move(own);
  return r;
}

auth::MintRequest spectator(std::string subject, std::vector<std::string> rooms) {
  auth::MintRequest r = claims(std::move(subject), auth::Role::kSpectator);
  r.rooms = std::move(rooms);
  return r;
}

std::int64_t unix_now() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

absl::StatusOr<TestKeys> TestKeys::make(const std::string& dir, const std::vector<Spec>& specs) {
  TestKeys keys;
  std::string jwks;
  for (const Spec& spec : specs) {
    absl::StatusOr<auth::GeneratedKey> key = auth::generate_key(spec.algorithm, spec.kid);
    if (!key.ok()) return key.status();
    absl::StatusOr<std::string> set = auth::add_to_key_set(jwks, key->public_jwk);
    if (!set.ok()) return set.status();
    jwks = *std::move(set);
    keys.keys_.emplace(spec.kid, *std::move(key));
  }
  keys.jwks_path_ = dir + "/keys.jwks";
  if (absl::Status s = write_file(keys.jwks_path_, jwks, 0600); !s.ok()) return s;
  return keys;
}

absl::StatusOr<std::string> TestKeys::mint(const std::string& kid,
                                           auth::MintRequest request) const {
  const auto it = keys_.find(kid);
  if (it == keys_.end()) return absl::NotFoundError("no test key '" + kid + "'");
  absl::StatusOr<auth::SigningKey> key = auth::parse_signing_jwk(it->second.private_jwk);
  if (!key.ok()) return key.status();
  if (request.now_unix_s == 0) request.now_unix_s = unix_now();
  return auth::mint(*key, request);
}

absl::StatusOr<TestCa> TestCa::make(const std::string& dir, const std::string& name) {
  TestCa ca;
  ca.dir_ = dir;
  ca.files_.cert_path = dir + "/" + name + ".pem";
  ca.files_.key_path = dir + "/" + name + ".key";
  absl::Status s = run({"openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt",
                        "ec_paramgen_curve:P-256", "-nodes", "-days", "2", "-subj",
                        "/CN=" + name, "-keyout", ca.files_.key_path, "-out", ca.files_.cert_path,
                        "-addext", "basicConstraints=critical,CA:TRUE", "-addext",
                        "keyUsage=critical,keyCertSign,cRLSign"},
                       dir + "/" + name + ".log");
  if (!s.ok()) return s;
  return ca;
}

absl::StatusOr<CertFiles> TestCa::issue(const std::string& name, const std::string& common_name,
                                        const std::string& san, CertUse use) const {
  CertFiles files;
  files.cert_path = dir_ + "/" + name + ".pem";
  files.key_path = dir_ + "/" + name + ".key";
  const std::string csr = dir_ + "/" + name + ".csr";
  const std::string ext = dir_ + "/" + name + ".ext";
  const std::string log = dir_ + "/" + name + ".log";
  std::string extensions = std::string("basicConstraints=CA:FALSE\nextendedKeyUsage=") +
                           (use == CertUse::kServer ? "serverAuth" : "clientAuth") + "\n";
  if (!san.empty()) extensions += "subjectAltName=" + san + "\n";
  if (absl::Status s = write_file(ext, extensions, 0600); !s.ok()) return s;
  absl::Status s = run({"openssl", "req", "-new", "-newkey", "ec", "-pkeyopt",
                        "ec_paramgen_curve:P-256", "-nodes", "-subj", "/CN=" + common_name,
                        "-keyout", files.key_path, "-out", csr},
                       log);
  if (!s.ok()) return s;
  s = run({"openssl", "x509", "-req", "-in", csr, "-CA", files_.cert_path, "-CAkey",
           files_.key_path, "-CAcreateserial", "-CAserial", dir_ + "/ca.srl", "-days", "2",
           "-extfile", ext, "-out", files.cert_path},
          log);
  if (!s.ok()) return s;
  return files;
}

}  // namespace rotsync::testing
