add_executable(rotsync_config_test
  host_port_test.cc
  server_config_test.cc
  settings_table_test.cc
  value_text_test.cc)
target_link_libraries(rotsync_config_test PRIVATE rotsync::config GTest::gtest_main)
set_target_properties(rotsync_config_test PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
rotsync_warnings(rotsync_config_test)
# The prefix lets `ctest -R config` select these tests.
gtest_discover_tests(rotsync_config_test TEST_PREFIX "config." PROPERTIES LABELS "unit")
