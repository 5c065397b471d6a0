#include "server/auth/key_set.h"

#include <algorithm>
#include <utility>

#include <absl/status/status.h>

#include "server/auth/jwk.h"
#include "server/auth/key_file.h"
#include "server/auth/strict_json.h"
#include "server/auth/text.h"

namespace rotsync::auth {
namespace {

using nlohmann::json;

absl::Status prefixed(std::string_view prefix, const absl::Status& s) {
  return absl::Status(s.code(), std::string(prefix) + std::string(s.message()));
}

}  // namespace

std::string_view algorithm_name(Algorithm algorithm) {
  switch (algorithm) {
    case Algorithm::kHS256:
      return "HS256";
    case Algorithm::kEdDSA:
      return "EdDSA";
  }
  return "HS256";
}

std::optional<Algorithm> parse_algorithm(std::string_view name) {
  for (const Algorithm a : {Algorithm::kHS256, Algorithm::kEdDSA}) {
    if (algorithm_name(a) == name) return a;
  }
  return std::nullopt;
}

absl::StatusOr<std::unique_ptr<const Key>> Key::hs256(std::string kid,
                                                      std::string_view secret) {
  if (secret.size() < kMinHmacSecretBytes) {
    return absl::InvalidArgumentError("an HS256 secret needs at least " +
                                      std::to_string(kMinHmacSecretBytes) + " bytes");
  }
  std::unique_ptr<Key> key(new Key(std::move(kid), Algorithm::kHS256));
  key->hmac_ = crypto::Hmac256::create(secret);
  if (!key->hmac_) return absl::InternalError("OpenSSL could not set up HMAC-SHA256");
  return std::unique_ptr<const Key>(std::move(key));
}

absl::StatusOr<std::unique_ptr<const Key>> Key::ed25519(std::string kid,
                                                        std::string_view public_key) {
  if (public_key.size() != crypto::kEd25519KeyBytes) {
    return absl::InvalidArgumentError("an Ed25519 public key is 32 bytes");
  }
  std::unique_ptr<Key> key(new Key(std::move(kid), Algorithm::kEdDSA));
  key->public_key_ = crypto::ed25519_public_key(public_key);
  if (!key->public_key_) {
    return absl::InternalError("OpenSSL could not load the Ed25519 public key");
  }
  return std::unique_ptr<const Key>(std::move(key));
}

bool Key::verify(std::string_view signing_input, std::string_view signature) const {
  switch (algorithm_) {
    case Algorithm::kHS256: {
      const std::optional<crypto::Sha256Digest> mac = hmac_->mac(signing_input);
      if (!mac) return false;
      return crypto::constant_time_equal(
          signature,
          std::string_view(reinterpret_cast<const char*>(mac->data()), mac->size()));
    }
    case Algorithm::kEdDSA:
      return crypto::ed25519_verify(public_key_.get(), signing_input, signature);
  }
  return false;
}

absl::StatusOr<std::shared_ptr<const KeySet>> KeySet::parse(std::string_view jwks_json) {
  if (jwks_json.size() > kMaxKeySetBytes) {
    return absl::InvalidArgumentError("JWK Set is " + std::to_string(jwks_json.size()) +
                                      " bytes; the maximum is " +
                                      std::to_string(kMaxKeySetBytes));
  }
  absl::StatusOr<json> doc = parse_strict_json(jwks_json);
  if (!doc.ok()) return prefixed("JWK Set ", doc.status());
  try {
    if (!doc->is_object()) {
      return absl::InvalidArgumentError(
          "JWK Set must be a JSON object {\"keys\": [...]} (RFC 7517 section 5)");
    }
    const auto keys = doc->find("keys");
    if (keys == doc->end() || !keys->is_array()) {
      return absl::InvalidArgumentError("JWK Set has no \"keys\" array");
    }
    if (keys->empty()) {
      return absl::InvalidArgumentError("JWK Set: \"keys\" is empty; give at least one key");
    }
    if (keys->size() > kMaxKeys) {
      return absl::InvalidArgumentError("JWK Set has " + std::to_string(keys->size()) +
                                        " keys; the maximum is " + std::to_string(kMaxKeys));
    }

    std::shared_ptr<KeySet> set(new KeySet());
    absl::flat_hash_map<std::string, std::size_t> index_of;
    for (std::size_t i = 0; i < keys->size(); ++i) {
      const json& jwk = (*keys)[i];
      std::string where = "keys[" + std::to_string(i) + "]";
      if (!jwk.is_object()) {
        return absl::InvalidArgumentError(where + ": must be a JSON object");
      }
      absl::StatusOr<std::string> kid = read_kid(jwk);
      if (!kid.ok()) return prefixed(where + ": ", kid.status());
      where += " (kid " + quote(*kid, kMaxKidBytes) + "): ";
      if (const auto [it, inserted] = index_of.emplace(*kid, i); !inserted) {
        return absl::InvalidArgumentError(where + "the kid is already used by keys[" +
                                          std::to_string(it->second) + "]");
      }
      // Before anything else about the key: whoever gave it should know at
      // once that a private key left their hands.
      if (jwk.contains("d")) {
        return absl::InvalidArgumentError(
            where + "is a private key; give rotsync the public JWK (without \"d\")");
      }
      absl::StatusOr<JwkMaterial> m = read_jwk_material(jwk, "verify");
      if (!m.ok()) return prefixed(where, m.status());
      absl::StatusOr<std::unique_ptr<const Key>> key =
          m->algorithm == Algorithm::kHS256 ? Key::hs256(*kid, m->secret)
                                            : Key::ed25519(*kid, m->public_key);
      if (!key.ok()) return prefixed(where, key.status());
      set->has_shared_secrets_ |= m->algorithm == Algorithm::kHS256;
      set->keys_.emplace(*std::move(kid), *std::move(key));
    }
    return std::shared_ptr<const KeySet>(std::move(set));
  } catch (const std::exception&) {
    // nlohmann's accessors are checked above; this is the boundary that
    // keeps an unforeseen throw from leaving the library.
    return absl::InternalError("JWK Set could not be read");
  }
}

absl::StatusOr<std::shared_ptr<const KeySet>> KeySet::load(const std::string& path) {
  const std::string what = key_file_prefix("token key file", path);
  absl::StatusOr<KeyFile> file = read_key_file(path, what);
  if (!file.ok()) return file.status();
  absl::StatusOr<std::shared_ptr<const KeySet>> set = parse(file->text);
  if (!set.ok()) return prefixed(what, set.status());
  // As ssh refuses a private key others can read: a shared secret is one.
  if ((*set)->has_shared_secrets() && (file->mode & 044u) != 0) {
    return absl::FailedPreconditionError(
        what + "holds HS256 secrets and is readable by other users (mode " +
        octal_mode(file->mode) + "): chmod 600 it");
  }
  return set;
}

const Key* KeySet::find(std::string_view kid) const {
  const auto it = keys_.find(absl::string_view(kid.data(), kid.size()));
  return it == keys_.end() ? nullptr : it->second.get();
}

std::vector<std::string> KeySet::kids() const {
  std::vector<std::string> out;
  out.reserve(keys_.size());
  for (const auto& [kid, key] : keys_) out.push_back(kid);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace rotsync::auth
