#include "server/auth/verifier.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <utility>
#include <variant>

#include <nlohmann/json.hpp>

#include "server/auth/jws.h"
#include "server/auth/strict_json.h"
#include "server/auth/text.h"

namespace rotsync::auth {
namespace {

using nlohmann::json;

// NumericDates are below 2^53, where doubles still count whole seconds;
// every sum below stays far inside int64.
constexpr std::int64_t kMaxNumericDate = std::int64_t{1} << 53;

TokenError refusal(Failure failure, std::string message) {
  return TokenError{failure, std::move(message)};
}

TokenError bad_claims(std::string message) {
  return refusal(Failure::kBadClaims, std::move(message));
}

std::string claim(std::string_view name) { return "claim '" + std::string(name) + "'"; }

std::int64_t clamp_leeway(std::int64_t leeway_s) {
  return std::clamp<std::int64_t>(leeway_s, 0, kMaxNumericDate);
}

std::string at_time(std::int64_t now, std::int64_t leeway) {
  return "the server's time is " + std::to_string(now) + " (leeway " +
         std::to_string(leeway) + " s)";
}

// A NumericDate (RFC 7519 section 2) claim: nullopt in `out` when absent.
std::optional<TokenError> read_date(const json& claims, std::string_view name,
                                    bool required, std::optional<std::int64_t>& out) {
  const auto it = claims.find(name);
  if (it == claims.end()) {
    if (required) return bad_claims(claim(name) + " is required");
    return std::nullopt;
  }
  if (!it->is_number()) return bad_claims(claim(name) + " must be a number");
  const auto range = [&] {
    return bad_claims(claim(name) + " must be a NumericDate: unix seconds from 0 to 2^53 - 1");
  };
  if (it->is_number_unsigned()) {
    const auto v = it->get<std::uint64_t>();
    if (v >= static_cast<std::uint64_t>(kMaxNumericDate)) return range();
    out = static_cast<std::int64_t>(v);
  } else if (it->is_number_integer()) {  // negative: non-negative ones are unsigned
    return range();
  } else {
    const double v = it->get<double>();
    if (!std::isfinite(v) || v < 0 || v >= static_cast<double>(kMaxNumericDate)) {
      return range();
    }
    out = static_cast<std::int64_t>(std::floor(v));
  }
  return std::nullopt;
}

// A list of ids (rooms, own): sorted, unique; "*" (when `star` is given)
// sets *star instead of being listed.
std::optional<TokenError> read_ids(const json& list, std::string_view name, bool* star,
                                   std::vector<std::string>& out) {
  if (list.size() > kMaxScopeEntries) {
    return bad_claims(claim(name) + " has " + std::to_string(list.size()) +
                      " entries; the maximum is " + std::to_string(kMaxScopeEntries));
  }
  out.reserve(list.size());
  for (std::size_t i = 0; i < list.size(); ++i) {
    const auto entry = [&] { return claim(name) + "[" + std::to_string(i) + "]"; };
    if (!list[i].is_string()) return bad_claims(entry() + " must be a string");
    const auto& id = list[i].get_ref<const std::string&>();
    if (star != nullptr && id == "*") {
      *star = true;
      continue;
    }
    if (const std::string problem = id_problem(id); !problem.empty()) {
      return bad_claims(entry() + " " + problem);
    }
    out.push_back(id);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return std::nullopt;
}

struct Claims {
  Principal principal;
  ValidityWindow window;
};

// Step 7 of the header: every claim rotsync reads, for its type and form.
std::variant<Claims, TokenError> read_claims(const json& c) {
  Claims out;
  Principal& p = out.principal;
  p.source = Principal::Source::kToken;

  const auto iss = c.find("iss");
  if (iss == c.end()) return bad_claims(claim("iss") + " is required");
  if (!iss->is_string()) return bad_claims(claim("iss") + " must be a string");
  p.issuer = iss->get<std::string>();
  if (p.issuer.empty()) return bad_claims(claim("iss") + " must not be empty");

  const auto sub = c.find("sub");
  if (sub == c.end()) return bad_claims(claim("sub") + " is required");
  if (!sub->is_string()) return bad_claims(claim("sub") + " must be a string");
  p.subject = sub->get<std::string>();
  if (const std::string problem = id_problem(p.subject); !problem.empty()) {
    return bad_claims(claim("sub") + " " + problem);
  }

  if (const auto aud = c.find("aud"); aud != c.end()) {
    bool strings = aud->is_string() || aud->is_array();
    if (aud->is_array()) {
      for (const json& a : *aud) strings = strings && a.is_string();
    }
    if (!strings) return bad_claims(claim("aud") + " must be a string or an array of strings");
  }

  std::optional<std::int64_t> exp, iat;
  if (auto e = read_date(c, "exp", true, exp)) return *std::move(e);
  if (auto e = read_date(c, "iat", true, iat)) return *std::move(e);
  if (auto e = read_date(c, "nbf", false, out.window.not_before)) return *std::move(e);
  out.window.expires_at = *exp;
  out.window.issued_at = *iat;
  p.expires_at = *exp;

  if (const auto role = c.find("role"); role != c.end()) {
    if (!role->is_string()) return bad_claims(claim("role") + " must be a string");
    const std::optional<Role> r = parse_role(role->get_ref<const std::string&>());
    if (!r) {
      return bad_claims(claim("role") + " must be 'backend', 'player' or 'spectator', got " +
                        quote(role->get_ref<const std::string&>()));
    }
    p.role = *r;
  }

  if (const auto rooms = c.find("rooms"); rooms != c.end()) {
    if (rooms->is_string() && rooms->get_ref<const std::string&>() == "*") {
      p.all_rooms = true;
    } else if (rooms->is_array()) {
      if (auto e = read_ids(*rooms, "rooms", &p.all_rooms, p.rooms)) return *std::move(e);
    } else {
      return bad_claims(claim("rooms") + " must be \"*\" or an array of room ids");
    }
  }

  if (const auto own = c.find("own"); own != c.end()) {
    if (!own->is_array()) return bad_claims(claim("own") + " must be an array of owner labels");
    if (auto e = read_ids(*own, "own", nullptr, p.owners)) return *std::move(e);
  }
  // sub is an owner label too: a player steers the objects labelled with
  // its own name without listing it.
  p.owners.insert(std::lower_bound(p.owners.begin(), p.owners.end(), p.subject),
                  p.subject);
  p.owners.erase(std::unique(p.owners.begin(), p.owners.end()), p.owners.end());
  return out;
}

std::optional<TokenError> check_audience(const json& c, const std::string& audience) {
  const auto aud = c.find("aud");
  const auto want = [&] { return quote(audience, kMaxIdBytes); };
  if (aud == c.end()) {
    return refusal(Failure::kWrongAudience,
                   "token has no 'aud' claim; rotsync expects audience " + want());
  }
  const bool found =
      aud->is_string() ? aud->get_ref<const std::string&>() == audience
                       : std::any_of(aud->begin(), aud->end(), [&](const json& a) {
                           return a.get_ref<const std::string&>() == audience;
                         });
  if (!found) {
    return refusal(Failure::kWrongAudience, "token 'aud' does not include " + want());
  }
  return std::nullopt;
}

Verified failed(TokenError e) {
  Verified v;
  v.failure = e.failure;
  v.message = std::move(e.message);
  return v;
}

}  // namespace

std::optional<TokenError> check_window(const ValidityWindow& window,
                                       std::int64_t now_unix_s, std::int64_t leeway_s) {
  const std::int64_t leeway = clamp_leeway(leeway_s);
  // The sums and differences are of claims (below 2^53) and the clamped
  // leeway, never of `now`, so that no value of `now` can overflow.
  // RFC 7519 4.1.4: the current time MUST be before exp (plus the leeway).
  if (now_unix_s >= window.expires_at + leeway) {
    return refusal(Failure::kExpired, "token expired at " +
                                          std::to_string(window.expires_at) + "; " +
                                          at_time(now_unix_s, leeway));
  }
  if (window.not_before && now_unix_s < *window.not_before - leeway) {
    return refusal(Failure::kNotYetValid,
                   "token is not valid before " + std::to_string(*window.not_before) +
                       " (nbf); " + at_time(now_unix_s, leeway));
  }
  if (now_unix_s < window.issued_at - leeway) {
    return refusal(Failure::kNotYetValid,
                   "token was issued in the future (iat " +
                       std::to_string(window.issued_at) + "); " +
                       at_time(now_unix_s, leeway) + ": check the clocks");
  }
  return std::nullopt;
}

std::optional<TokenError> check_size(std::string_view token, const VerifyOptions& options) {
  if (token.empty()) return refusal(Failure::kMissing, "no token was given");
  if (token.size() > options.max_token_bytes) {
    return refusal(Failure::kTooLarge, "token is " + std::to_string(token.size()) +
                                           " bytes; the maximum is " +
                                           std::to_string(options.max_token_bytes));
  }
  return std::nullopt;
}

Verified verify_token(const KeySet& keys, std::string_view token,
                      std::int64_t now_unix_s, const VerifyOptions& options) try {
  if (auto e = check_size(token, options)) return failed(*std::move(e));

  JwsResult parsed = parse_jws(token);
  if (auto* e = std::get_if<TokenError>(&parsed)) return failed(std::move(*e));
  const JwsParts& jws = std::get<JwsParts>(parsed);

  const std::optional<Algorithm> alg = parse_algorithm(jws.alg);
  if (!alg) {
    return failed(refusal(Failure::kAlgorithm, "token alg " + quote(jws.alg) +
                                                   " is not supported; rotsync "
                                                   "accepts HS256 and EdDSA"));
  }
  if (!jws.has_kid) {
    return failed(refusal(Failure::kUnknownKey,
                          "token header has no \"kid\"; rotsync needs it to choose "
                          "the key"));
  }
  const Key* key = keys.find(jws.kid);
  if (key == nullptr) {
    return failed(refusal(Failure::kUnknownKey, "no token key has kid " + quote(jws.kid)));
  }
  if (key->algorithm() != *alg) {
    return failed(refusal(Failure::kAlgorithm,
                          "token alg " + quote(jws.alg) + " is not the algorithm of key " +
                              quote(jws.kid) + " (" +
                              std::string(algorithm_name(key->algorithm())) + ")"));
  }
  if (!key->verify(jws.signing_input, jws.signature)) {
    return failed(refusal(Failure::kBadSignature,
                          "token signature does not verify with key " + quote(jws.kid)));
  }

  // Signed by a trusted key: from here on the payload can be read.
  absl::StatusOr<json> payload = parse_strict_json(jws.payload);
  if (!payload.ok()) {
    return failed(bad_claims("token payload " + std::string(payload.status().message())));
  }
  if (!payload->is_object()) {
    return failed(bad_claims("token payload must be a JSON object (a JWT claims set)"));
  }
  std::variant<Claims, TokenError> claims = read_claims(*payload);
  if (auto* e = std::get_if<TokenError>(&claims)) return failed(std::move(*e));
  Claims& c = std::get<Claims>(claims);

  if (!options.issuers.empty() &&
      std::find(options.issuers.begin(), options.issuers.end(), c.principal.issuer) ==
          options.issuers.end()) {
    return failed(refusal(Failure::kWrongIssuer,
                          "token issuer " + quote(c.principal.issuer) + " is not trusted"));
  }
  if (auto e = check_audience(*payload, options.audience)) return failed(*std::move(e));

  const ValidityWindow& w = c.window;
  if (w.expires_at <= w.issued_at) {
    return failed(refusal(Failure::kLifetime,
                          "token lifetime is not positive: exp " +
                              std::to_string(w.expires_at) + " is not after iat " +
                              std::to_string(w.issued_at)));
  }
  if (w.expires_at - w.issued_at > std::max<std::int64_t>(options.max_ttl_s, 0)) {
    return failed(refusal(Failure::kLifetime,
                          "token lifetime (exp - iat) is " +
                              std::to_string(w.expires_at - w.issued_at) +
                              " s; the maximum is " + std::to_string(options.max_ttl_s) +
                              " s"));
  }
  if (auto e = check_window(w, now_unix_s, options.leeway_s)) return failed(*std::move(e));

  c.principal.key_id = key->kid();
  Verified v;
  v.window = w;
  v.principal = std::make_shared<const Principal>(std::move(c.principal));
  return v;
} catch (const std::exception&) {
  // The boundary: nothing nlohmann or an allocation throws leaves here.
  return failed(refusal(Failure::kMalformed, "token could not be read"));
}

}  // namespace rotsync::auth
