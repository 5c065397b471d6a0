# The C++ client library.
#   rotsync_client_convert_test  conversions to and from rotsync.v1 (no
#                                server; label "unit")
#   rotsync_client_room_state_test  RoomState, frames applied removals
#                                first (no server; label "unit")
#   rotsync_client_credentials_test  token sources, loopback and plaintext
#                                checks, TLS file errors, failing token
#                                sources (no server; label "unit")
#   rotsync_client_test          every Client method against a real rotsyncd
#                                started by tests/support (label "service";
#                                registered only when the tree has rotsyncd)
#   rotsync_client_auth_test     tokens, TLS and mTLS against real rotsyncds
#                                with keys and certificates made at test time
#                                (label "service"; only with rotsyncd)
find_package(gRPC CONFIG REQUIRED)

add_executable(rotsync_client_convert_test convert_test.cc)
target_include_directories(rotsync_client_convert_test PRIVATE
  ${PROJECT_SOURCE_DIR}/client/src)
target_link_libraries(rotsync_client_convert_test PRIVATE
  rotsync::client rotsync::proto gRPC::grpc++ GTest::gtest_main)
rotsync_warnings(rotsync_client_convert_test)
gtest_discover_tests(rotsync_client_convert_test
  PROPERTIES LABELS "unit" TIMEOUT 60)

# The COMPACT and SEGMENTS decoders on the shared golden vectors
# (tests/data/wire), and malformed frames (no server; label "unit").
find_package(nlohmann_json CONFIG REQUIRED)
add_executable(rotsync_client_compact_test compact_decoder_test.cc segments_decoder_test.cc)
target_include_directories(rotsync_client_compact_test PRIVATE
  ${PROJECT_SOURCE_DIR}/client/src)
target_link_libraries(rotsync_client_compact_test PRIVATE
  rotsync::client rotsync::proto rotsync::wire nlohmann_json::nlohmann_json gRPC::grpc++
  GTest::gtest_main)
target_compile_definitions(rotsync_client_compact_test PRIVATE
  ROTSYNC_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/data/wire")
rotsync_warnings(rotsync_client_compact_test)
gtest_discover_tests(rotsync_client_compact_test
  PROPERTIES LABELS "unit" TIMEOUT 60)

# InterpolatedRoom (no server; label "unit").
add_executable(rotsync_client_interpolated_room_test interpolated_room_test.cc)
target_link_libraries(rotsync_client_interpolated_room_test PRIVATE
  rotsync::client GTest::gtest_main)
rotsync_warnings(rotsync_client_interpolated_room_test)
gtest_discover_tests(rotsync_client_interpolated_room_test
  PROPERTIES LABELS "unit" TIMEOUT 60)

add_executable(rotsync_client_room_state_test room_state_test.cc)
target_link_libraries(rotsync_client_room_state_test PRIVATE
  rotsync::client GTest::gtest_main)
rotsync_warnings(rotsync_client_room_state_test)
gtest_discover_tests(rotsync_client_room_state_test
  PROPERTIES LABELS "unit" TIMEOUT 60)

add_executable(rotsync_client_credentials_test credentials_test.cc)
target_include_directories(rotsync_client_credentials_test PRIVATE
  ${PROJECT_SOURCE_DIR}/client/src)
target_link_libraries(rotsync_client_credentials_test PRIVATE
  rotsync::client rotsync_test_credentials gRPC::grpc++ GTest::gmock
  GTest::gtest_main)
rotsync_warnings(rotsync_client_credentials_test)
gtest_discover_tests(rotsync_client_credentials_test
  PROPERTIES LABELS "unit" TIMEOUT 60)

add_executable(rotsync_client_test client_test.cc)
target_link_libraries(rotsync_client_test PRIVATE
  rotsync::client rotsync_test_support GTest::gmock GTest::gtest_main)
rotsync_warnings(rotsync_client_test)
if(TARGET rotsyncd)
  gtest_discover_tests(rotsync_client_test
    PROPERTIES LABELS "service" TIMEOUT 120)
endif()

add_executable(rotsync_client_auth_test auth_test.cc)
target_link_libraries(rotsync_client_auth_test PRIVATE
  rotsync::client rotsync_test_support rotsync_test_credentials gRPC::grpc++
  GTest::gmock GTest::gtest_main)
rotsync_warnings(rotsync_client_auth_test)
if(TARGET rotsyncd)
  gtest_discover_tests(rotsync_client_auth_test
    PROPERTIES LABELS "service" TIMEOUT 120)
endif()

# The clients in other languages (client/python, client/node), each against
# real rotsyncd processes (label "service").
add_subdirectory(python)
add_subdirectory(node)
