// The rotsync subcommands that talk to a server (rotsync.v1 over gRPC,
// through rotsync::client):
//
//   create-room ID [--tick-hz HZ]          get-room ID
//   list-rooms                             delete-room ID
//   create-object ROOM ID [--quat X Y Z W] [--max-speed-rad RAD_PER_S |
//       --max-speed-deg DEG_PER_S] [--owner S] [--position X Y Z]
//   get ROOM OBJECT      list ROOM         delete ROOM OBJECT
//   set-speed ROOM OBJECT SPEED (--degrees | --radians)
//   set-target ROOM OBJECT <one form> [--degrees | --radians] [--snap] ...
//   watch ROOM [--objects a,b] [--euler SEQ] [--count N] [--duration S]
//
// Every one takes --server HOST:PORT (default 127.0.0.1:50051, or any gRPC
// target) and --json. Output: human text by default; with --json one JSON
// document on one line (watch: one JSON document per frame, "JSON lines").
// Quaternions are x y z w. An angle or angular speed read from the command
// line needs its unit (cli/units.h): --degrees or --radians, required with
// set-target's Euler and axis-angle forms and set-speed's SPEED, or named
// in the option (--max-speed-rad, --max-speed-deg). Printed speeds are
// radians per second (cli/output.h, rotsync/math/types.h).
//
// Exit statuses (cli/run.h's, plus one):
//   0  kExitOk           done (watch: also when stopped by --count,
//                        --duration, SIGINT or SIGTERM)
//   1  kExitFailure      the server refused the request; one line on stderr
//                        "rotsync <cmd>: <CODE>: <message>", CODE being the
//                        gRPC status name (NOT_FOUND, INVALID_ARGUMENT, ...)
//   2  kExitUsage        bad input caught before anything was sent (run.h)
//   3  kExitUnavailable  the server could not be reached or stopped serving
//                        (UNAVAILABLE; the same one-line message), so that
//                        scripts can retry on 3 and give up on 1
#pragma once

#include <iosfwd>

#include <CLI/CLI.hpp>

namespace rotsync::cli {

inline constexpr int kExitUnavailable = 3;

// Adds the subcommands to app. Results go to `out`, server errors to `err`
// (both must outlive app). run() (run.h) only sees parse errors and
// exceptions, so the status of a server error is stored in `exit_status`
// (which must outlive app too); main() returns it when run() returns
// kExitOk.
void add_rpc_commands(CLI::App& app, std::ostream& out, std::ostream& err,
                      int& exit_status);

}  // namespace rotsync::cli
