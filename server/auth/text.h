// Text rules shared by the auth library: the API's id rule for the strings
// a token names (sub, rooms, owner labels), and quoting for messages.
//
// The id rule is the one of server/codec/ids.h (1 to 128 bytes of strict
// UTF-8 without control characters), restated here because this library
// sits below the codec and must not depend on it; both read text with
// server/text/utf8.h.
//
// Thread-safety: pure functions.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace rotsync::auth {

inline constexpr std::size_t kMaxIdBytes = 128;

// Empty when `value` is 1..max_bytes bytes of strict UTF-8 (RFC 3629: no
// overlong forms, no surrogates, nothing above U+10FFFF) without control
// characters (U+0000..U+001F, U+007F, U+0080..U+009F); otherwise what is
// wrong, without quoting the value: "must not be empty", "is 129 bytes; the
// maximum is 128", "must be valid UTF-8", "must not contain control
// characters".
std::string id_problem(std::string_view value, std::size_t max_bytes = kMaxIdBytes);

// `value` in single quotes, safe to put in a log line or a client message
// whatever it holds: a backslash and a quote are escaped (\\ and \'), a
// control character or a byte that is not part of valid UTF-8 is written
// \xNN, other UTF-8 is kept. Only the first max_bytes bytes of `value` are
// shown (cut on a character boundary), followed by "..." after the closing
// quote when some were left out. For strings an attacker chooses (a token's
// kid, alg, iss) use the default 64.
std::string quote(std::string_view value, std::size_t max_bytes = 64);

}  // namespace rotsync::auth
