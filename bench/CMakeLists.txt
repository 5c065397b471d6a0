# Benchmarks (Google Benchmark). Figures and the commands that produce them:
# docs/BENCHMARKS.md. Speed is measured here, never asserted by a test.
find_package(benchmark CONFIG REQUIRED)

add_executable(rotsync_math_benchmark
  math/turn_set_benchmark.cc)
target_link_libraries(rotsync_math_benchmark PRIVATE
  rotsync::math glm::glm benchmark::benchmark)
rotsync_warnings(rotsync_math_benchmark)

add_executable(rotsync_server_benchmark
  server/frame_encoder_benchmark.cc)
target_link_libraries(rotsync_server_benchmark PRIVATE
  rotsync::codec benchmark::benchmark)
rotsync_warnings(rotsync_server_benchmark)

add_executable(rotsync_room_benchmark
  server/room_tick_benchmark.cc)
target_link_libraries(rotsync_room_benchmark PRIVATE
  rotsync::core rotsync::codec benchmark::benchmark)
rotsync_warnings(rotsync_room_benchmark)

add_executable(rotsync_limits_benchmark
  server/limits_benchmark.cc)
target_link_libraries(rotsync_limits_benchmark PRIVATE
  rotsync::limits benchmark::benchmark)
rotsync_warnings(rotsync_limits_benchmark)

add_executable(rotsync_auth_benchmark
  server/auth_benchmark.cc)
target_link_libraries(rotsync_auth_benchmark PRIVATE
  rotsync::auth benchmark::benchmark)
rotsync_warnings(rotsync_auth_benchmark)

if(ROTSYNC_BUILD_TESTS)
  # Runs every benchmark for a moment on small sizes, so that the default test
  # run catches one that crashes or whose accuracy self-check reports an error
  # (Google Benchmark prints "ERROR OCCURRED" for SkipWithError). No timing is
  # asserted.
  add_test(NAME math_benchmark_smoke
    COMMAND rotsync_math_benchmark
      --benchmark_min_time=0.01
      "--benchmark_filter=/(objects:)?1000(/|$)|Hard")
  set_tests_properties(math_benchmark_smoke PROPERTIES
    LABELS "smoke"
    FAIL_REGULAR_EXPRESSION "ERROR OCCURRED"
    TIMEOUT 120)
  add_test(NAME server_benchmark_smoke
    COMMAND rotsync_server_benchmark --benchmark_min_time=0.01 "--benchmark_filter=/100$")
  set_tests_properties(server_benchmark_smoke PROPERTIES
    LABELS "smoke"
    FAIL_REGULAR_EXPRESSION "ERROR OCCURRED"
    TIMEOUT 120)
  add_test(NAME room_benchmark_smoke
    COMMAND rotsync_room_benchmark --benchmark_min_time=0.01 "--benchmark_filter=/1000$")
  set_tests_properties(room_benchmark_smoke PROPERTIES
    LABELS "smoke"
    FAIL_REGULAR_EXPRESSION "ERROR OCCURRED"
    TIMEOUT 120)
  add_test(NAME limits_benchmark_smoke
    COMMAND rotsync_limits_benchmark --benchmark_min_time=0.01)
  set_tests_properties(limits_benchmark_smoke PROPERTIES
    LABELS "smoke"
    FAIL_REGULAR_EXPRESSION "ERROR OCCURRED"
    TIMEOUT 120)
  add_test(NAME auth_benchmark_smoke
    COMMAND rotsync_auth_benchmark --benchmark_min_time=0.01)
  set_tests_properties(auth_benchmark_smoke PROPERTIES
    LABELS "smoke"
    FAIL_REGULAR_EXPRESSION "ERROR OCCURRED"
    TIMEOUT 120)
endif()
