add_executable(rotsync_grpc_test stream_queue_test.cc room_streams_test.cc service_test.cc
  trust_test.cc)
target_link_libraries(rotsync_grpc_test PRIVATE rotsync::grpc_service GTest::gtest_main)
set_target_properties(rotsync_grpc_test PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
rotsync_warnings(rotsync_grpc_test)
gtest_discover_tests(rotsync_grpc_test PROPERTIES LABELS "unit")
# GCC 12's -Wnull-dereference fires inside gRPC's own call_op_set.h when the
# generic stub (raw request bodies) is inlined at -O3; nothing of ours.
set_source_files_properties(service_test.cc trust_test.cc PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)
