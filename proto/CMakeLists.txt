# rotsync_proto: C++ messages and gRPC stubs generated from rotsync/v1/*.proto.
# This file sits in the proto root so that descriptor names are
# rotsync/v1/rotsync.proto, the paths buf, reflection and other languages see.
find_package(gRPC CONFIG REQUIRED)  # brings FindProtobuf's protobuf_generate

set(ROTSYNC_PROTOS ${CMAKE_CURRENT_SOURCE_DIR}/rotsync/v1/rotsync.proto)

add_library(rotsync_proto ${ROTSYNC_PROTOS})
add_library(rotsync::proto ALIAS rotsync_proto)
target_link_libraries(rotsync_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_include_directories(rotsync_proto PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>)
target_compile_features(rotsync_proto PUBLIC cxx_std_20)
protobuf_generate(TARGET rotsync_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET rotsync_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=\$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})

# grpc.health.v1 (Debian's grpc-proto), for clients that ask a server's
# health (the C++ client's Client::health(), `rotsync health`). Generated
# here, from /usr/share/grpc-proto, because libgrpc++ does not export C++
# messages for it.
set(ROTSYNC_GRPC_PROTO_DIR /usr/share/grpc-proto)
set(ROTSYNC_HEALTH_PROTO ${ROTSYNC_GRPC_PROTO_DIR}/grpc/health/v1/health.proto)
if(NOT EXISTS ${ROTSYNC_HEALTH_PROTO})
  message(FATAL_ERROR "${ROTSYNC_HEALTH_PROTO} missing: apt-get install grpc-proto "
                      "(./scripts/deps)")
endif()
# protoc is run directly: protobuf_generate (CMake 3.25) misplaces the
# outputs of a .proto outside the source tree.
set(_health ${CMAKE_CURRENT_BINARY_DIR}/grpc/health/v1/health)
add_custom_command(
  OUTPUT ${_health}.pb.h ${_health}.pb.cc ${_health}.grpc.pb.h ${_health}.grpc.pb.cc
  COMMAND protobuf::protoc -I ${ROTSYNC_GRPC_PROTO_DIR}
          --cpp_out=${CMAKE_CURRENT_BINARY_DIR} --grpc_out=${CMAKE_CURRENT_BINARY_DIR}
          --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
          ${ROTSYNC_HEALTH_PROTO}
  DEPENDS ${ROTSYNC_HEALTH_PROTO}
  COMMENT "C++ stubs for grpc.health.v1"
  VERBATIM)
add_library(rotsync_health_proto ${_health}.pb.cc ${_health}.grpc.pb.cc)
add_library(rotsync::health_proto ALIAS rotsync_health_proto)
target_link_libraries(rotsync_health_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_include_directories(rotsync_health_proto PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>)
target_compile_features(rotsync_health_proto PUBLIC cxx_std_20)
