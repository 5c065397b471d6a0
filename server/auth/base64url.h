// base64url (RFC 4648 section 5) without padding, as JOSE uses it
// (RFC 7515 section 2, "Base64url Encoding").
//
// Decoding is strict so that every byte string has exactly one accepted
// text: the alphabet is A-Z a-z 0-9 '-' '_' and nothing else (no '=', no
// '+' or '/', no whitespace), a length of 4k+1 is refused, and the unused
// low bits of the last character must be zero (RFC 4648 section 3.5, the
// "canonical encoding"). A token whose signature segment could be spelt two
// ways would let anyone mint a second accepted text of a token they saw.
//
// Thread-safety: pure functions.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace rotsync::auth {

// The unpadded base64url text of `bytes`: 4 characters per 3 bytes, 2 or 3
// for a final group of 1 or 2 bytes.
std::string base64url_encode(std::string_view bytes);

// The bytes of `text`, or nullopt when it is not the canonical unpadded
// base64url text of any byte string (see above). Empty text is the empty
// byte string.
std::optional<std::string> base64url_decode(std::string_view text);

}  // namespace rotsync::auth
