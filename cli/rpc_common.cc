// What every server subcommand shares: common options, help footer,
// connecting, turning server errors into exit statuses, printing.
#include "cli/rpc_common.h"

#include <functional>
#include <ostream>
#include <string>
#include <string_view>
#include <utility>

#include <CLI/CLI.hpp>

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
    "Exit status: 0 ok; 1 the server refused (\"rotsync CMD: CODE: "
    "message\");\n"
    "  2 bad input (nothing sent); 3 the server is unreachable "
    "(UNAVAILABLE).";

}  // namespace

void or_fail(const absl::Status& s) {
  if (!s.ok()) throw ServerError(s);
}

void add_common(CLI::App* cmd, Common& c) {
  cmd->add_option("--server", c.server,
                  "Server address HOST:PORT (or any gRPC target)")
      ->default_str(kDefaultServer)
      ->option_text("HOST:PORT");
  cmd->add_flag("--json", c.json, "Print JSON instead of text");
}

void add_notes(CLI::App* cmd, std::string_view notes) {
  cmd->footer(std::string(notes) + (notes.empty() ? "" : "\n\n") +
              std::string(kFooter));
}

client::Client connect(const Common& c) {
  if (c.server.empty()) {
    throw UsageError("--server", "must not be empty; expected HOST:PORT");
  }
  return or_fail(client::Client::connect(c.server));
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
