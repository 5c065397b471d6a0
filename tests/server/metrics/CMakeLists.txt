add_executable(rotsync_metrics_test metrics_test.cc)
target_link_libraries(rotsync_metrics_test PRIVATE rotsync::metrics GTest::gtest_main)
set_target_properties(rotsync_metrics_test PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
rotsync_warnings(rotsync_metrics_test)
gtest_discover_tests(rotsync_metrics_test PROPERTIES LABELS "unit")
