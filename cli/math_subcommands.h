// The `rotsync math ...` subcommands, one adder each, grouped by the file
// that defines them; add_math_commands (math_commands.cc) adds them to the
// `math` subcommand in the help's order. Results go to `out`.
#pragma once

#include <ostream>

#include <CLI/CLI.hpp>

namespace rotsync::cli::math_internal {

// math_convert_explain.cc: one orientation, in another form or in words.
void add_convert(CLI::App* math, std::ostream& out);
void add_explain(CLI::App* math, std::ostream& out);

// math_angle_slerp_compose.cc: two orientations given as positionals.
void add_angle(CLI::App* math, std::ostream& out);
void add_slerp(CLI::App* math, std::ostream& out);
void add_compose(CLI::App* math, std::ostream& out);

// math_between_look_at.cc: orientations from directions.
void add_between(CLI::App* math, std::ostream& out);
void add_look_at(CLI::App* math, std::ostream& out);

// math_towards_rotate.cc: turning step by step, and rotating a point.
void add_towards(CLI::App* math, std::ostream& out);
void add_rotate(CLI::App* math, std::ostream& out);

}  // namespace rotsync::cli::math_internal
