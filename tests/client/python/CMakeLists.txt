# Python client tests (client/python) against real rotsyncd processes: every
# target form converging tick by tick as the C++ library computes it
# (build/bin/rotsync math), errors, health, reflection, the example.
if(NOT TARGET rotsyncd OR NOT TARGET rotsync_python_stubs)
  return()
endif()
add_test(NAME client_python
  COMMAND ${ROTSYNC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_python_client.py -v
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(client_python PROPERTIES
  LABELS "service"
  TIMEOUT 180
  ENVIRONMENT "ROTSYNCD=$<TARGET_FILE:rotsyncd>;ROTSYNC_CLI=$<TARGET_FILE:rotsync>;ROTSYNC_TEST_STUBS=${ROTSYNC_PYTHON_STUBS};ROTSYNC_PYTHON_STUBS=${ROTSYNC_PYTHON_STUBS}")

# Credentials against real rotsyncd processes: bearer tokens (roles, the
# token callback, the plaintext refusal, Sync's refresh_token, the
# mint_token example) and TLS / mTLS (certificates from the openssl CLI).
foreach(_name auth tls)
  add_test(NAME client_python_${_name}
    COMMAND ${ROTSYNC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_${_name}.py -v
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(client_python_${_name} PROPERTIES
    LABELS "service"
    TIMEOUT 180
    ENVIRONMENT "ROTSYNCD=$<TARGET_FILE:rotsyncd>;ROTSYNC_TEST_STUBS=${ROTSYNC_PYTHON_STUBS};ROTSYNC_PYTHON_STUBS=${ROTSYNC_PYTHON_STUBS}")
endforeach()

# RoomState (frames applied removals first), no server: label "unit".
add_test(NAME client_python_room_state
  COMMAND ${ROTSYNC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_room_state.py -v
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(client_python_room_state PROPERTIES
  LABELS "unit"
  TIMEOUT 60
  ENVIRONMENT "ROTSYNC_PYTHON_STUBS=${ROTSYNC_PYTHON_STUBS}")

# COMPACT frames, no server (label "unit"): the decoder against frames a
# test-side encoder builds from the proto's spec (every precision within its
# bound, index list edge cases, every malformed payload), and the golden
# frames of the server's C++ encoder (tests/data/wire/compact_frames.json;
# fails, not skips, while that file is missing).
foreach(_name compact compact_golden)
  add_test(NAME client_python_${_name}
    COMMAND ${ROTSYNC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_${_name}.py -v
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(client_python_${_name} PROPERTIES
    LABELS "unit"
    TIMEOUT 60
    ENVIRONMENT "ROTSYNC_PYTHON_STUBS=${ROTSYNC_PYTHON_STUBS}")
endforeach()

# COMPACT subscriptions against a real rotsyncd: 200 turning objects as
# PROTO and COMPACT at every common tick, frame_interval_ticks, deletions
# and creations, resume, the options the server refuses.
add_test(NAME client_python_compact_streams
  COMMAND ${ROTSYNC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_compact_streams.py -v
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(client_python_compact_streams PROPERTIES
  LABELS "service"
  TIMEOUT 180
  ENVIRONMENT "ROTSYNCD=$<TARGET_FILE:rotsyncd>;ROTSYNC_TEST_STUBS=${ROTSYNC_PYTHON_STUBS};ROTSYNC_PYTHON_STUBS=${ROTSYNC_PYTHON_STUBS}")

# InterpolatedRoom (client-side interpolation), no server (label "unit"):
# slerp against scipy's Slerp (Debian's python3-scipy), a constant-speed
# turn sampled at 144 Hz from 20 Hz frames, holds, sign flips, DELTAs
# without an object, removals and snapshots, extrapolation, the clock offset.
add_test(NAME client_python_interpolation
  COMMAND ${ROTSYNC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_interpolation.py -v
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(client_python_interpolation PROPERTIES
  LABELS "unit"
  TIMEOUT 60
  ENVIRONMENT "ROTSYNC_PYTHON_STUBS=${ROTSYNC_PYTHON_STUBS}")

# The same against a real rotsyncd: a turn about +Y with
# frame_interval_ticks=3, sampled between frames; examples/interpolate.py
# (PROTO, and with --encoding segments).
add_test(NAME client_python_interpolation_service
  COMMAND ${ROTSYNC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_interpolation_service.py -v
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(client_python_interpolation_service PROPERTIES
  LABELS "service"
  TIMEOUT 120
  ENVIRONMENT "ROTSYNCD=$<TARGET_FILE:rotsyncd>;ROTSYNC_TEST_STUBS=${ROTSYNC_PYTHON_STUBS};ROTSYNC_PYTHON_STUBS=${ROTSYNC_PYTHON_STUBS}")

# SEGMENTS frames, no server (label "unit"): the decoder against frames a
# test-side encoder (segments_encoder.py) builds from the proto's spec (every
# precision, 4..16 bits and floats, within its bound at every tick; 180-degree
# turns and the negate bit; arrival exactly at the target; every malformed
# payload; the options; InterpolatedRoom evaluating motions), and the golden
# frames of the server's C++ encoder (tests/data/wire/segments_frames.json;
# fails, not skips, while that file is missing).
foreach(_name segments segments_golden)
  add_test(NAME client_python_${_name}
    COMMAND ${ROTSYNC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_${_name}.py -v
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(client_python_${_name} PROPERTIES
    LABELS "unit"
    TIMEOUT 60
    ENVIRONMENT "ROTSYNC_PYTHON_STUBS=${ROTSYNC_PYTHON_STUBS}")
endforeach()

# SEGMENTS subscriptions against a real rotsyncd: 200 objects retargeted at
# random, PROTO against SEGMENTS (0.3 degrees, and floats) at every PROTO
# tick; resume with the previous stream's decoder; Sync; refused options.
add_test(NAME client_python_segments_streams
  COMMAND ${ROTSYNC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_segments_streams.py -v
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(client_python_segments_streams PROPERTIES
  LABELS "service"
  TIMEOUT 180
  ENVIRONMENT "ROTSYNCD=$<TARGET_FILE:rotsyncd>;ROTSYNC_TEST_STUBS=${ROTSYNC_PYTHON_STUBS};ROTSYNC_PYTHON_STUBS=${ROTSYNC_PYTHON_STUBS}")
