# The load-test harness (load/).
#   rotsync_load_histogram_test  the histogram against known streams (unit)
#   rotsync_load_report_test     the report's JSON shape and CSV (unit)
#   rotsync_load_frame_wire_test the frame wire reader against protobuf (unit)
#   rotsync_load_write_queue_test the streams' write queue: batches, bounds (unit)
#   rotsync_load_smoke_test      a short run of build/bin/rotsync-load against
#                                a real rotsyncd (service; only with rotsyncd)
add_executable(rotsync_load_histogram_test histogram_test.cc)
target_link_libraries(rotsync_load_histogram_test PRIVATE
  rotsync_load_stats GTest::gtest_main)
rotsync_warnings(rotsync_load_histogram_test)
gtest_discover_tests(rotsync_load_histogram_test
  PROPERTIES LABELS "unit" TIMEOUT 60)

add_executable(rotsync_load_report_test report_test.cc)
target_link_libraries(rotsync_load_report_test PRIVATE
  rotsync_load GTest::gtest_main)
rotsync_warnings(rotsync_load_report_test)
gtest_discover_tests(rotsync_load_report_test
  PROPERTIES LABELS "unit" TIMEOUT 60)

add_executable(rotsync_load_frame_wire_test frame_wire_test.cc)
target_link_libraries(rotsync_load_frame_wire_test PRIVATE
  rotsync_load rotsync::proto GTest::gtest_main)
rotsync_warnings(rotsync_load_frame_wire_test)
gtest_discover_tests(rotsync_load_frame_wire_test
  PROPERTIES LABELS "unit" TIMEOUT 60)

add_executable(rotsync_load_write_queue_test write_queue_test.cc)
target_link_libraries(rotsync_load_write_queue_test PRIVATE
  rotsync_load rotsync::client GTest::gtest_main)
rotsync_warnings(rotsync_load_write_queue_test)
gtest_discover_tests(rotsync_load_write_queue_test
  PROPERTIES LABELS "unit" TIMEOUT 60)

if(TARGET rotsyncd)
  find_package(nlohmann_json 3.11 CONFIG REQUIRED)
  add_executable(rotsync_load_smoke_test smoke_test.cc)
  target_link_libraries(rotsync_load_smoke_test PRIVATE
    rotsync::client rotsync_test_support rotsync_test_credentials
    nlohmann_json::nlohmann_json
    GTest::gtest_main)
  target_compile_definitions(rotsync_load_smoke_test PRIVATE
    ROTSYNC_LOAD_PATH="$<TARGET_FILE:rotsync-load>")
  # The test runs the harness binary: building the test builds it.
  add_dependencies(rotsync_load_smoke_test rotsync-load)
  rotsync_warnings(rotsync_load_smoke_test)
  gtest_discover_tests(rotsync_load_smoke_test
    PROPERTIES LABELS "service" TIMEOUT 120)
endif()
