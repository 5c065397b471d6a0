// build/bin/rotsync: wires the subcommand groups into one CLI11 app and runs
// it. Exit statuses: cli/run.h, cli/rpc_commands.h for server errors and
// cli/token_commands.h for the token subcommands.
#include <iostream>

#include <absl/synchronization/mutex.h>
#include <CLI/CLI.hpp>

#include "cli/math_commands.h"
#include "cli/rpc_commands.h"
#include "cli/run.h"
#include "cli/token_commands.h"

int main(int argc, char** argv) {
  // Debian's Abseil is built without NDEBUG, so absl::Mutex (which gRPC
  // uses for all its locks) records every lock order in a deadlock
  // graph: up to 7% of a process's CPU samples in the load runs
  // (docs/BENCHMARKS.md).
  // Off before any thread starts.
  absl::SetMutexDeadlockDetectionMode(absl::OnDeadlockCycle::kIgnore);
  CLI::App app("rotsync: network rotation-interpolation service tools",
               "rotsync");
  app.require_subcommand(1);
  rotsync::cli::add_math_commands(app, std::cout);
  // A server error (or a token command's failure) is reported by the
  // command itself (run() sees only parse errors and exceptions); its exit
  // status lands here.
  int rpc_exit = rotsync::cli::kExitOk;
  rotsync::cli::add_rpc_commands(app, std::cout, std::cerr, rpc_exit);
  rotsync::cli::add_token_commands(app, std::cout, std::cerr, rpc_exit);
  const int status = rotsync::cli::run(app, argc, argv, std::cout, std::cerr);
  return status != rotsync::cli::kExitOk ? status : rpc_exit;
}
