// The OpenSSL 3 primitives the auth library uses, behind one small
// interface: SHA-256, HMAC-SHA256, Ed25519, random bytes.
//
// OpenSSL 3 looks an algorithm up in its provider store (under a lock) each
// time one is named by a legacy handle such as EVP_sha256(); the digest and
// MAC here are fetched once per process instead and kept for its lifetime
// (never freed: OPENSSL_cleanup at exit releases the store). No OpenSSL
// initialisation is needed beyond what OpenSSL 3 does by itself.
//
// Internal to rotsync::auth. Thread-safety: every function may be called
// from any thread; an Hmac256 or an EVP_PKEY held here is only read after
// it is made, so one may be shared by threads.
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

struct evp_pkey_st;     // EVP_PKEY
struct evp_mac_ctx_st;  // EVP_MAC_CTX

namespace rotsync::auth::crypto {

using Sha256Digest = std::array<unsigned char, 32>;

// nullopt only when OpenSSL fails (out of memory).
std::optional<Sha256Digest> sha256(std::string_view data);

// Equal lengths and equal bytes, in time independent of where they differ.
bool constant_time_equal(std::string_view a, std::string_view b);

// n bytes from OpenSSL's CSPRNG (RAND_bytes); nullopt if it fails.
std::optional<std::string> random_bytes(std::size_t n);

// Overwrites the string's bytes (OPENSSL_cleanse) and empties it.
void cleanse(std::string& secret);

// HMAC-SHA256 with one key, the key schedule computed once.
class Hmac256 {
 public:
  // nullptr when OpenSSL fails. `secret` may be any length but empty.
  static std::unique_ptr<const Hmac256> create(std::string_view secret);
  ~Hmac256();
  Hmac256(const Hmac256&) = delete;
  Hmac256& operator=(const Hmac256&) = delete;

  // The 32-byte MAC of `data`; nullopt when OpenSSL fails.
  std::optional<Sha256Digest> mac(std::string_view data) const;

 private:
  explicit Hmac256(evp_mac_ctx_st* keyed) : keyed_(keyed) {}
  evp_mac_ctx_st* keyed_;  // initialised with the key; only duplicated
};

struct PkeyDeleter {
  void operator()(evp_pkey_st* key) const;
};
using PkeyPtr = std::unique_ptr<evp_pkey_st, PkeyDeleter>;

inline constexpr std::size_t kEd25519KeyBytes = 32;
inline constexpr std::size_t kEd25519SignatureBytes = 64;

// From the 32-byte RFC 8032 encodings; nullptr if the length is wrong or
// OpenSSL refuses.
PkeyPtr ed25519_public_key(std::string_view raw);
PkeyPtr ed25519_private_key(std::string_view raw);
PkeyPtr ed25519_generate();

// The raw 32-byte public key ("x") or private key ("d") of an Ed25519 key.
std::optional<std::string> ed25519_raw_public(evp_pkey_st* key);
std::optional<std::string> ed25519_raw_private(evp_pkey_st* key);

// PureEdDSA (RFC 8032 section 5.1) over `data`: no pre-hash, so no digest
// is named (EVP_DigestVerify with a NULL EVP_MD). A signature that is not
// 64 bytes is false.
bool ed25519_verify(evp_pkey_st* key, std::string_view data,
                    std::string_view signature);
std::optional<std::string> ed25519_sign(evp_pkey_st* key, std::string_view data);

}  // namespace rotsync::auth::crypto
