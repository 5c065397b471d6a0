// rotsync token keygen | mint | inspect (token_commands.h).
#include "cli/token_commands.h"

#include <fcntl.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <limits>
#include <memory>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli/output.h"
#include "cli/run.h"
#include "server/auth/base64url.h"
#include "server/auth/key_set.h"
#include "server/auth/principal.h"
#include "server/auth/signer.h"

namespace rotsync::cli {
namespace {

// The work could not be done (exit 1): the message goes on one line.
class Failure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Env {
  std::ostream* out;
  std::ostream* err;
  int* exit_status;
};

constexpr std::string_view kFooter =
    "Durations are whole numbers with a unit, s m h d, combinable: 90s, 30m, "
    "1h30m, 7d.\n"
    "Exit status: 0 ok; 2 bad input (nothing written); 1 the work could not "
    "be\n"
    "  done (a file exists, cannot be written, or the JWK Set already holds "
    "the\n"
    "  kid): one line \"rotsync token CMD: message\" on stderr.";

// Runs `body` in cmd's callback; a Failure becomes one line and exit 1.
// UsageError goes on to run() (exit 2).
void set_body(CLI::App* cmd, const Env& env, std::function<void()> body) {
  const std::string path = "rotsync token " + cmd->get_name();
  cmd->callback([env, path, body = std::move(body)] {
    try {
      body();
    } catch (const Failure& e) {
      env.out->flush();
      *env.err << path << ": " << e.what() << "\n";
      *env.exit_status = kExitFailure;
    }
  });
}

void wipe(std::string& s) {
  if (!s.empty()) explicit_bzero(s.data(), s.size());
  s.clear();
}

std::string errno_text(int err) { return std::strerror(err); }

std::string mode_text(unsigned mode) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04o", mode & 07777u);
  return buf;
}

// --- durations ------------------------------------------------------------------

// "90s", "30m", "1h30m", "7d": seconds. A bare number, another unit, or
// anything else is a UsageError naming `field`.
std::int64_t parse_duration_s(const std::string& word, const std::string& field) {
  const std::string hint = "expected a whole number and a unit (s, m, h or d), e.g. 90s, 30m, "
                           "1h30m; got '" + word + "'";
  if (word.empty()) throw UsageError(field, hint);
  std::int64_t total = 0;
  std::size_t i = 0;
  constexpr std::int64_t kMax = std::int64_t{1} << 52;
  while (i < word.size()) {
    if (!std::isdigit(static_cast<unsigned char>(word[i]))) throw UsageError(field, hint);
    std::int64_t n = 0;
    while (i < word.size() && std::isdigit(static_cast<unsigned char>(word[i]))) {
      n = n * 10 + (word[i] - '0');
      if (n > kMax) throw UsageError(field, "'" + word + "' is too long");
      ++i;
    }
    if (i == word.size()) {
      throw UsageError(field, "'" + word + "' needs a unit: s, m, h or d (e.g. " + word + "s)");
    }
    std::int64_t unit = 0;
    switch (word[i]) {
      case 's': unit = 1; break;
      case 'm':
        if (i + 1 < word.size() && word[i + 1] == 's') {
          throw UsageError(field, "'" + word + "': token times are whole seconds; use s, m, h or d");
        }
        unit = 60;
        break;
      case 'h': unit = 3600; break;
      case 'd': unit = 86400; break;
      default: throw UsageError(field, hint);
    }
    ++i;
    total += n * unit;
    if (total > kMax) throw UsageError(field, "'" + word + "' is too long");
  }
  return total;
}

// --- files ------------------------------------------------------------------------

constexpr std::size_t kMaxJwksBytes = auth::kMaxKeySetBytes;

void write_all(int fd, const std::string& text, const std::string& path) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw Failure("cannot write '" + path + "': " + errno_text(errno));
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) throw Failure("cannot write '" + path + "': " + errno_text(errno));
}

// Creates `path` with `mode`; never replaces an existing file.
void write_new_file(const std::string& path, const std::string& text, unsigned mode) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW,
                        static_cast<mode_t>(mode));
  if (fd < 0) {
    if (errno == EEXIST) {
      throw Failure("'" + path + "' exists: refusing to overwrite a key (remove it, or name "
                    "another file)");
    }
    throw Failure("cannot create '" + path + "': " + errno_text(errno));
  }
  try {
    if (::fchmod(fd, static_cast<mode_t>(mode)) != 0) {
      throw Failure("cannot set the mode of '" + path + "': " + errno_text(errno));
    }
    write_all(fd, text, path);
  } catch (...) {
    ::close(fd);
    ::unlink(path.c_str());
    throw;
  }
  ::close(fd);
}

// Writes `text` next to `path` and renames it over `path`, so that a reader
// (rotsyncd's reload) sees the old file or the new one, never half of one.
// The group of the file it replaces is kept when this user may set it.
void replace_file(const std::string& path, const std::string& text, unsigned mode,
                  const std::optional<struct stat>& old) {
  const std::size_t slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
  const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  std::string temp = dir + "/." + base + ".tmp-XXXXXX";
  const int fd = ::mkostemp(temp.data(), O_CLOEXEC);
  if (fd < 0) throw Failure("cannot write a file in '" + dir + "': " + errno_text(errno));
  try {
    if (::fchmod(fd, static_cast<mode_t>(mode)) != 0) {
      throw Failure("cannot set the mode of '" + temp + "': " + errno_text(errno));
    }
    if (old && old->st_gid != ::getegid()) {
      (void)::fchown(fd, static_cast<uid_t>(-1), old->st_gid);  // best effort
    }
    write_all(fd, text, temp);
    ::close(fd);
  } catch (...) {
    ::close(fd);
    ::unlink(temp.c_str());
    throw;
  }
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(temp.c_str());
    throw Failure("cannot replace '" + path + "': " + errno_text(err));
  }
}

// The text of the JWK Set file, or "" when it does not exist (st: its
// stat). A Failure when it exists but cannot be read or is not a small
// regular file.
std::string read_jwks(const std::string& path, std::optional<struct stat>& st) {
  struct stat s {};
  if (::stat(path.c_str(), &s) != 0) {
    if (errno == ENOENT) return {};
    throw Failure("cannot read '" + path + "': " + errno_text(errno));
  }
  st = s;
  if (!S_ISREG(s.st_mode)) throw Failure("'" + path + "' is not a regular file");
  if (static_cast<std::uint64_t>(s.st_size) > kMaxJwksBytes) {
    throw Failure("'" + path + "' is larger than a JWK Set may be (" +
                  std::to_string(kMaxJwksBytes) + " bytes)");
  }
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Failure("cannot read '" + path + "': " + errno_text(errno));
  std::string text;
  char buf[8192];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      wipe(text);
      throw Failure("cannot read '" + path + "': " + errno_text(err));
    }
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    if (text.size() > kMaxJwksBytes) {
      ::close(fd);
      wipe(text);
      throw Failure("'" + path + "' is larger than a JWK Set may be");
    }
  }
  explicit_bzero(buf, sizeof buf);
  ::close(fd);
  return text;
}

// --- keygen -----------------------------------------------------------------------

void add_keygen(CLI::App& group, const Env& env) {
  struct Options {
    std::string alg;
    std::string kid;
    std::string private_path;
    std::string jwks_path;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = group.add_subcommand(
      "keygen", "Make a signing key: the private JWK, and its public part in rotsyncd's key set");
  cmd->add_option("--alg", o->alg,
                  "EdDSA (Ed25519: rotsyncd holds only the public key; preferred) or HS256 "
                  "(a shared secret)")
      ->required()
      ->check(CLI::IsMember({"EdDSA", "HS256"}, CLI::ignore_case))
      ->option_text("EdDSA|HS256 REQUIRED");
  cmd->add_option("--kid", o->kid,
                  "The key's id, 1 to 128 printable ASCII characters, e.g. 2026-12; tokens "
                  "name their key by it")
      ->required()
      ->option_text("KID REQUIRED");
  cmd->add_option("--private", o->private_path,
                  "Write the private JWK here (created with mode 0600; never overwritten)")
      ->required()
      ->option_text("FILE REQUIRED");
  cmd->add_option("--jwks", o->jwks_path,
                  "Add the public JWK (HS256: the secret) to this JWK Set file, rotsyncd's "
                  "--auth-keys (created if missing)")
      ->option_text("FILE");
  cmd->add_flag("--json", o->json, "Print what was written as JSON");
  cmd->footer(
      "The JWK Set is replaced by rename (rotsyncd reloads it on change or SIGHUP),\n"
      "with mode 0600 if it holds an HS256 secret, else 0644. A kid already in it\n"
      "is an error, and then nothing is written. Mint tokens with\n"
      "  rotsync token mint --key FILE --sub S --ttl 1h ...\n\n" +
      std::string(kFooter));
  set_body(cmd, env, [o, env] {
    std::string alg = o->alg;
    for (char& c : alg) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    const auth::Algorithm algorithm =
        alg == "HS256" ? auth::Algorithm::kHS256 : auth::Algorithm::kEdDSA;
    absl::StatusOr<auth::GeneratedKey> key = auth::generate_key(algorithm, o->kid);
    if (!key.ok()) {
      if (key.status().code() == absl::StatusCode::kInvalidArgument) {
        throw UsageError("--kid", std::string(key.status().message()));
      }
      throw Failure(std::string(key.status().message()));
    }
    // The key set first: a kid already there, or a file that is not a JWK
    // Set, stops everything before a file is written.
    std::string jwks;
    std::optional<struct stat> old;
    unsigned jwks_mode = 0;
    std::size_t keys = 0;
    if (!o->jwks_path.empty()) {
      std::string existing = read_jwks(o->jwks_path, old);
      absl::StatusOr<std::string> set = auth::add_to_key_set(existing, key->public_jwk);
      wipe(existing);
      if (!set.ok()) {
        wipe(key->private_jwk);
        wipe(key->public_jwk);
        if (set.status().code() == absl::StatusCode::kAlreadyExists) {
          throw Failure("'" + o->jwks_path + "' already holds a key with kid '" + o->kid +
                        "': choose another --kid (nothing was written)");
        }
        throw Failure("'" + o->jwks_path + "' is not a JWK Set rotsyncd can load: " +
                      std::string(set.status().message()) + " (nothing was written)");
      }
      jwks = *std::move(set);
      absl::StatusOr<std::shared_ptr<const auth::KeySet>> parsed = auth::KeySet::parse(jwks);
      if (!parsed.ok()) throw Failure(std::string(parsed.status().message()));
      jwks_mode = (*parsed)->has_shared_secrets() ? 0600u : 0644u;
      keys = (*parsed)->size();
    }
    write_new_file(o->private_path, key->private_jwk, 0600);
    wipe(key->private_jwk);
    wipe(key->public_jwk);
    if (!o->jwks_path.empty()) {
      try {
        replace_file(o->jwks_path, jwks, jwks_mode, old);
      } catch (const Failure&) {
        // Keep the two files consistent: no private key whose public half
        // is not where it was meant to go.
        ::unlink(o->private_path.c_str());
        wipe(jwks);
        throw;
      }
      wipe(jwks);
    }
    const std::string alg_name(auth::algorithm_name(algorithm));
    if (o->json) {
      Json doc{{"kid", o->kid},
               {"alg", alg_name},
               {"private", o->private_path},
               {"private_mode", "0600"}};
      if (!o->jwks_path.empty()) {
        doc["jwks"] = o->jwks_path;
        doc["jwks_mode"] = mode_text(jwks_mode);
        doc["jwks_keys"] = keys;
      } else {
        doc["jwks"] = nullptr;
      }
      print_json(*env.out, doc);
    } else {
      *env.out << "wrote the private key '" << o->kid << "' (" << alg_name << ") to "
               << o->private_path << " (mode 0600)\n";
      if (!o->jwks_path.empty()) {
        *env.out << "added its " << (algorithm == auth::Algorithm::kHS256 ? "secret" : "public key")
                 << " to " << o->jwks_path << " (mode " << mode_text(jwks_mode) << ", " << keys
                 << (keys == 1 ? " key" : " keys")
                 << "); rotsyncd --auth-keys reloads it when it changes\n";
      } else if (algorithm == auth::Algorithm::kEdDSA) {
        *env.out << "no --jwks: add its public key to rotsyncd's key set with --jwks next "
                    "time, or by hand (the JWK without \"d\")\n";
      } else {
        *env.out << "no --jwks: rotsyncd needs this secret in its key set (--jwks FILE)\n";
      }
    }
    env.out->flush();
  });
}

// --- mint -------------------------------------------------------------------------

// "subject: ..." from the signer -> the flag that set it.
std::string flag_of(std::string_view message) {
  constexpr std::pair<std::string_view, std::string_view> kFields[] = {
      {"issuer", "--iss"}, {"audience", "--aud"}, {"subject", "--sub"},   {"rooms", "--room"},
      {"own", "--own"},    {"ttl_s", "--ttl"},    {"not_before", "--not-before"}};
  for (const auto& [field, flag] : kFields) {
    if (message.substr(0, field.size()) == field) return std::string(flag);
  }
  return "token";
}

std::int64_t unix_now() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void add_mint(CLI::App& group, const Env& env) {
  struct Options {
    std::string key;
    std::string kid;
    std::string sub;
    std::string role = "spectator";
    std::vector<std::string> rooms;
    bool all_rooms = false;
    std::vector<std::string> own;
    std::string ttl;
    std::string iss = "rotsync-cli";
    std::string aud = "rotsync";
    std::string not_before;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = group.add_subcommand("mint", "Sign a bearer token for rotsyncd");
  cmd->add_option("--key", o->key,
                  "The private JWK file (from keygen; must not be readable by group or "
                  "others)")
      ->required()
      ->option_text("FILE REQUIRED");
  cmd->add_option("--kid", o->kid, "Check that the key's kid is this one")->option_text("KID");
  cmd->add_option("--sub", o->sub, "The principal (sub): a player's or service's id")
      ->required()
      ->option_text("S REQUIRED");
  cmd->add_option("--role", o->role,
                  "backend (everything), player (its rooms; steers what it owns) or "
                  "spectator (reads its rooms)")
      ->check(CLI::IsMember({"backend", "player", "spectator"}))
      ->capture_default_str()
      ->option_text("ROLE");
  CLI::Option* rooms =
      cmd->add_option("--room", o->rooms, "A room it may use (repeat for several)")
          ->allow_extra_args(false)
          ->option_text("R");
  cmd->add_flag("--all-rooms", o->all_rooms, "Every room (\"rooms\": \"*\")")->excludes(rooms);
  cmd->add_option("--own", o->own,
                  "An owner label it may act for, besides its sub (repeat for several)")
      ->allow_extra_args(false)
      ->option_text("LABEL");
  cmd->add_option("--ttl", o->ttl,
                  "Lifetime from now (exp - iat), e.g. 1h, 30m, 90s; rotsyncd refuses more "
                  "than its --auth-max-ttl (24h by default)")
      ->required()
      ->option_text("DURATION REQUIRED");
  cmd->add_option("--iss", o->iss, "Issuer (iss)")->capture_default_str()->option_text("ISS");
  cmd->add_option("--aud", o->aud, "Audience (aud); rotsyncd's --auth-audience")
      ->capture_default_str()
      ->option_text("AUD");
  cmd->add_option("--not-before", o->not_before,
                  "Valid only from this long after now (nbf)")
      ->option_text("DURATION");
  cmd->footer(
      "Prints the token (a compact JWS) on stdout, one line. Keep it secret: pass\n"
      "it on in a file or $ROTSYNC_TOKEN, not on a command line. The signature\n"
      "algorithm and kid are the key's.\n\n" +
      std::string(kFooter));
  set_body(cmd, env, [o, env] {
    auth::MintRequest r;
    r.issuer = o->iss;
    r.audience = o->aud;
    r.subject = o->sub;
    r.role = *auth::parse_role(o->role);
    for (const std::string& room : o->rooms) {
      if (room == "*") throw UsageError("--room", "'*' means every room: use --all-rooms");
    }
    r.rooms = o->all_rooms ? std::vector<std::string>{"*"} : o->rooms;
    r.own = o->own;
    r.ttl_s = parse_duration_s(o->ttl, "--ttl");
    if (r.ttl_s <= 0) throw UsageError("--ttl", "must be more than 0s");
    r.now_unix_s = unix_now();
    if (!o->not_before.empty()) {
      const std::int64_t nb = parse_duration_s(o->not_before, "--not-before");
      if (nb >= r.ttl_s) {
        throw UsageError("--not-before", "the token would expire (--ttl " + o->ttl +
                                             ") before it becomes valid");
      }
      r.not_before = r.now_unix_s + nb;
    }
    absl::StatusOr<auth::SigningKey> key = auth::load_signing_key(o->key);
    if (!key.ok()) throw UsageError("--key", std::string(key.status().message()));
    if (!o->kid.empty() && key->kid() != o->kid) {
      throw UsageError("--kid", "the key in '" + o->key + "' has kid '" + key->kid() +
                                    "', not '" + o->kid + "'");
    }
    absl::StatusOr<std::string> token = auth::mint(*key, r);
    if (!token.ok()) {
      if (token.status().code() == absl::StatusCode::kInvalidArgument) {
        const std::string why(token.status().message());
        throw UsageError(flag_of(why), why);
      }
      throw Failure(std::string(token.status().message()));
    }
    if (r.ttl_s > 86400) {
      *env.err << "rotsync token mint: warning: --ttl " << o->ttl
               << " is over 24h, rotsyncd's default --auth-max-ttl: it refuses such a token "
                  "unless it was started with a longer one\n";
    }
    *env.out << *token << "\n";
    env.out->flush();
    wipe(*token);
  });
}

// --- inspect ----------------------------------------------------------------------

std::string utc_date(std::int64_t unix_s) {
  const std::time_t t = static_cast<std::time_t>(unix_s);
  std::tm tm{};
  if (::gmtime_r(&t, &tm) == nullptr) return "";
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// All of stdin, at most 64 KiB (a token is at most 4 KiB for rotsyncd).
std::string read_stdin() {
  std::string all;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(STDIN_FILENO, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw UsageError("TOKEN", "cannot read stdin: " + errno_text(errno));
    if (n == 0) break;
    all.append(buf, static_cast<std::size_t>(n));
    if (all.size() > 65536) throw UsageError("TOKEN", "stdin holds more than 64 KiB");
  }
  return all;
}

Json decode_segment(std::string_view segment, const std::string& name) {
  std::optional<std::string> bytes = auth::base64url_decode(segment);
  if (!bytes) {
    throw UsageError("TOKEN", "the " + name + " is not base64url (RFC 4648, unpadded)");
  }
  Json doc = Json::parse(*bytes, nullptr, /*allow_exceptions=*/false);
  wipe(*bytes);
  if (doc.is_discarded() || !doc.is_object()) {
    throw UsageError("TOKEN", "the " + name + " is not a JSON object");
  }
  return doc;
}

void add_inspect(CLI::App& group, const Env& env) {
  auto text = std::make_shared<std::string>();
  CLI::App* cmd = group.add_subcommand(
      "inspect", "Show a token's header and claims, WITHOUT verifying its signature");
  cmd->add_option("token", *text,
                  "The token; - reads it from stdin; default $ROTSYNC_TOKEN")
      ->option_text("TOKEN");
  cmd->footer(
      "Prints one JSON object: \"verified\": false (the signature is not checked:\n"
      "anyone can write any claims; only rotsyncd, with the key, can tell whether\n"
      "they are genuine), the header, the claims, and iat, nbf and exp as UTC\n"
      "dates with whether the token has expired by this machine's clock.\n\n" +
      std::string(kFooter));
  set_body(cmd, env, [text, env] {
    std::string t = *text;
    if (t == "-") {
      t = read_stdin();
    } else if (t.empty()) {
      const char* from_env = std::getenv("ROTSYNC_TOKEN");
      if (from_env == nullptr || *from_env == '\0') {
        throw UsageError("TOKEN", "give a token, - for stdin, or set ROTSYNC_TOKEN");
      }
      t = from_env;
    }
    const std::size_t first = t.find_first_not_of(" \t\r\n");
    const std::size_t last = t.find_last_not_of(" \t\r\n");
    const std::string_view token_text =
        first == std::string::npos ? std::string_view{}
                                   : std::string_view(t).substr(first, last - first + 1);
    std::vector<std::string_view> parts;
    std::size_t start = 0;
    for (;;) {
      const std::size_t dot = token_text.find('.', start);
      parts.push_back(token_text.substr(start, dot == std::string_view::npos ? dot : dot - start));
      if (dot == std::string_view::npos) break;
      start = dot + 1;
    }
    if (token_text.empty() || parts.size() != 3) {
      throw UsageError("TOKEN", "is not a compact JWS: expected 3 segments separated by dots, "
                                "got " + std::to_string(token_text.empty() ? 0 : parts.size()));
    }
    Json header = decode_segment(parts[0], "header");
    Json claims = decode_segment(parts[1], "claims segment");
    const std::optional<std::string> signature = auth::base64url_decode(parts[2]);
    if (!signature) throw UsageError("TOKEN", "the signature is not base64url");
    Json doc;
    doc["verified"] = false;
    doc["note"] =
        "the signature was NOT verified: these are the token's claims as written, not proof "
        "of anything";
    doc["header"] = std::move(header);
    doc["claims"] = claims;
    Json dates = Json::object();
    const std::int64_t now = unix_now();
    for (const char* name : {"iat", "nbf", "exp"}) {
      if (claims.contains(name) && claims[name].is_number()) {
        const double v = claims[name].get<double>();
        if (v > -1e12 && v < 1e12) dates[name] = utc_date(static_cast<std::int64_t>(v));
      }
    }
    doc["dates"] = std::move(dates);
    if (claims.contains("exp") && claims["exp"].is_number()) {
      const double exp = claims["exp"].get<double>();
      doc["expired"] = exp < static_cast<double>(now);
      doc["expires_in_s"] = static_cast<std::int64_t>(exp) - now;
    }
    doc["signature_bytes"] = signature->size();
    *env.out << doc.dump(2) << "\n";
    env.out->flush();
    wipe(t);
  });
}

}  // namespace

void add_token_commands(CLI::App& app, std::ostream& out, std::ostream& err, int& exit_status) {
  const Env env{&out, &err, &exit_status};
  CLI::App* token = app.add_subcommand(
      "token", "Signing keys and bearer tokens for rotsyncd --auth-keys (no server needed)");
  token->require_subcommand(1);
  token->footer(
      "  rotsync token keygen --alg EdDSA --kid 2026-12 --private backend.jwk "
      "--jwks keys.jwks\n"
      "  rotsync token mint --key backend.jwk --sub alice --role player --room "
      "match-1 --ttl 1h\n"
      "  rotsync token inspect - < token.jwt     (or no TOKEN: $ROTSYNC_TOKEN)\n\n" +
      std::string(kFooter));
  add_keygen(*token, env);
  add_mint(*token, env);
  add_inspect(*token, env);
}

}  // namespace rotsync::cli
