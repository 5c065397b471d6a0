# Service integration tests: real rotsyncd processes driven over 127.0.0.1 by
# Python's grpcio (Debian's python3-grpcio, python3-protobuf, python3-scipy),
# a second language's client. Stubs are generated at build time into
# ${CMAKE_CURRENT_BINARY_DIR}/gen. Each ctest entry is one Python module, so
# `ctest -j2` runs them in parallel. Labels: "service" (default run) and
# "soak" (long runs, kept out of the default run).
if(NOT TARGET rotsyncd)
  return()
endif()

find_program(ROTSYNC_PROTOC NAMES protoc REQUIRED)
find_program(ROTSYNC_GRPC_PYTHON_PLUGIN NAMES grpc_python_plugin
             PATHS /usr/bin NO_DEFAULT_PATH)
set(ROTSYNC_GRPC_PROTO_DIR /usr/share/grpc-proto)
if(NOT ROTSYNC_GRPC_PYTHON_PLUGIN OR NOT EXISTS
   ${ROTSYNC_GRPC_PROTO_DIR}/grpc/health/v1/health.proto)
  message(WARNING "grpc_python_plugin or /usr/share/grpc-proto missing "
                  "(packages protobuf-compiler-grpc, grpc-proto): service "
                  "tests are not registered")
  return()
endif()

set(_gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(_rotsync_proto ${PROJECT_SOURCE_DIR}/proto/rotsync/v1/rotsync.proto)
set(_outputs
  ${_gen}/rotsync/v1/rotsync_pb2.py
  ${_gen}/rotsync/v1/rotsync_pb2.pyi
  ${_gen}/rotsync/v1/rotsync_pb2_grpc.py
  ${_gen}/grpc/health/v1/health_pb2.py
  ${_gen}/grpc/health/v1/health_pb2_grpc.py
  ${_gen}/grpc/reflection/v1alpha/reflection_pb2.py
  ${_gen}/grpc/reflection/v1alpha/reflection_pb2_grpc.py)
set(_python_args
  --python_out=${_gen} --pyi_out=${_gen} --grpc_out=${_gen}
  --plugin=protoc-gen-grpc=${ROTSYNC_GRPC_PYTHON_PLUGIN})
add_custom_command(
  OUTPUT ${_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_gen}
  COMMAND ${ROTSYNC_PROTOC} -I ${PROJECT_SOURCE_DIR}/proto ${_python_args}
          ${_rotsync_proto}
  COMMAND ${ROTSYNC_PROTOC} -I ${ROTSYNC_GRPC_PROTO_DIR} ${_python_args}
          ${ROTSYNC_GRPC_PROTO_DIR}/grpc/health/v1/health.proto
          ${ROTSYNC_GRPC_PROTO_DIR}/grpc/reflection/v1alpha/reflection.proto
  DEPENDS ${_rotsync_proto}
          ${ROTSYNC_GRPC_PROTO_DIR}/grpc/health/v1/health.proto
          ${ROTSYNC_GRPC_PROTO_DIR}/grpc/reflection/v1alpha/reflection.proto
  COMMENT "Python stubs for the service tests"
  VERBATIM)
# Built by default (ALL) so that `cmake --build` leaves the tests runnable;
# depends on rotsyncd so building it also builds the server under test.
add_custom_target(service_test_stubs ALL DEPENDS ${_outputs})
add_dependencies(service_test_stubs rotsyncd)

# name, module, labels, timeout (s)
set(_tests
  "service_unary|test_unary.py|service|120"
  "service_targets|test_targets.py|service|120"
  "service_errors|test_errors.py|service|120"
  "service_streams|test_streams.py|service|120"
  "service_lifecycle|test_lifecycle.py|service|120"
  "service_slow_subscriber|test_slow_subscriber.py|service|120"
  "service_soak|test_soak.py|soak|900")
foreach(_t IN LISTS _tests)
  string(REPLACE "|" ";" _f "${_t}")
  list(GET _f 0 _name)
  list(GET _f 1 _module)
  list(GET _f 2 _labels)
  list(GET _f 3 _timeout)
  add_test(NAME ${_name}
    COMMAND ${ROTSYNC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/${_module} -v
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(${_name} PROPERTIES
    LABELS "${_labels}"
    TIMEOUT ${_timeout}
    ENVIRONMENT "ROTSYNCD=$<TARGET_FILE:rotsyncd>;ROTSYNC_TEST_STUBS=${_gen}")
endforeach()
