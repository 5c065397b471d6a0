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
