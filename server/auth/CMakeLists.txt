# rotsync::auth — bearer-token authentication (JWT: compact JWS with HS256
# or EdDSA, keys from a JWK Set file) and the authorization policy. Depends
# on OpenSSL 3 (libcrypto), nlohmann_json and Abseil; no gRPC, no logging,
# no clock reads: time is passed in as unix seconds.
find_package(OpenSSL 3 REQUIRED)
find_package(nlohmann_json 3.11 CONFIG REQUIRED)

add_library(rotsync_auth
  authenticator.cc
  base64url.cc
  crypto.cc
  failure.cc
  jwk.cc
  jws.cc
  key_file.cc
  key_set.cc
  policy.cc
  principal.cc
  signer.cc
  strict_json.cc
  text.cc
  verifier.cc)
add_library(rotsync::auth ALIAS rotsync_auth)
target_include_directories(rotsync_auth PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_features(rotsync_auth PUBLIC cxx_std_20)
# The API headers include neither OpenSSL nor nlohmann_json; only the
# internal ones (crypto.h forward-declares, strict_json.h and jwk.h use it).
target_link_libraries(rotsync_auth
  PUBLIC absl::status absl::statusor absl::flat_hash_map
  PRIVATE rotsync::text OpenSSL::Crypto nlohmann_json::nlohmann_json absl::flat_hash_set
          absl::strings)
rotsync_warnings(rotsync_auth)
