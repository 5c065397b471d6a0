// build/bin/rotsync: wires the subcommand groups into one CLI11 app and runs
// it. Exit statuses: cli/run.h.
#include <iostream>

#include <CLI/CLI.hpp>

#include "cli/math_commands.h"
#include "cli/run.h"

int main(int argc, char** argv) {
  CLI::App app("rotsync: network rotation-interpolation service tools",
               "rotsync");
  app.require_subcommand(1);
  rotsync::cli::add_math_commands(app, std::cout);
  return rotsync::cli::run(app, argc, argv, std::cout, std::cerr);
}
