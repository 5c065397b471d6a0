add_executable(rotsync_grpc_test stream_queue_test.cc room_streams_test.cc)
target_link_libraries(rotsync_grpc_test PRIVATE rotsync::grpc_service GTest::gtest_main)
set_target_properties(rotsync_grpc_test PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
rotsync_warnings(rotsync_grpc_test)
gtest_discover_tests(rotsync_grpc_test PROPERTIES LABELS "unit")
