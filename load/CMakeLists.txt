# build/bin/rotsync-load: the load-test harness (issue 4).
#
#   rotsync_load_stats  the histogram and the report (JSON, CSV, summary, HTML):
#                       no gRPC, so the unit tests stay light
#   rotsync_load        the harness: flags (options), the shared run state
#                       (run_state.h), the stream reactors (streams) and
#                       their wire reader of frames (frame_wire), the
#                       run loop with its open-loop pusher (runner), the
#                       metrics scrape and --sweep
#   rotsync-load        main() only: wires the flags to the run
find_package(gRPC CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3.11 CONFIG REQUIRED)

add_library(rotsync_load_stats
  histogram.cc
  html_report.cc
  report.cc)
target_include_directories(rotsync_load_stats PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_features(rotsync_load_stats PUBLIC cxx_std_20)
target_link_libraries(rotsync_load_stats PUBLIC nlohmann_json::nlohmann_json)
rotsync_warnings(rotsync_load_stats)

add_library(rotsync_load
  frame_wire.cc
  options.cc
  metrics_scrape.cc
  proc_stat.cc
  runner.cc
  streams.cc
  sweep.cc)
target_link_libraries(rotsync_load
  PUBLIC rotsync_load_stats CLI11::CLI11 absl::status absl::statusor
  PRIVATE rotsync::client rotsync::proto rotsync::math rotsync::wire gRPC::grpc++)
rotsync_warnings(rotsync_load)

add_executable(rotsync-load main.cc)
target_link_libraries(rotsync-load PRIVATE rotsync_load absl::synchronization)
rotsync_warnings(rotsync-load)
