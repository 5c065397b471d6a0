# rotsync::limits — per-principal fair-share limits: token buckets for RPCs
# and targets, counts of open streams and rooms, the registry of principals.
# Beside the simulation core: core's time types and Abseil; no gRPC, no
# logging, no clock reads: time is passed in.
find_package(Threads REQUIRED)
add_library(rotsync_limits
  client_limits.cc
  token_bucket.cc)
add_library(rotsync::limits ALIAS rotsync_limits)
target_include_directories(rotsync_limits PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_features(rotsync_limits PUBLIC cxx_std_20)
target_link_libraries(rotsync_limits PUBLIC
  rotsync::core absl::flat_hash_map Threads::Threads)
rotsync_warnings(rotsync_limits)
