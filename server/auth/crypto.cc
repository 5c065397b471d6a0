#include "server/auth/crypto.h"

#include <openssl/core_names.h>
#include <openssl/crypto.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/params.h>
#include <openssl/rand.h>

namespace rotsync::auth::crypto {
namespace {

const unsigned char* bytes(std::string_view s) {
  return reinterpret_cast<const unsigned char*>(s.data());
}

// Fetched once; a function-local static is initialised once even when
// several threads get here first.
EVP_MD* sha256_md() {
  static EVP_MD* const md = EVP_MD_fetch(nullptr, "SHA256", nullptr);
  return md;
}

EVP_MAC* hmac_mac() {
  static EVP_MAC* const mac = EVP_MAC_fetch(nullptr, "HMAC", nullptr);
  return mac;
}

// A failed OpenSSL call leaves entries on the calling thread's error
// queue. Left there, they would be read by the next TLS call on that thread
// (gRPC's, through SSL_get_error) as its own failure; so every failure path
// here empties the queue.
template <typename T>
T failed(T value) {
  ERR_clear_error();
  return value;
}

struct MdCtxDeleter {
  void operator()(EVP_MD_CTX* c) const { EVP_MD_CTX_free(c); }
};
using MdCtxPtr = std::unique_ptr<EVP_MD_CTX, MdCtxDeleter>;

struct MacCtxDeleter {
  void operator()(EVP_MAC_CTX* c) const { EVP_MAC_CTX_free(c); }
};
using MacCtxPtr = std::unique_ptr<EVP_MAC_CTX, MacCtxDeleter>;

}  // namespace

std::optional<Sha256Digest> sha256(std::string_view data) {
  EVP_MD* md = sha256_md();
  // One context per thread, reused: EVP_Digest would allocate and free one
  // per call, and every authenticated call hashes its token. (The hash
  // itself is most of the cost: about 1.7 us for a 353-byte token on a CPU
  // without SHA extensions, docs/BENCHMARKS.md.)
  thread_local const MdCtxPtr ctx(EVP_MD_CTX_new());
  if (md == nullptr || ctx == nullptr) return failed(std::nullopt);
  Sha256Digest out;
  unsigned int len = 0;
  if (EVP_DigestInit_ex2(ctx.get(), md, nullptr) != 1 ||
      EVP_DigestUpdate(ctx.get(), data.data(), data.size()) != 1 ||
      EVP_DigestFinal_ex(ctx.get(), out.data(), &len) != 1 || len != out.size()) {
    return failed(std::nullopt);
  }
  return out;
}

bool constant_time_equal(std::string_view a, std::string_view b) {
  // The length of a MAC is public; only the bytes must not leak.
  return a.size() == b.size() && CRYPTO_memcmp(a.data(), b.data(), a.size()) == 0;
}

std::optional<std::string> random_bytes(std::size_t n) {
  std::string out(n, '\0');
  if (n > 0 && RAND_bytes(reinterpret_cast<unsigned char*>(out.data()),
                          static_cast<int>(n)) != 1) {
    return failed(std::nullopt);
  }
  return out;
}

void cleanse(std::string& secret) {
  if (!secret.empty()) OPENSSL_cleanse(secret.data(), secret.size());
  secret.clear();
}

std::unique_ptr<const Hmac256> Hmac256::create(std::string_view secret) {
  EVP_MAC* mac = hmac_mac();
  if (mac == nullptr || secret.empty()) return failed(nullptr);
  MacCtxPtr ctx(EVP_MAC_CTX_new(mac));
  if (!ctx) return failed(nullptr);
  char digest[] = "SHA256";
  const OSSL_PARAM params[] = {
      OSSL_PARAM_construct_utf8_string(OSSL_MAC_PARAM_DIGEST, digest, 0),
      OSSL_PARAM_construct_end()};
  if (EVP_MAC_init(ctx.get(), bytes(secret), secret.size(), params) != 1) {
    return failed(nullptr);
  }
  return std::unique_ptr<const Hmac256>(new Hmac256(ctx.release()));
}

Hmac256::~Hmac256() { EVP_MAC_CTX_free(keyed_); }

std::optional<Sha256Digest> Hmac256::mac(std::string_view data) const {
  // A copy of the keyed context starts where the key schedule ended, and
  // leaves the shared one untouched for other threads.
  MacCtxPtr ctx(EVP_MAC_CTX_dup(keyed_));
  if (!ctx) return failed(std::nullopt);
  Sha256Digest out;
  std::size_t len = 0;
  if (EVP_MAC_update(ctx.get(), bytes(data), data.size()) != 1 ||
      EVP_MAC_final(ctx.get(), out.data(), &len, out.size()) != 1 ||
      len != out.size()) {
    return failed(std::nullopt);
  }
  return out;
}

void PkeyDeleter::operator()(evp_pkey_st* key) const { EVP_PKEY_free(key); }

namespace {

PkeyPtr checked(EVP_PKEY* key) {
  if (key == nullptr) ERR_clear_error();
  return PkeyPtr(key);
}

}  // namespace

PkeyPtr ed25519_public_key(std::string_view raw) {
  if (raw.size() != kEd25519KeyBytes) return nullptr;
  return checked(
      EVP_PKEY_new_raw_public_key(EVP_PKEY_ED25519, nullptr, bytes(raw), raw.size()));
}

PkeyPtr ed25519_private_key(std::string_view raw) {
  if (raw.size() != kEd25519KeyBytes) return nullptr;
  return checked(
      EVP_PKEY_new_raw_private_key(EVP_PKEY_ED25519, nullptr, bytes(raw), raw.size()));
}

PkeyPtr ed25519_generate() {
  return checked(EVP_PKEY_Q_keygen(nullptr, nullptr, "ED25519"));
}

namespace {

std::optional<std::string> raw_key(evp_pkey_st* key, bool private_part) {
  std::string out(kEd25519KeyBytes, '\0');
  std::size_t len = out.size();
  auto* p = reinterpret_cast<unsigned char*>(out.data());
  const int rc = private_part ? EVP_PKEY_get_raw_private_key(key, p, &len)
                              : EVP_PKEY_get_raw_public_key(key, p, &len);
  if (rc != 1 || len != kEd25519KeyBytes) {
    cleanse(out);
    return failed(std::nullopt);
  }
  return out;
}

}  // namespace

std::optional<std::string> ed25519_raw_public(evp_pkey_st* key) {
  return raw_key(key, false);
}

std::optional<std::string> ed25519_raw_private(evp_pkey_st* key) {
  return raw_key(key, true);
}

bool ed25519_verify(evp_pkey_st* key, std::string_view data,
                    std::string_view signature) {
  if (signature.size() != kEd25519SignatureBytes) return false;
  MdCtxPtr ctx(EVP_MD_CTX_new());
  if (!ctx) return failed(false);
  if (EVP_DigestVerifyInit(ctx.get(), nullptr, nullptr, nullptr, key) != 1) {
    return failed(false);
  }
  if (EVP_DigestVerify(ctx.get(), bytes(signature), signature.size(), bytes(data),
                       data.size()) != 1) {
    return failed(false);
  }
  return true;
}

std::optional<std::string> ed25519_sign(evp_pkey_st* key, std::string_view data) {
  MdCtxPtr ctx(EVP_MD_CTX_new());
  if (!ctx) return failed(std::nullopt);
  if (EVP_DigestSignInit(ctx.get(), nullptr, nullptr, nullptr, key) != 1) {
    return failed(std::nullopt);
  }
  std::string out(kEd25519SignatureBytes, '\0');
  std::size_t len = out.size();
  if (EVP_DigestSign(ctx.get(), reinterpret_cast<unsigned char*>(out.data()), &len,
                     bytes(data), data.size()) != 1 ||
      len != kEd25519SignatureBytes) {
    return failed(std::nullopt);
  }
  return out;
}

}  // namespace rotsync::auth::crypto
