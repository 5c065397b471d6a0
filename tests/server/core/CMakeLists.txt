add_executable(rotsync_core_test
  room_test.cc
  room_motion_test.cc
  tick_schedule_test.cc)
# rotsync::wire: the motions' reader evaluates them as SEGMENTS clients do.
target_link_libraries(rotsync_core_test PRIVATE rotsync::core rotsync::wire GTest::gtest_main)
set_target_properties(rotsync_core_test PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
rotsync_warnings(rotsync_core_test)
gtest_discover_tests(rotsync_core_test PROPERTIES LABELS "unit")
