# rotsync::grpc_service — the rotsync.v1 service on gRPC's callback API:
# request validation (through rotsync::codec), the rooms' subscriber streams
# and their bounded, coalescing send queues.
find_package(gRPC CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
add_library(rotsync_grpc_service
  call_gate.cc
  call_lifecycle.cc
  frame_reactor.cc
  frame_stream.cc
  push_targets_reactor.cc
  raw_message.cc
  room_streams.cc
  rooms.cc
  rotsync_service.cc
  server_options.cc
  stream_caller.cc
  stream_pacer.cc
  subscribe_reactor.cc
  sync_reactor.cc)
add_library(rotsync::grpc_service ALIAS rotsync_grpc_service)
target_include_directories(rotsync_grpc_service PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(rotsync_grpc_service PUBLIC
  rotsync::codec rotsync::runtime rotsync::metrics rotsync::config rotsync::auth rotsync::limits
  rotsync::proto gRPC::grpc++ spdlog::spdlog)
rotsync_warnings(rotsync_grpc_service)
# The generated service bases declare each method twice (the synchronous
# signature they disable and the callback one); overriding the callback one
# hides the other, which is the intent.
target_compile_options(rotsync_grpc_service PRIVATE -Wno-overloaded-virtual)
