# rotsync::codec — rotsync.v1 messages to and from the simulation core:
# checked parsing of requests (every error names its field), answers, page
# tokens, and the frame encoder whose bytes every subscriber shares.
add_library(rotsync_codec
  field_path.cc
  geometry_codec.cc
  ids.cc
  target_codec.cc
  model_codec.cc
  frame_encoder.cc
  frame_head.cc
  compact_frame_encoder.cc
  segments_frame_encoder.cc
  frame_writer.cc
  request_parse.cc)
add_library(rotsync::codec ALIAS rotsync_codec)
target_include_directories(rotsync_codec PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_features(rotsync_codec PUBLIC cxx_std_20)
target_link_libraries(rotsync_codec PUBLIC
  rotsync::core rotsync::proto rotsync::config rotsync::wire
  absl::status absl::statusor absl::strings
  PRIVATE rotsync::text)
rotsync_warnings(rotsync_codec)
