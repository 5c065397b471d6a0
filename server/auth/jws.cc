#include "server/auth/jws.h"

#include <algorithm>
#include <exception>
#include <optional>
#include <utility>

#include <absl/strings/match.h>
#include <nlohmann/json.hpp>

#include "server/auth/base64url.h"
#include "server/auth/strict_json.h"
#include "server/auth/text.h"

namespace rotsync::auth {
namespace {

using nlohmann::json;

TokenError malformed(std::string message) {
  return TokenError{Failure::kMalformed, std::move(message)};
}

constexpr std::string_view kBase64Rule = "(RFC 4648 section 5, unpadded)";

// Checks the decoded header and fills alg and kid.
std::optional<TokenError> read_header(JwsParts& parts) {
  absl::StatusOr<json> header = parse_strict_json(parts.header_json);
  if (!header.ok()) {
    return malformed("token header " + std::string(header.status().message()));
  }
  if (!header->is_object()) return malformed("token header must be a JSON object");
  const auto alg = header->find("alg");
  if (alg == header->end()) return malformed("token header has no \"alg\"");
  if (!alg->is_string()) return malformed("token header \"alg\" must be a string");
  parts.alg = alg->get<std::string>();
  if (const auto kid = header->find("kid"); kid != header->end()) {
    if (!kid->is_string()) return malformed("token header \"kid\" must be a string");
    parts.has_kid = true;
    parts.kid = kid->get<std::string>();
  }
  if (const auto typ = header->find("typ"); typ != header->end()) {
    if (!typ->is_string() ||
        !absl::EqualsIgnoreCase(typ->get_ref<const std::string&>(), "JWT")) {
      return malformed("token header \"typ\" must be \"JWT\", got " +
                       (typ->is_string() ? quote(typ->get_ref<const std::string&>())
                                         : std::string("a ") + typ->type_name()));
    }
  }
  if (header->contains("crit")) {
    return malformed(
        "token header has \"crit\": rotsync understands no JWS extension "
        "(RFC 7515 section 4.1.11)");
  }
  if (header->contains("b64")) {
    return malformed("token header has \"b64\": unencoded payloads (RFC 7797) are not "
                     "supported");
  }
  return std::nullopt;
}

}  // namespace

JwsResult parse_jws(std::string_view token) try {
  const auto segments = std::count(token.begin(), token.end(), '.') + 1;
  if (segments != 3) {
    std::string message = "token must be 3 base64url segments separated by '.' (a "
                          "compact JWS), got " +
                          std::to_string(segments);
    if (segments == 5) message += " (an encrypted JWE, which rotsync does not read)";
    return malformed(std::move(message));
  }
  const std::size_t dot1 = token.find('.');
  const std::size_t dot2 = token.find('.', dot1 + 1);
  const std::string_view header_b64 = token.substr(0, dot1);
  const std::string_view payload_b64 = token.substr(dot1 + 1, dot2 - dot1 - 1);
  const std::string_view signature_b64 = token.substr(dot2 + 1);

  JwsParts parts;
  parts.signing_input = token.substr(0, dot2);
  if (header_b64.empty()) return malformed("token header segment is empty");
  std::optional<std::string> header = base64url_decode(header_b64);
  if (!header) {
    return malformed("token header is not base64url " + std::string(kBase64Rule));
  }
  parts.header_json = std::move(*header);
  if (std::optional<TokenError> e = read_header(parts)) return *std::move(e);
  if (parts.alg == "none") {
    return TokenError{Failure::kAlgorithm,
                      "token alg 'none' (an unsigned token) is never accepted"};
  }

  std::optional<std::string> payload = base64url_decode(payload_b64);
  if (!payload) {
    return malformed("token payload is not base64url " + std::string(kBase64Rule));
  }
  parts.payload = std::move(*payload);
  if (signature_b64.empty()) return malformed("token signature segment is empty");
  std::optional<std::string> signature = base64url_decode(signature_b64);
  if (!signature) {
    return malformed("token signature is not base64url " + std::string(kBase64Rule));
  }
  parts.signature = std::move(*signature);
  return parts;
} catch (const std::exception&) {
  // The boundary: nothing nlohmann or an allocation throws leaves here.
  return malformed("token could not be read");
}

}  // namespace rotsync::auth
