add_executable(rotsync_core_test
  room_test.cc
  tick_schedule_test.cc)
target_link_libraries(rotsync_core_test PRIVATE rotsync::core GTest::gtest_main)
set_target_properties(rotsync_core_test PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
rotsync_warnings(rotsync_core_test)
gtest_discover_tests(rotsync_core_test PROPERTIES LABELS "unit")
