add_executable(rotsync_codec_test
  field_path_test.cc
  ids_test.cc
  geometry_codec_test.cc
  target_codec_test.cc
  model_codec_test.cc
  frame_encoder_test.cc
  request_parse_test.cc)
target_link_libraries(rotsync_codec_test PRIVATE
  rotsync::codec GTest::gmock GTest::gtest_main)
set_target_properties(rotsync_codec_test PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
rotsync_warnings(rotsync_codec_test)
# The prefix lets `ctest -R codec` pick these out of the whole suite.
gtest_discover_tests(rotsync_codec_test TEST_PREFIX "codec."
  PROPERTIES LABELS "unit")
