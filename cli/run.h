// Running the rotsync CLI11 app: exit statuses and one-line error messages,
// the same for every group of subcommands (math now, RPC later).
#pragma once

#include <iosfwd>
#include <stdexcept>
#include <string>
#include <utility>

#include <CLI/CLI.hpp>

#include "rotsync/math/result.h"

namespace rotsync::cli {

// Exit statuses of build/bin/rotsync.
inline constexpr int kExitOk = 0;
// The input was fine but the command could not do its work (an internal
// error; later: the server refused or could not be reached).
inline constexpr int kExitFailure = 1;
// Bad command line: unknown option, wrong number of values, a value that is
// not a number, or a value the math refuses (zero axis, non-unit
// quaternion...).
inline constexpr int kExitUsage = 2;

// Thrown by a subcommand's callback for input it refuses. run() prints
// "<command path>: <field>: <message>" on one line and exits with kExitUsage.
class UsageError : public std::runtime_error {
 public:
  explicit UsageError(math::Error error)
      : std::runtime_error(error.to_string()), error_(std::move(error)) {}
  UsageError(std::string field, std::string message)
      : UsageError(math::Error{std::move(field), std::move(message)}) {}

  const math::Error& error() const noexcept { return error_; }

 private:
  math::Error error_;
};

// The value of r, or a UsageError carrying its error.
template <typename T>
T value_or_throw(math::Result<T> r) {
  if (!r) throw UsageError(r.error());
  return std::move(r).value();
}

// Parses the command line into app and runs the callbacks of the chosen
// subcommands (CLI11 runs them at the end of the parse).
//   --help at any level: prints that level's help on `out`, returns kExitOk.
//   A CLI11 parse error or a UsageError: one line on `err`, kExitUsage.
// Numbers written "-.5" are read as "-0.5" (CLI11 alone takes them for
// options).
//   Any other exception: one line on `err`, kExitFailure.
int run(CLI::App& app, int argc, const char* const* argv, std::ostream& out,
        std::ostream& err);

}  // namespace rotsync::cli
