#include "server/auth/jwk.h"

#include <utility>

#include "server/auth/base64url.h"
#include "server/auth/crypto.h"
#include "server/auth/text.h"

namespace rotsync::auth {
namespace {

using nlohmann::json;

std::string member(std::string_view name) { return "\"" + std::string(name) + "\""; }

// The string member `name`, nullopt when absent; INVALID_ARGUMENT when it
// is not a string.
absl::StatusOr<std::optional<std::string>> optional_string(const json& jwk,
                                                           std::string_view name) {
  const auto it = jwk.find(name);
  if (it == jwk.end()) return std::optional<std::string>();
  if (!it->is_string()) return absl::InvalidArgumentError(member(name) + " must be a string");
  return std::optional<std::string>(it->get<std::string>());
}

absl::StatusOr<std::string> required_string(const json& jwk, std::string_view name,
                                            std::string_view why) {
  absl::StatusOr<std::optional<std::string>> s = optional_string(jwk, name);
  if (!s.ok()) return s.status();
  if (!s->has_value()) {
    return absl::InvalidArgumentError(member(name) + " is required" + std::string(why));
  }
  return std::move(**s);
}

// A key member: strict base64url of `min`..`max` bytes. The message gives
// lengths only, never the text, which may be a secret.
absl::StatusOr<std::string> key_bytes(const json& jwk, std::string_view name,
                                      std::size_t min, std::size_t max,
                                      std::string_view what) {
  absl::StatusOr<std::string> text = required_string(jwk, name, "");
  if (!text.ok()) return text.status();
  std::optional<std::string> raw = base64url_decode(*text);
  crypto::cleanse(*text);
  if (!raw) {
    return absl::InvalidArgumentError(
        member(name) + " is not valid base64url (RFC 4648 section 5, unpadded)");
  }
  if (raw->size() < min || raw->size() > max) {
    const std::size_t n = raw->size();
    crypto::cleanse(*raw);
    const std::string want = min == max ? "must be " + std::to_string(min) + " bytes"
                                        : "needs at least " + std::to_string(min);
    return absl::InvalidArgumentError(member(name) + " is " + std::to_string(n) +
                                      " bytes; " + std::string(what) + " " + want);
  }
  return std::move(*raw);
}

}  // namespace

JwkMaterial::~JwkMaterial() {
  crypto::cleanse(secret);
  if (d) crypto::cleanse(*d);
}

absl::StatusOr<std::string> read_kid(const json& jwk) {
  absl::StatusOr<std::string> kid =
      required_string(jwk, "kid", " (a token names its key by kid)");
  if (!kid.ok()) return kid.status();
  bool printable = !kid->empty() && kid->size() <= kMaxKidBytes;
  for (const char c : *kid) printable = printable && c >= 0x20 && c <= 0x7E;
  if (!printable) {
    return absl::InvalidArgumentError(
        "\"kid\" must be 1 to " + std::to_string(kMaxKidBytes) +
        " printable ASCII characters, got " + quote(*kid));
  }
  return kid;
}

absl::StatusOr<JwkMaterial> read_jwk_material(const json& jwk, std::string_view op) {
  absl::StatusOr<std::optional<std::string>> use = optional_string(jwk, "use");
  if (!use.ok()) return use.status();
  if (use->has_value() && **use != "sig") {
    return absl::InvalidArgumentError("\"use\" must be \"sig\", got " + quote(**use));
  }
  if (const auto ops = jwk.find("key_ops"); ops != jwk.end()) {
    bool has_op = false;
    bool all_strings = ops->is_array();
    if (all_strings) {
      for (const json& o : *ops) {
        all_strings = all_strings && o.is_string();
        has_op = has_op || (o.is_string() && o.get_ref<const std::string&>() == op);
      }
    }
    if (!all_strings) {
      return absl::InvalidArgumentError("\"key_ops\" must be an array of strings");
    }
    if (!has_op) {
      return absl::InvalidArgumentError("\"key_ops\" must contain " + member(op));
    }
  }

  absl::StatusOr<std::string> alg = required_string(
      jwk, "alg", " (\"HS256\" or \"EdDSA\"): rotsync pins each key to one algorithm");
  if (!alg.ok()) return alg.status();
  const std::optional<Algorithm> algorithm = parse_algorithm(*alg);
  if (!algorithm) {
    return absl::InvalidArgumentError("\"alg\" must be \"HS256\" or \"EdDSA\", got " +
                                      quote(*alg));
  }
  const std::string_view want_kty = *algorithm == Algorithm::kHS256 ? "oct" : "OKP";
  absl::StatusOr<std::string> kty = required_string(jwk, "kty", "");
  if (!kty.ok()) return kty.status();
  if (*kty != want_kty) {
    return absl::InvalidArgumentError("alg " + std::string(algorithm_name(*algorithm)) +
                                      " needs \"kty\" " + member(want_kty) + ", got " +
                                      quote(*kty));
  }

  JwkMaterial m;
  m.algorithm = *algorithm;
  if (*algorithm == Algorithm::kHS256) {
    // No upper bound worth refusing: HMAC hashes a long key first.
    absl::StatusOr<std::string> k =
        key_bytes(jwk, "k", kMinHmacSecretBytes, kMaxKeySetBytes, "HS256");
    if (!k.ok()) return k.status();
    m.secret = std::move(*k);
    return m;
  }
  absl::StatusOr<std::string> crv = required_string(jwk, "crv", " (\"Ed25519\")");
  if (!crv.ok()) return crv.status();
  if (*crv != "Ed25519") {
    return absl::InvalidArgumentError("\"crv\" must be \"Ed25519\", got " + quote(*crv));
  }
  absl::StatusOr<std::string> x = key_bytes(jwk, "x", crypto::kEd25519KeyBytes,
                                            crypto::kEd25519KeyBytes, "an Ed25519 key");
  if (!x.ok()) return x.status();
  m.public_key = std::move(*x);
  if (jwk.contains("d")) {
    absl::StatusOr<std::string> d = key_bytes(jwk, "d", crypto::kEd25519KeyBytes,
                                              crypto::kEd25519KeyBytes, "an Ed25519 key");
    if (!d.ok()) return d.status();
    m.d = std::move(*d);
  }
  return m;
}

}  // namespace rotsync::auth
