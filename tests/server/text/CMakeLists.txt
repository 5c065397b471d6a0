add_executable(rotsync_text_test utf8_test.cc)
target_link_libraries(rotsync_text_test PRIVATE rotsync::text GTest::gtest_main)
set_target_properties(rotsync_text_test PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
rotsync_warnings(rotsync_text_test)
gtest_discover_tests(rotsync_text_test PROPERTIES LABELS "unit" TEST_PREFIX "text.")
