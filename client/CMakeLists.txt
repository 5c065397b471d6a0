# rotsync::client — the C++ client library of the rotsync.v1 service.
# Depends on the proto (messages and stubs), the math and gRPC only; never
# on server/.
find_package(gRPC CONFIG REQUIRED)

add_library(rotsync_client
  src/client.cc
  src/compact_decoder.cc
  src/index_table_edit.cc
  src/motion.cc
  src/segments_decoder.cc
  src/interpolated_room.cc
  src/convert.cc
  src/credentials.cc
  src/room_state.cc
  src/streams.cc)
add_library(rotsync::client ALIAS rotsync_client)
target_include_directories(rotsync_client
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(rotsync_client PUBLIC cxx_std_20)
target_link_libraries(rotsync_client
  PUBLIC rotsync::math absl::status absl::statusor
  PRIVATE rotsync::proto rotsync::health_proto rotsync::wire gRPC::grpc++)
rotsync_warnings(rotsync_client)

# The Python client (pure Python; its generated stubs).
add_subdirectory(python)
