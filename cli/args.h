// Numbers and math values from command-line words. Every function throws
// UsageError (run.h) naming the field and the offending word, so that a
// subcommand reads its input in straight-line code.
//
// `field` is the name the user typed ("--quat", "--euler", "a"). Values are
// checked with rotsync/math/validate.h: what comes back is ready for the math
// (finite; quaternions unit length and canonical; directions unit length).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "rotsync/math/types.h"

namespace rotsync::cli {

// A decimal floating-point number: "1", "-0.5", "2.5e-3", "+3". The whole
// word must be the number. "inf" and "nan" are parsed (so that the check
// that follows can say "must be finite"); out-of-range words are refused.
// `component` names the value within the field ("x", "angle"), or is empty.
double parse_number(const std::string& word, std::string_view field,
                    std::string_view component = {});

// A whole number in [0, max].
std::uint64_t parse_count(const std::string& word, std::string_view field,
                          std::uint64_t max);

// Throws unless there are exactly names.size() words: "expected 3
// values (x y z), got 2: 1 2".
void require_count(std::span<const std::string> words, std::string_view field,
                   std::span<const std::string_view> names);

// Exactly names.size() words (else "expected 3 values (x y z), got 2: ..."),
// each parsed with parse_number, names[i] naming the i-th.
std::vector<double> parse_numbers(std::span<const std::string> words,
                                  std::string_view field,
                                  std::span<const std::string_view> names);

// Three words x y z, finite.
math::Vec3 parse_point(std::span<const std::string> words,
                       std::string_view field);
// Three words x y z, finite and not zero; returned unit length.
math::Vec3 parse_direction(std::span<const std::string> words,
                           std::string_view field);
// Four words x y z w, as written (no checks beyond being numbers).
math::Quat parse_quat(std::span<const std::string> words,
                      std::string_view field);
// Four words x y z w, a unit quaternion within math::kUnitNormTolerance;
// returned normalised and canonical.
math::Quat parse_unit_quat(std::span<const std::string> words,
                           std::string_view field);

// The words joined by spaces, for messages.
std::string join_words(std::span<const std::string> words);

}  // namespace rotsync::cli
