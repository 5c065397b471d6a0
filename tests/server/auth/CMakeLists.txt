find_package(nlohmann_json 3.11 CONFIG REQUIRED)
find_package(OpenSSL 3 REQUIRED)

add_executable(rotsync_auth_test
  authenticator_test.cc
  base64url_test.cc
  crypto_test.cc
  failure_test.cc
  interop_test.cc
  jwk_test.cc
  jws_test.cc
  key_file_test.cc
  key_set_test.cc
  policy_test.cc
  principal_test.cc
  signer_test.cc
  strict_json_test.cc
  text_test.cc
  verifier_test.cc)
# The internal headers (strict_json.h, jwk.h, crypto.h) are tested too, so
# the test links what they use.
target_link_libraries(rotsync_auth_test PRIVATE
  rotsync::auth nlohmann_json::nlohmann_json OpenSSL::Crypto GTest::gtest_main)
# interop_test.cc runs PyJWT (python3-jwt) on the scripts in testdata/.
target_compile_definitions(rotsync_auth_test PRIVATE
  ROTSYNC_PYTHON3="${ROTSYNC_PYTHON3}"
  ROTSYNC_AUTH_TESTDATA="${CMAKE_CURRENT_SOURCE_DIR}/testdata")
set_target_properties(rotsync_auth_test PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
rotsync_warnings(rotsync_auth_test)
# The prefix lets `ctest -R auth` select these tests.
gtest_discover_tests(rotsync_auth_test TEST_PREFIX "auth." PROPERTIES LABELS "unit")
