# Service integration tests: real rotsyncd processes driven over 127.0.0.1 by
# Python's grpcio (Debian's python3-grpcio, python3-protobuf, python3-scipy),
# a second language's client, with the stubs client/python generates at
# build time. Each ctest entry is one Python module, so `ctest -j2` runs
# them in parallel. Labels: "service" (default run), "soak" (long runs,
# kept out of the default run) and "memory" (bounds on rotsyncd's RSS: the
# sanitizer builds skip them, since ASan's allocator, its quarantine and
# redzones, is then what RSS shows).
if(NOT TARGET rotsyncd)
  return()
endif()

# The stubs are client/python's (rotsync.v1, health, reflection).
if(NOT TARGET rotsync_python_stubs)
  return()
endif()
set(_gen ${ROTSYNC_PYTHON_STUBS})

# name, module, labels (comma-separated), timeout (s)
set(_tests
  "service_unary|test_unary.py|service|120"
  "service_targets|test_targets.py|service|120"
  "service_errors|test_errors.py|service|120"
  "service_streams|test_streams.py|service|120"
  "service_lifecycle|test_lifecycle.py|service|120"
  "service_slow_subscriber|test_slow_subscriber.py|service,memory|120"
  "service_hostile|test_hostile.py|service|120"
  "service_auth|test_auth.py|service|180"
  "service_tls|test_tls.py|service|120"
  "service_limits|test_limits.py|service|120"
  "service_http2|test_http2.py|service|120"
  "service_soak|test_soak.py|soak|900")
foreach(_t IN LISTS _tests)
  string(REPLACE "|" ";" _f "${_t}")
  list(GET _f 0 _name)
  list(GET _f 1 _module)
  list(GET _f 2 _labels)
  string(REPLACE "," ";" _labels "${_labels}")
  list(GET _f 3 _timeout)
  add_test(NAME ${_name}
    COMMAND ${ROTSYNC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/${_module} -v
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(${_name} PROPERTIES
    LABELS "${_labels}"
    TIMEOUT ${_timeout}
    ENVIRONMENT "ROTSYNCD=$<TARGET_FILE:rotsyncd>;ROTSYNC_TEST_STUBS=${_gen}")
endforeach()
