# rotsync::wire — the wire-format pieces rotsync writes and reads by hand:
# protobuf's varints and fields (protobuf_writer.h) and COMPACT frames'
# quantised orientations and index lists (compact.h), SEGMENTS frames'
# turns and their closed form (segments.h). GLM only: the server's
# encoders, the C++ client and rotsync-load all use it.
add_library(rotsync_wire src/compact.cc src/segments.cc)
add_library(rotsync::wire ALIAS rotsync_wire)
target_include_directories(rotsync_wire PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(rotsync_wire PUBLIC cxx_std_20)
target_link_libraries(rotsync_wire PUBLIC glm::glm)
rotsync_warnings(rotsync_wire)
