add_executable(rotsync_runtime_test runtime_test.cc)
target_link_libraries(rotsync_runtime_test PRIVATE rotsync::runtime GTest::gtest_main)
set_target_properties(rotsync_runtime_test PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
rotsync_warnings(rotsync_runtime_test)
gtest_discover_tests(rotsync_runtime_test PROPERTIES LABELS "unit")
