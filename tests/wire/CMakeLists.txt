# rotsync::wire: the COMPACT quantisation's bound against 100,000 random
# orientations per precision, bit packing, index lists; the SEGMENTS bound
# against 100,000 random turns per precision, turn records and the closed
# form (label "unit").
add_executable(rotsync_wire_test compact_test.cc segments_test.cc)
target_link_libraries(rotsync_wire_test PRIVATE rotsync::wire rotsync::math GTest::gtest_main)
rotsync_warnings(rotsync_wire_test)
gtest_discover_tests(rotsync_wire_test PROPERTIES LABELS "unit" TIMEOUT 120)
