#include "server/auth/signer.h"

#include <exception>
#include <utility>

#include <absl/status/status.h>
#include <absl/strings/ascii.h>
#include <nlohmann/json.hpp>

#include "server/auth/base64url.h"
#include "server/auth/jwk.h"
#include "server/auth/key_file.h"
#include "server/auth/strict_json.h"
#include "server/auth/text.h"
#include "server/auth/verifier.h"

namespace rotsync::auth {
namespace {

using nlohmann::json;

constexpr std::int64_t kMaxNumericDate = std::int64_t{1} << 53;
constexpr std::size_t kMaxIssuerBytes = 1024;

absl::Status prefixed(std::string_view prefix, const absl::Status& s) {
  return absl::Status(s.code(), std::string(prefix) + std::string(s.message()));
}

std::string pretty(const json& j) { return j.dump(2) + "\n"; }

// kid rules of the key set, for a kid that is not yet in a JWK.
absl::Status check_kid(std::string_view kid) {
  return read_kid(json{{"kid", std::string(kid)}}).status();
}

absl::Status check_id_field(std::string_view field, std::string_view value,
                            std::size_t max_bytes = kMaxIdBytes) {
  const std::string problem = id_problem(value, max_bytes);
  if (problem.empty()) return absl::OkStatus();
  return absl::InvalidArgumentError(std::string(field) + ": " + problem);
}

absl::Status check_ids(std::string_view field, const std::vector<std::string>& ids,
                       bool allow_star) {
  if (ids.size() > kMaxScopeEntries) {
    return absl::InvalidArgumentError(std::string(field) + ": " + std::to_string(ids.size()) +
                                      " entries; the maximum is " +
                                      std::to_string(kMaxScopeEntries));
  }
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (allow_star && ids[i] == "*") continue;
    absl::Status s = check_id_field(std::string(field) + "[" + std::to_string(i) + "]", ids[i]);
    if (!s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::StatusOr<json> parse_object(std::string_view text, std::string_view what) {
  absl::StatusOr<json> doc = parse_strict_json(text);
  if (!doc.ok()) return prefixed(std::string(what) + " ", doc.status());
  if (!doc->is_object()) {
    return absl::InvalidArgumentError(std::string(what) + " must be a JSON object");
  }
  return doc;
}

}  // namespace

SigningKey::SigningKey(std::string kid, Algorithm algorithm)
    : kid_(std::move(kid)), algorithm_(algorithm) {}
SigningKey::SigningKey(SigningKey&&) noexcept = default;
SigningKey& SigningKey::operator=(SigningKey&&) noexcept = default;
SigningKey::~SigningKey() = default;

absl::StatusOr<std::string> SigningKey::sign(std::string_view signing_input) const {
  switch (algorithm_) {
    case Algorithm::kHS256: {
      const std::optional<crypto::Sha256Digest> mac = hmac_->mac(signing_input);
      if (!mac) return absl::InternalError("OpenSSL failed to compute HMAC-SHA256");
      return std::string(reinterpret_cast<const char*>(mac->data()), mac->size());
    }
    case Algorithm::kEdDSA: {
      std::optional<std::string> sig = crypto::ed25519_sign(private_key_.get(), signing_input);
      if (!sig) return absl::InternalError("OpenSSL failed to sign with Ed25519");
      return *std::move(sig);
    }
  }
  return absl::InternalError("unknown algorithm");
}

std::optional<std::string> SigningKey::ed25519_public_key() const {
  if (algorithm_ != Algorithm::kEdDSA) return std::nullopt;
  return crypto::ed25519_raw_public(private_key_.get());
}

absl::StatusOr<SigningKey> make_signing_key(std::string kid, Algorithm algorithm,
                                            std::string_view material) {
  SigningKey key(std::move(kid), algorithm);
  if (algorithm == Algorithm::kHS256) {
    if (material.size() < kMinHmacSecretBytes) {
      return absl::InvalidArgumentError("an HS256 secret needs at least " +
                                        std::to_string(kMinHmacSecretBytes) + " bytes");
    }
    key.hmac_ = crypto::Hmac256::create(material);
    if (!key.hmac_) return absl::InternalError("OpenSSL could not set up HMAC-SHA256");
    return key;
  }
  if (material.size() != crypto::kEd25519KeyBytes) {
    return absl::InvalidArgumentError("an Ed25519 private key is 32 bytes");
  }
  key.private_key_ = crypto::ed25519_private_key(material);
  if (!key.private_key_) {
    return absl::InternalError("OpenSSL could not load the Ed25519 private key");
  }
  return key;
}

absl::StatusOr<SigningKey> parse_signing_jwk(std::string_view text) try {
  absl::StatusOr<json> jwk = parse_object(text, "signing key");
  if (!jwk.ok()) return jwk.status();
  absl::StatusOr<std::string> kid = read_kid(*jwk);
  if (!kid.ok()) return prefixed("signing key: ", kid.status());
  const std::string where = "signing key (kid " + quote(*kid, kMaxKidBytes) + "): ";
  absl::StatusOr<JwkMaterial> m = read_jwk_material(*jwk, "sign");
  if (!m.ok()) return prefixed(where, m.status());
  if (m->algorithm == Algorithm::kHS256) {
    absl::StatusOr<SigningKey> key = make_signing_key(*kid, m->algorithm, m->secret);
    if (!key.ok()) return prefixed(where, key.status());
    return key;
  }
  if (!m->d) {
    return absl::InvalidArgumentError(
        where + "is a public key (no \"d\"); minting needs the private JWK");
  }
  absl::StatusOr<SigningKey> key = make_signing_key(*kid, m->algorithm, *m->d);
  if (!key.ok()) return prefixed(where, key.status());
  // A JWK whose "x" is not d's public key would mint tokens that the
  // published key refuses: say so now rather than at every verification.
  const std::optional<std::string> x = key->ed25519_public_key();
  if (!x) return absl::InternalError(where + "OpenSSL could not derive the public key");
  if (*x != m->public_key) {
    return absl::InvalidArgumentError(where + "\"x\" does not match \"d\"");
  }
  return key;
} catch (const std::exception&) {
  return absl::InternalError("signing key could not be read");
}

absl::StatusOr<SigningKey> load_signing_key(const std::string& path) {
  const std::string what = key_file_prefix("signing key file", path);
  absl::StatusOr<KeyFile> file = read_key_file(path, what);
  if (!file.ok()) return file.status();
  if ((file->mode & 044u) != 0) {
    return absl::FailedPreconditionError(what + "is readable by other users (mode " +
                                         octal_mode(file->mode) + "): chmod 600 it");
  }
  absl::StatusOr<SigningKey> key = parse_signing_jwk(file->text);
  if (!key.ok()) return prefixed(what, key.status());
  return key;
}

absl::StatusOr<GeneratedKey> generate_key(Algorithm algorithm, std::string_view kid) try {
  if (absl::Status s = check_kid(kid); !s.ok()) return s;
  const std::string alg(algorithm_name(algorithm));
  GeneratedKey out;
  if (algorithm == Algorithm::kHS256) {
    std::optional<std::string> secret = crypto::random_bytes(kMinHmacSecretBytes);
    if (!secret) return absl::InternalError("OpenSSL's random generator failed");
    const json jwk = {{"kty", "oct"}, {"k", base64url_encode(*secret)},
                      {"kid", std::string(kid)}, {"alg", alg}, {"use", "sig"}};
    crypto::cleanse(*secret);
    out.private_jwk = pretty(jwk);
    out.public_jwk = out.private_jwk;
    return out;
  }
  crypto::PkeyPtr pair = crypto::ed25519_generate();
  if (!pair) return absl::InternalError("OpenSSL could not generate an Ed25519 key");
  std::optional<std::string> d = crypto::ed25519_raw_private(pair.get());
  const std::optional<std::string> x = crypto::ed25519_raw_public(pair.get());
  if (!d || !x) return absl::InternalError("OpenSSL could not export the Ed25519 key");
  json jwk = {{"kty", "OKP"}, {"crv", "Ed25519"}, {"x", base64url_encode(*x)},
              {"kid", std::string(kid)}, {"alg", alg}, {"use", "sig"}};
  out.public_jwk = pretty(jwk);
  jwk["d"] = base64url_encode(*d);
  crypto::cleanse(*d);
  out.private_jwk = pretty(jwk);
  return out;
} catch (const std::exception&) {
  return absl::InternalError("the key could not be written as JSON");
}

absl::StatusOr<std::string> add_to_key_set(std::string_view jwks_json,
                                           std::string_view public_jwk) try {
  json set = {{"keys", json::array()}};
  if (!absl::StripAsciiWhitespace(absl::string_view(jwks_json.data(), jwks_json.size()))
           .empty()) {
    absl::StatusOr<json> existing = parse_object(jwks_json, "JWK Set");
    if (!existing.ok()) return existing.status();
    set = *std::move(existing);
    const auto keys = set.find("keys");
    if (keys == set.end() || !keys->is_array()) {
      return absl::InvalidArgumentError("JWK Set has no \"keys\" array");
    }
  }
  absl::StatusOr<json> jwk = parse_object(public_jwk, "JWK");
  if (!jwk.ok()) return jwk.status();
  if (jwk->contains("d")) {
    return absl::InvalidArgumentError(
        "JWK is a private key; add the public JWK (without \"d\")");
  }
  absl::StatusOr<std::string> kid = read_kid(*jwk);
  if (!kid.ok()) return prefixed("JWK: ", kid.status());
  for (const json& k : set["keys"]) {
    const auto other = k.is_object() ? k.find("kid") : k.end();
    if (k.is_object() && other != k.end() && other->is_string() &&
        other->get_ref<const std::string&>() == *kid) {
      return absl::AlreadyExistsError("kid " + quote(*kid, kMaxKidBytes) +
                                      " is already in the key set");
    }
  }
  set["keys"].push_back(*std::move(jwk));
  std::string out = pretty(set);
  if (absl::StatusOr<std::shared_ptr<const KeySet>> check = KeySet::parse(out); !check.ok()) {
    return check.status();
  }
  return out;
} catch (const std::exception&) {
  return absl::InternalError("the key set could not be written as JSON");
}

absl::StatusOr<std::string> sign_compact(const SigningKey& key, std::string_view header_json,
                                         std::string_view payload) {
  std::string token = base64url_encode(header_json) + "." + base64url_encode(payload);
  absl::StatusOr<std::string> signature = key.sign(token);
  if (!signature.ok()) return signature.status();
  token += ".";
  token += base64url_encode(*signature);
  return token;
}

absl::StatusOr<std::string> sign_token(const SigningKey& key,
                                       std::string_view claims_json) try {
  absl::StatusOr<json> claims = parse_object(claims_json, "claims");
  if (!claims.ok()) return claims.status();
  const json header = {
      {"alg", std::string(algorithm_name(key.algorithm()))}, {"kid", key.kid()}, {"typ", "JWT"}};
  return sign_compact(key, header.dump(), claims_json);
} catch (const std::exception&) {
  return absl::InternalError("the token header could not be written");
}

absl::StatusOr<std::string> mint(const SigningKey& key, const MintRequest& r) try {
  if (absl::Status s = check_id_field("issuer", r.issuer, kMaxIssuerBytes); !s.ok()) return s;
  if (absl::Status s = check_id_field("audience", r.audience, kMaxIssuerBytes); !s.ok()) {
    return s;
  }
  if (absl::Status s = check_id_field("subject", r.subject); !s.ok()) return s;
  if (absl::Status s = check_ids("rooms", r.rooms, true); !s.ok()) return s;
  if (absl::Status s = check_ids("own", r.own, false); !s.ok()) return s;
  if (r.now_unix_s < 0 || r.now_unix_s >= kMaxNumericDate) {
    return absl::InvalidArgumentError("now_unix_s: must be from 0 to 2^53 - 1");
  }
  if (r.ttl_s <= 0 || r.ttl_s >= kMaxNumericDate - r.now_unix_s) {
    return absl::InvalidArgumentError("ttl_s: must be positive, with now + ttl below 2^53");
  }
  if (r.not_before && (*r.not_before < 0 || *r.not_before >= kMaxNumericDate)) {
    return absl::InvalidArgumentError("not_before: must be from 0 to 2^53 - 1");
  }
  json claims = {{"iss", r.issuer},
                 {"aud", r.audience},
                 {"sub", r.subject},
                 {"role", std::string(role_name(r.role))},
                 {"iat", r.now_unix_s},
                 {"exp", r.now_unix_s + r.ttl_s}};
  if (r.not_before) claims["nbf"] = *r.not_before;
  if (std::find(r.rooms.begin(), r.rooms.end(), "*") != r.rooms.end()) {
    claims["rooms"] = "*";
  } else if (!r.rooms.empty()) {
    claims["rooms"] = r.rooms;
  }
  if (!r.own.empty()) claims["own"] = r.own;
  return sign_token(key, claims.dump());
} catch (const std::exception&) {
  return absl::InternalError("the claims could not be written");
}

}  // namespace rotsync::auth
