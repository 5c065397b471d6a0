find_package(nlohmann_json 3.11 CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)

add_executable(rotsyncd_config_test
  flags_test.cc
  logging_test.cc
  settings_test.cc
  test_support.cc)
target_link_libraries(rotsyncd_config_test PRIVATE
  rotsyncd_config rotsyncd_logging spdlog::spdlog nlohmann_json::nlohmann_json
  GTest::gtest_main)
set_target_properties(rotsyncd_config_test PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
rotsync_warnings(rotsyncd_config_test)
# The prefix lets `ctest -R rotsyncd` select these tests.
gtest_discover_tests(rotsyncd_config_test TEST_PREFIX "rotsyncd." PROPERTIES LABELS "unit")
