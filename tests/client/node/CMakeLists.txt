# Node.js client tests (client/node) against real rotsyncd processes. Each
# *.test.js file starts its own server (fixture.js) and is one ctest entry,
# run by Node's built-in test runner, so `ctest -j2` runs them in parallel.
# The tests load the client, and its npm packages, by relative path from
# client/node/node_modules, which ./scripts/deps installs with npm ci.
if(TARGET rotsyncd)
  find_program(ROTSYNC_NODE NAMES node nodejs)
  if(NOT ROTSYNC_NODE)
    message(WARNING "node not found: the Node.js client tests are not registered")
    return()
  endif()
  if(NOT EXISTS ${PROJECT_SOURCE_DIR}/client/node/node_modules/@grpc/grpc-js)
    # Registered all the same: a missing install should fail, not skip.
    message(WARNING "client/node/node_modules is missing: run ./scripts/deps "
                    "before the Node.js client tests")
  endif()

  foreach(_name rooms targets streams errors health example room_state auth tls mint_token
                compact_streams segments_streams)
    add_test(NAME client_node_${_name}
      COMMAND ${ROTSYNC_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/${_name}.test.js
      WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
    set_tests_properties(client_node_${_name} PROPERTIES
      LABELS "service"
      TIMEOUT 120
      ENVIRONMENT "ROTSYNCD=$<TARGET_FILE:rotsyncd>;ROTSYNC_CLI=$<TARGET_FILE:rotsync>")
  endforeach()

  # No server (label "unit"): the COMPACT and SEGMENTS decoders against
  # frames test-side encoders build from the proto's spec, the golden frames
  # of the server's C++ encoders (tests/data/wire/compact_frames.json and
  # segments_frames.json; each fails, not skips, while its file is missing),
  # and InterpolatedRoom (slerp against the closed form, 144 Hz renders from
  # 20 Hz frames, holds, the clock offset; SEGMENTS motions at the render
  # tick, in segments.test.js).
  foreach(_name compact compact_golden segments segments_golden interpolation)
    add_test(NAME client_node_${_name}
      COMMAND ${ROTSYNC_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/${_name}.test.js
      WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
    set_tests_properties(client_node_${_name} PROPERTIES
      LABELS "unit"
      TIMEOUT 60)
  endforeach()
endif()
