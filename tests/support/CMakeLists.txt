# rotsync_test_support: helpers for tests that need a real rotsyncd
# (tests/client, tests/service). The server binary's path is compiled in as
# ROTSYNCD_PATH; while the tree has no rotsyncd target it is left out, and
# RotsyncdProcess::start() fails with a clear message (or the ROTSYNCD_PATH
# environment variable names a binary by hand).
find_package(nlohmann_json 3.11 CONFIG REQUIRED)

add_library(rotsync_test_support rotsyncd_process.cc)
target_include_directories(rotsync_test_support PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_features(rotsync_test_support PUBLIC cxx_std_20)
target_link_libraries(rotsync_test_support
  PUBLIC absl::status absl::statusor
  PRIVATE nlohmann_json::nlohmann_json)
if(TARGET rotsyncd)
  target_compile_definitions(rotsync_test_support PRIVATE
    ROTSYNCD_PATH="$<TARGET_FILE:rotsyncd>")
  # Building a test that starts the server builds the server.
  add_dependencies(rotsync_test_support rotsyncd)
endif()
rotsync_warnings(rotsync_test_support)

# rotsync_test_credentials: keys, tokens (rotsync::auth) and certificates
# (the openssl command-line tool) made at test time, for tests that run a
# rotsyncd with authentication or TLS.
add_library(rotsync_test_credentials test_credentials.cc)
target_include_directories(rotsync_test_credentials PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_features(rotsync_test_credentials PUBLIC cxx_std_20)
target_link_libraries(rotsync_test_credentials
  PUBLIC rotsync::auth absl::status absl::statusor)
rotsync_warnings(rotsync_test_credentials)
