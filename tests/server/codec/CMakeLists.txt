add_executable(rotsync_codec_test
  field_path_test.cc
  ids_test.cc
  geometry_codec_test.cc
  target_codec_test.cc
  model_codec_test.cc
  frame_encoder_test.cc
  compact_frame_encoder_test.cc
  segments_frame_encoder_test.cc
  request_parse_test.cc)
find_package(nlohmann_json CONFIG REQUIRED)
target_link_libraries(rotsync_codec_test PRIVATE
  rotsync::codec nlohmann_json::nlohmann_json GTest::gmock GTest::gtest_main)
target_compile_definitions(rotsync_codec_test PRIVATE
  ROTSYNC_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/data/wire")
set_target_properties(rotsync_codec_test PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
rotsync_warnings(rotsync_codec_test)
# The prefix lets `ctest -R codec` pick these out of the whole suite.
gtest_discover_tests(rotsync_codec_test TEST_PREFIX "codec."
  PROPERTIES LABELS "unit")
