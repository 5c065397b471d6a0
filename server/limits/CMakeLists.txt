# rotsync::limits — per-principal fair-share limits. So far the token bucket.
# Beside the simulation core: core's time types; no gRPC, no logging, no
# clock reads: time is passed in.
add_library(rotsync_limits
  token_bucket.cc)
add_library(rotsync::limits ALIAS rotsync_limits)
target_include_directories(rotsync_limits PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_features(rotsync_limits PUBLIC cxx_std_20)
target_link_libraries(rotsync_limits PUBLIC rotsync::core)
rotsync_warnings(rotsync_limits)
