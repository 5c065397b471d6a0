# The Python client (rotsync_client, pure Python): its stubs are generated
# here from proto/ and Debian's grpc-proto (health, reflection) into
# ${CMAKE_CURRENT_BINARY_DIR}/gen, the directory ROTSYNC_PYTHON_STUBS names
# for it; the Python service tests use the same stubs. Built by default
# (ALL) so that `cmake --build` leaves the clients and tests runnable.
find_program(ROTSYNC_PROTOC NAMES protoc REQUIRED)
find_program(ROTSYNC_GRPC_PYTHON_PLUGIN NAMES grpc_python_plugin
             PATHS /usr/bin NO_DEFAULT_PATH)
set(ROTSYNC_GRPC_PROTO_DIR /usr/share/grpc-proto)
if(NOT ROTSYNC_GRPC_PYTHON_PLUGIN OR NOT EXISTS
   ${ROTSYNC_GRPC_PROTO_DIR}/grpc/health/v1/health.proto)
  message(WARNING "grpc_python_plugin or /usr/share/grpc-proto missing "
                  "(packages protobuf-compiler-grpc, grpc-proto): no Python "
                  "stubs, and the Python clients' tests are not registered")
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
  COMMENT "Python stubs (rotsync.v1, grpc.health.v1, grpc.reflection.v1alpha)"
  VERBATIM)
add_custom_target(rotsync_python_stubs ALL DEPENDS ${_outputs})
set(ROTSYNC_PYTHON_STUBS ${_gen} CACHE INTERNAL "generated Python stubs")
