// What every server subcommand shares: common options, help footer,
// connecting, turning server errors into exit statuses, printing.
#include "cli/rpc_common.h"

#include <cstdlib>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <string_view>
#include <utility>

#include <CLI/CLI.hpp>
#include <grpc/support/log.h>

#include "absl/status/status.h"
#include "cli/output.h"
#include "cli/rpc_commands.h"
#include "cli/run.h"
#include "rotsync/client/client.h"

namespace rotsync::cli::rpc_internal {
namespace {

constexpr std::string_view kFooter =
    "Conventions:\n"
    "  Quaternions are written x y z w (scalar last); frames are "
    "right-handed,\n"
    "  world = q * local. An angle or angular speed given on the command\n"
    "  line needs its unit: --degrees or --radians, or an option named with\n"
    "  it (--max-speed-deg); speeds are per second, and printed in radians\n"
    "  per second. Euler sequences: upper case intrinsic (YXZ), lower case\n"
    "  extrinsic (xyz). Orientations from the server are single precision.\n"
    "Credentials: rotsyncd with --auth-keys needs a bearer token on every "
    "call:\n"
    "  $ROTSYNC_TOKEN or --token-file FILE (re-read when the file changes) "
    "are\n"
    "  preferred; --token TOKEN is visible to other users of this machine in "
    "ps\n"
    "  and /proc. Tokens are never sent in clear beyond loopback: add TLS "
    "(--tls-ca\n"
    "  FILE, or --tls for the system's CAs), or --allow-plaintext-token. "
    "mTLS:\n"
    "  --tls-cert FILE --tls-key FILE (a backend's client certificate). "
    "The server\n"
    "  address defaults to $ROTSYNC_SERVER when set.\n"
    "Exit status: 0 ok; 1 the server refused (\"rotsync CMD: CODE: "
    "message\",\n"
    "  UNAUTHENTICATED and PERMISSION_DENIED included); 2 bad input (nothing "
    "sent);\n"
    "  3 the server is unreachable (UNAVAILABLE; also a failed TLS "
    "handshake).";

}  // namespace

void or_fail(const absl::Status& s) {
  if (!s.ok()) throw ServerError(s);
}

std::string default_server() {
  const char* env = std::getenv("ROTSYNC_SERVER");
  return env != nullptr && *env != '\0' ? std::string(env) : std::string(kDefaultServer);
}

void add_common(CLI::App* cmd, Common& c) {
  cmd->add_option("--server", c.server,
                  "Server address HOST:PORT (or any gRPC target); default "
                  "$ROTSYNC_SERVER, else 127.0.0.1:50051")
      ->default_str(c.server)
      ->option_text("HOST:PORT");
  cmd->add_flag("--json", c.json, "Print JSON instead of text");
  const std::string group = "Credentials";
  CLI::Option* token =
      cmd->add_option("--token", c.token,
                      "Bearer token (a JWT) for every call. Visible to other users in ps: "
                      "prefer $ROTSYNC_TOKEN or --token-file")
          ->option_text("TOKEN")
          ->each([&c](const std::string&) { c.token_given = true; })
          ->group(group);
  cmd->add_option("--token-file", c.token_file,
                  "Read the bearer token from FILE (whitespace around it ignored; re-read "
                  "when it changes)")
      ->option_text("FILE")
      ->excludes(token)
      ->group(group);
  cmd->add_flag("--tls", c.tls,
                "Use TLS, checking the server's certificate against the system's CAs "
                "(implied by --tls-ca and --tls-cert)")
      ->group(group);
  cmd->add_option("--tls-ca", c.tls_ca,
                  "Use TLS, checking the server's certificate against the CAs in FILE (PEM)")
      ->option_text("FILE")
      ->group(group);
  cmd->add_option("--tls-cert", c.tls_cert,
                  "Client certificate chain for mTLS (PEM); needs --tls-key")
      ->option_text("FILE")
      ->group(group);
  cmd->add_option("--tls-key", c.tls_key, "Private key of --tls-cert (PEM)")
      ->option_text("FILE")
      ->group(group);
  cmd->add_option("--tls-server-name", c.tls_server_name,
                  "The name the server's certificate must carry, when it is not the "
                  "address's host")
      ->option_text("NAME")
      ->group(group);
  cmd->add_flag("--allow-plaintext-token", c.allow_plaintext_token,
                "Send the token without TLS to an address that is not loopback (when "
                "something else encrypts the link)")
      ->group(group);
}

void add_notes(CLI::App* cmd, std::string_view notes) {
  cmd->footer(std::string(notes) + (notes.empty() ? "" : "\n\n") +
              std::string(kFooter));
}

namespace {

// "TlsFiles.root_ca_path '/x': does not exist" -> "'/x' does not exist":
// the flag is named by the UsageError.
std::string without_field(std::string_view message) {
  const std::size_t quote = message.find('\'');
  std::string m(quote == std::string_view::npos ? message : message.substr(quote));
  if (const std::size_t end = m.find("': "); end != std::string::npos) m.erase(end + 1, 1);
  return m;
}

std::string_view trimmed_token(std::string_view s) {
  constexpr std::string_view kSpace = " \t\r\n\f\v";
  const std::size_t first = s.find_first_not_of(kSpace);
  if (first == std::string_view::npos) return {};
  return s.substr(first, s.find_last_not_of(kSpace) - first + 1);
}

client::TokenSource token_source(const Common& c) {
  if (!c.token_file.empty()) {
    client::TokenSource file = client::token_file(c.token_file);
    // Read once now, so that a missing or empty file is bad input (exit 2)
    // rather than a failure after the connection is made.
    if (absl::StatusOr<std::string> t = file(); !t.ok()) {
      std::string why(t.status().message());
      const std::string prefix = "token file '" + c.token_file + "': ";
      if (why.rfind(prefix, 0) == 0) why = why.substr(prefix.size());
      throw UsageError("--token-file", "'" + c.token_file + "' " + why);
    }
    return file;
  }
  std::string token = c.token;
  std::string field = "--token";
  if (c.token_given) {
    // --token "" is a mistake, caught below.
  } else if (token.empty()) {
    const char* env = std::getenv("ROTSYNC_TOKEN");
    if (env == nullptr || *env == '\0') {
      // No token at all is fine (mTLS, or a server without authentication).
      return {};
    }
    token = env;
    field = "ROTSYNC_TOKEN";
  }
  // As the library would refuse it at the first call (UNAUTHENTICATED),
  // but before anything is sent. The message never shows the token.
  const std::string_view t = trimmed_token(token);
  if (t.empty()) throw UsageError(field, "is empty");
  for (std::size_t i = 0; i < t.size(); ++i) {
    const auto b = static_cast<unsigned char>(t[i]);
    if (b < 0x21 || b > 0x7E) {
      throw UsageError(field, "the token has a character that cannot be sent at position " +
                                  std::to_string(i) + " (tokens are visible ASCII)");
    }
  }
  return client::static_token(std::move(token));
}

// gRPC's own log lines (a failed TLS handshake is logged at ERROR) would
// break the one-line error the command prints, which carries the same
// reason in its status message. GRPC_VERBOSITY set by hand keeps them.
void quiet_grpc_logs() {
  const char* verbosity = std::getenv("GRPC_VERBOSITY");
  if (verbosity == nullptr || *verbosity == '\0') {
    gpr_set_log_function([](gpr_log_func_args*) {});
  }
}

}  // namespace

client::Client connect(const Common& c) {
  quiet_grpc_logs();
  if (c.server.empty()) {
    throw UsageError("--server", "must not be empty; expected HOST:PORT");
  }
  client::ConnectOptions options;
  options.token = token_source(c);
  options.allow_plaintext_token = c.allow_plaintext_token;
  if (c.tls_cert.empty() != c.tls_key.empty()) {
    throw UsageError(c.tls_cert.empty() ? "--tls-key" : "--tls-cert",
                     "a client certificate needs both --tls-cert and --tls-key");
  }
  const bool tls = c.tls || !c.tls_ca.empty() || !c.tls_cert.empty();
  if (!c.tls_server_name.empty() && !tls) {
    throw UsageError("--tls-server-name", "needs TLS: add --tls-ca FILE (or --tls)");
  }
  if (tls) {
    client::TlsFiles files;
    files.root_ca_path = c.tls_ca;
    files.cert_chain_path = c.tls_cert;
    files.private_key_path = c.tls_key;
    absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> creds =
        client::tls_credentials(files);
    if (!creds.ok()) {
      const std::string m(creds.status().message());
      const char* field = m.find("root_ca_path") != std::string::npos      ? "--tls-ca"
                          : m.find("cert_chain_path") != std::string::npos ? "--tls-cert"
                                                                           : "--tls-key";
      throw UsageError(field, without_field(m));
    }
    options.credentials = *std::move(creds);
    options.tls_server_name = c.tls_server_name;
  }
  absl::StatusOr<client::Client> client = client::Client::connect(c.server, std::move(options));
  if (client.status().code() == absl::StatusCode::kFailedPrecondition) {
    throw UsageError("--token",
                     "refusing to send the token in clear to " + c.server +
                         ", which is not a loopback address: use TLS (--tls-ca FILE, or "
                         "--tls), or --allow-plaintext-token if something else encrypts "
                         "the link");
  }
  return or_fail(std::move(client));
}

void set_body(CLI::App* cmd, const Env& env, std::function<void()> body) {
  const std::string path = "rotsync " + cmd->get_name();
  cmd->callback([env, path, body = std::move(body)] {
    try {
      body();
    } catch (const ServerError& e) {
      env.out->flush();
      const absl::StatusCode code = e.status().code();
      *env.err << path << ": " << absl::StatusCodeToString(code) << ": "
               << e.status().message() << "\n";
      *env.exit_status = code == absl::StatusCode::kUnavailable
                             ? kExitUnavailable
                             : kExitFailure;
    }
  });
}

CLI::Option* add_words(CLI::App* cmd, const std::string& name, Words& words,
                       int n, const std::string& type_name,
                       const std::string& description) {
  return cmd->add_option(name, words, description)
      ->expected(n)
      ->option_text(type_name);
}

void add_room_object(CLI::App* cmd, RoomObject& o) {
  cmd->add_option("room", o.room, "The room's id")
      ->required()
      ->option_text("ROOM REQUIRED");
  cmd->add_option("object", o.object, "The object's id")
      ->required()
      ->option_text("OBJECT REQUIRED");
  add_common(cmd, o.common);
}

void print(const Env& env, bool json, const Json& doc, const std::string& text) {
  if (json) {
    print_json(*env.out, doc);
  } else {
    *env.out << text;
  }
  env.out->flush();
}

}  // namespace rotsync::cli::rpc_internal
