add_executable(rotsync_limits_test
  client_registry_test.cc
  client_test.cc
  token_bucket_test.cc)
target_link_libraries(rotsync_limits_test PRIVATE rotsync::limits GTest::gtest_main)
set_target_properties(rotsync_limits_test PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
rotsync_warnings(rotsync_limits_test)
gtest_discover_tests(rotsync_limits_test PROPERTIES LABELS "unit")
