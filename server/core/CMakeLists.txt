# rotsync::core — the simulation core: rooms, objects, commands, tick
# stepping. Depends on rotsync::math and Abseil (status, containers); no
# gRPC, no logging, no clock reads: time is passed in.
add_library(rotsync_core
  room.cc
  tick_schedule.cc)
add_library(rotsync::core ALIAS rotsync_core)
target_include_directories(rotsync_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_features(rotsync_core PUBLIC cxx_std_20)
target_link_libraries(rotsync_core PUBLIC
  rotsync::math absl::status absl::statusor absl::flat_hash_map)
rotsync_warnings(rotsync_core)
