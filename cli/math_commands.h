// `rotsync math ...`: the orientation math library on the command line, no
// server needed.
//
//   convert   quaternion <-> Euler angles (12 sequences) <-> axis-angle <->
//             matrix
//   explain   a quaternion in words
//   angle     3D angle between two orientations
//   slerp     spherical interpolation
//   between   shortest-arc rotation between two directions
//   look-at   orientation looking along a direction
//   towards   rate-limited turn, step by step
//   rotate    a point by a quaternion
//   compose   two rotations, the first given applied first
//
// Each prints human text, or with --json one JSON document (formats:
// output.h). Bad input is a UsageError (run.h): exit status 2 and one line on
// stderr naming the option and the value.
#pragma once

#include <iosfwd>

#include <CLI/CLI.hpp>

namespace rotsync::cli {

// Adds the `math` subcommand, with its subcommands, to app. Results are
// written to `out`, which must outlive app. Returns the `math` subcommand.
CLI::App* add_math_commands(CLI::App& app, std::ostream& out);

}  // namespace rotsync::cli
