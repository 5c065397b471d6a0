// What every server subcommand (rpc_commands.h) shares: the common options
// (--server, --json, and the credentials: --token, --token-file, --tls...),
// connecting, running a body that may fail on the server, and printing a
// result as text or JSON.
#pragma once

#include <exception>
#include <functional>
#include <ostream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "cli/output.h"
#include "rotsync/client/client.h"

namespace rotsync::cli::rpc_internal {

using Words = std::vector<std::string>;

inline constexpr const char* kDefaultServer = "127.0.0.1:50051";

// Where a command writes, and where it leaves a server error's exit status.
struct Env {
  std::ostream* out;
  std::ostream* err;
  int* exit_status;
};

// A status from the server (or from gRPC), thrown out of a command's body
// and turned into one line on stderr by the command's callback.
class ServerError : public std::exception {
 public:
  explicit ServerError(absl::Status status) : status_(std::move(status)) {}
  const absl::Status& status() const noexcept { return status_; }
  const char* what() const noexcept override { return "server error"; }

 private:
  absl::Status status_;
};

// The value of r, or a ServerError carrying its status.
template <typename T>
T or_fail(absl::StatusOr<T> r) {
  if (!r.ok()) throw ServerError(r.status());
  return *std::move(r);
}

void or_fail(const absl::Status& s);

// The server address when --server is not given: $ROTSYNC_SERVER when it is
// set and not empty, else kDefaultServer.
std::string default_server();

// The options every server subcommand takes.
struct Common {
  std::string server = default_server();
  bool json = false;
  // Credentials. The token: --token, else --token-file, else
  // $ROTSYNC_TOKEN (not both flags). TLS: on with --tls, --tls-ca or
  // --tls-cert.
  std::string token;
  bool token_given = false;  // --token appeared, even as --token ""
  std::string token_file;
  bool tls = false;
  std::string tls_ca;
  std::string tls_cert;
  std::string tls_key;
  std::string tls_server_name;
  bool allow_plaintext_token = false;
};

// Adds --server, --json and the credential options, stored in c.
void add_common(CLI::App* cmd, Common& c);

// The command's help ends with its own notes (if any) and the conventions
// and exit statuses.
void add_notes(CLI::App* cmd, std::string_view notes);

// A client for --server with the credentials asked for. UsageError (exit 2,
// nothing sent) for an empty --server or token, a --token-file or TLS file
// that cannot be read, --tls-cert without --tls-key (or the reverse),
// --tls-server-name without TLS, and a token that would go in clear to an
// address that is not loopback (without TLS or --allow-plaintext-token).
client::Client connect(const Common& c);

// The command's body runs in its CLI11 callback; a ServerError becomes
// "rotsync <cmd>: <CODE>: <message>" and the exit status. UsageError and
// other exceptions go on to run().
void set_body(CLI::App* cmd, const Env& env, std::function<void()> body);

// An option of exactly n words, shown in the help as `type_name`.
CLI::Option* add_words(CLI::App* cmd, const std::string& name, Words& words,
                       int n, const std::string& type_name,
                       const std::string& description);

// The positionals ROOM OBJECT and the common options, for the commands on
// one object.
struct RoomObject {
  Common common;
  std::string room;
  std::string object;
};

void add_room_object(CLI::App* cmd, RoomObject& o);

// Prints `doc` (with --json) or `text` on env.out, and flushes it.
void print(const Env& env, bool json, const Json& doc, const std::string& text);

}  // namespace rotsync::cli::rpc_internal
