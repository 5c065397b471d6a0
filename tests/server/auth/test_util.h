// Helpers shared by the auth tests: fixed keys, token building, status
// checks. Every key here is a fixed test value (never one in use).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <absl/status/status.h>
#include <absl/status/statusor.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server/auth/base64url.h"
#include "server/auth/key_set.h"
#include "server/auth/signer.h"
#include "server/auth/verifier.h"
#include "tests/support/status_expect.h"

namespace rotsync::auth::testing {

using nlohmann::json;

using ::rotsync::testing::message;
using ::rotsync::testing::status_of;

// The bytes a base64url text stands for (the text must be valid).
inline std::string bytes(std::string_view b64) { return base64url_decode(b64).value(); }

// RFC 8037 appendix A.1: the Ed25519 key of the JOSE examples.
inline constexpr std::string_view kEdD = "nWGxne_9WmC6hEr0kuwsxERJxWl7MmkZcDusAxyuf2A";
inline constexpr std::string_view kEdX = "11qYAYKxCrfVS_7TyWQHOg7hcvPapiMlrwIaaPcHURo";

// A second Ed25519 public key (RFC 8032 section 7.1, test 2).
inline constexpr std::string_view kEdX2 = "PUAXw-hDiVqStwqnTRt-vJyYLM8uxJaMwM1V8Sr0Zgw";

// A fixed 32-byte HS256 secret: bytes 0x01..0x20.
inline std::string hs_secret() {
  std::string s;
  for (int i = 1; i <= 32; ++i) s += static_cast<char>(i);
  return s;
}
inline std::string hs_secret_b64() { return base64url_encode(hs_secret()); }

inline json ed_public_jwk(std::string_view kid, std::string_view x = kEdX) {
  return {{"kty", "OKP"}, {"crv", "Ed25519"}, {"x", std::string(x)},
          {"kid", std::string(kid)}, {"alg", "EdDSA"}};
}
inline json ed_private_jwk(std::string_view kid) {
  json j = ed_public_jwk(kid);
  j["d"] = std::string(kEdD);
  return j;
}
inline json hs_jwk(std::string_view kid, const std::string& secret_b64 = hs_secret_b64()) {
  return {{"kty", "oct"}, {"k", secret_b64}, {"kid", std::string(kid)}, {"alg", "HS256"}};
}
inline std::string jwks(const std::vector<json>& keys) {
  return json{{"keys", keys}}.dump();
}

// .value() throws on error, which gtest reports as a failure of the test.
inline std::shared_ptr<const KeySet> key_set(const std::vector<json>& keys) {
  return KeySet::parse(jwks(keys)).value();
}
inline SigningKey signing_key(const json& private_jwk) {
  return parse_signing_jwk(private_jwk.dump()).value();
}

inline constexpr std::int64_t kNow = 1'700'000'000;

// Claims every check accepts at kNow with the default options.
inline json good_claims() {
  return {{"iss", "game"},
          {"aud", "rotsync"},
          {"sub", "alice"},
          {"role", "player"},
          {"iat", kNow - 10},
          {"exp", kNow + 3600},
          {"rooms", {"r1", "r2"}},
          {"own", {"team-a"}}};
}

// A token over arbitrary header and payload texts.
inline std::string compact(const SigningKey& key, std::string_view header,
                           std::string_view payload) {
  return sign_compact(key, header, payload).value();
}
inline std::string header_for(const SigningKey& key) {
  return json{{"alg", std::string(algorithm_name(key.algorithm()))},
              {"kid", key.kid()},
              {"typ", "JWT"}}
      .dump();
}
inline std::string token(const SigningKey& key, const json& claims) {
  return compact(key, header_for(key), claims.dump());
}

// The three segments of a compact token.
inline std::vector<std::string> segments(std::string_view token) {
  std::vector<std::string> out(1);
  for (const char c : token) {
    if (c == '.') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

// Whether `message` contains the token or any segment of it (of 8
// characters or more, so that a coincidence of a few letters is not one).
inline ::testing::AssertionResult leaks_nothing(const std::string& message,
                                                std::string_view token) {
  if (!token.empty() && message.find(token) != std::string::npos) {
    return ::testing::AssertionFailure() << "message contains the token: " << message;
  }
  for (const std::string& s : segments(token)) {
    if (s.size() >= 8 && message.find(s) != std::string::npos) {
      return ::testing::AssertionFailure() << "message contains a segment: " << message;
    }
  }
  return ::testing::AssertionSuccess();
}

}  // namespace rotsync::auth::testing
