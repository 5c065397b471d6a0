// JSON parsing for everything the auth library reads from outside: token
// headers and payloads, JWK and JWK Set files.
//
// nlohmann::json keeps the last of two members with the same name; another
// JWT library may keep the first, so a token with two "alg" or two "exp"
// members could mean one thing here and another elsewhere. RFC 7515
// section 5.2 and RFC 7519 section 4 allow refusing them; this parser
// refuses them at any depth, and bounds nesting.
//
// Internal to rotsync::auth. Thread-safety: pure functions.
#pragma once

#include <cstddef>
#include <string_view>

#include <absl/status/statusor.h>
#include <nlohmann/json.hpp>

namespace rotsync::auth {

inline constexpr std::size_t kMaxJsonDepth = 64;

// The JSON value of `text` (RFC 8259; no comments, no trailing commas, the
// whole text), or INVALID_ARGUMENT:
//   "is not valid JSON (syntax error at byte 17)"
//   "has a duplicate member 'alg'"        (the name quoted with quote())
//   "is nested deeper than 64 levels"
// Messages never quote the text itself, which may hold a secret. Never
// throws.
absl::StatusOr<nlohmann::json> parse_strict_json(std::string_view text);

}  // namespace rotsync::auth
