// The cost of authenticating one call: verify_token() with HS256 and with
// EdDSA (Ed25519), no cache, against Authenticator::verify() answering
// from its cache, and, as the baseline of a hit, the SHA-256 of the same
// token alone (a hit is that plus one shard lock). Tokens are ~300 bytes,
// the size of a game's player token (a room, an owner label).
#include <benchmark/benchmark.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "server/auth/authenticator.h"
#include "server/auth/base64url.h"
#include "server/auth/crypto.h"
#include "server/auth/key_set.h"
#include "server/auth/signer.h"
#include "server/auth/verifier.h"

namespace {

namespace auth = rotsync::auth;

constexpr std::int64_t kNow = 1'700'000'000;

// Fixed test keys: RFC 8037's Ed25519 key and the bytes 1..32 as secret.
const char* const kEdPrivate =
    R"({"kty":"OKP","crv":"Ed25519","kid":"ed-1","alg":"EdDSA",)"
    R"("d":"nWGxne_9WmC6hEr0kuwsxERJxWl7MmkZcDusAxyuf2A",)"
    R"("x":"11qYAYKxCrfVS_7TyWQHOg7hcvPapiMlrwIaaPcHURo"})";
const char* const kEdPublic =
    R"({"kty":"OKP","crv":"Ed25519","kid":"ed-1","alg":"EdDSA",)"
    R"("x":"11qYAYKxCrfVS_7TyWQHOg7hcvPapiMlrwIaaPcHURo"})";

std::string hs_jwk() {
  std::string secret;
  for (int i = 1; i <= 32; ++i) secret += static_cast<char>(i);
  return R"({"kty":"oct","kid":"hs-1","alg":"HS256","k":")" +
         auth::base64url_encode(secret) + "\"}";
}

struct Fixture {
  std::shared_ptr<const auth::KeySet> keys;
  auth::SigningKey hs;
  auth::SigningKey ed;
};

const Fixture& fixture() {
  static const Fixture f{
      auth::KeySet::parse(R"({"keys":[)" + std::string(kEdPublic) + "," + hs_jwk() + "]}")
          .value(),
      auth::parse_signing_jwk(hs_jwk()).value(),
      auth::parse_signing_jwk(kEdPrivate).value()};
  return f;
}

// A player token: 311 bytes with HS256, 354 with EdDSA (its signature is
// 64 bytes, not 32).
std::string player_token(const auth::SigningKey& key, int player) {
  auth::MintRequest r;
  r.issuer = "game-backend";
  r.subject = "player-" + std::to_string(100000 + player);
  r.rooms = {"match-eu-000123"};
  r.own = {"team-blue"};
  r.now_unix_s = kNow;
  r.ttl_s = 3600;
  return auth::mint(key, r).value();
}

void verify_no_cache(benchmark::State& state, const auth::SigningKey& key) {
  const Fixture& f = fixture();
  const std::string token = player_token(key, 0);
  const auth::VerifyOptions options;
  if (!auth::verify_token(*f.keys, token, kNow, options).ok()) {
    state.SkipWithError("the token does not verify");
    return;
  }
  for (auto _ : state) {
    auth::Verified v = auth::verify_token(*f.keys, token, kNow, options);
    benchmark::DoNotOptimize(v.principal.get());
  }
  state.counters["token_bytes"] = static_cast<double>(token.size());
}

void BM_VerifyTokenHS256(benchmark::State& state) { verify_no_cache(state, fixture().hs); }
void BM_VerifyTokenEdDSA(benchmark::State& state) { verify_no_cache(state, fixture().ed); }

// One Authenticator shared by the benchmark's threads, each with its own
// token (so they meet on a shard lock only as often as their digests
// share a shard).
auth::Authenticator& shared_authenticator() {
  static auth::Authenticator* const a = [] {
    auto* made = new auth::Authenticator(auth::AuthenticatorOptions{});
    made->set_keys(fixture().keys);
    return made;
  }();
  return *a;
}

void BM_AuthenticatorHit(benchmark::State& state) {
  auth::Authenticator& a = shared_authenticator();
  const std::string token = player_token(fixture().ed, state.thread_index());
  // Threads start together after this point; each warms its own entry.
  if (!a.verify(token, kNow).ok()) {
    state.SkipWithError("the token does not verify");
    return;
  }
  for (auto _ : state) {
    auth::Verified v = a.verify(token, kNow);
    benchmark::DoNotOptimize(v.principal.get());
  }
  state.counters["token_bytes"] = static_cast<double>(token.size());
}

void BM_Sha256Baseline(benchmark::State& state) {
  const std::string token = player_token(fixture().ed, 0);
  for (auto _ : state) {
    auto digest = rotsync::auth::crypto::sha256(token);
    benchmark::DoNotOptimize(digest);
  }
  state.counters["token_bytes"] = static_cast<double>(token.size());
}

}  // namespace

BENCHMARK(BM_VerifyTokenHS256);
BENCHMARK(BM_VerifyTokenEdDSA);
BENCHMARK(BM_AuthenticatorHit)->Threads(1)->Threads(2);
BENCHMARK(BM_Sha256Baseline);

BENCHMARK_MAIN();
