add_executable(rotsync_math_test
  euler_test.cc
  explain_test.cc
  look_at_test.cc
  matrix_test.cc
  quaternion_test.cc
  rotate_towards_test.cc
  turn_set_test.cc
  validate_test.cc)
target_link_libraries(rotsync_math_test PRIVATE rotsync::math GTest::gtest_main)
# Test binaries stay out of build/bin, which holds what users run.
set_target_properties(rotsync_math_test PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
rotsync_warnings(rotsync_math_test)
gtest_discover_tests(rotsync_math_test PROPERTIES LABELS "unit")
