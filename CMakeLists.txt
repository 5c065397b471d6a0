cmake_minimum_required(VERSION 3.25)
project(rotsync
  VERSION 0.1.0
  DESCRIPTION "Network rotation-interpolation service for multiplayer games"
  LANGUAGES CXX)

if(PROJECT_SOURCE_DIR STREQUAL PROJECT_BINARY_DIR)
  message(FATAL_ERROR "In-source builds are not supported: use ./scripts/build "
                      "or cmake -S . -B build.")
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

option(ROTSYNC_BUILD_TESTS "Build the tests" ON)
option(ROTSYNC_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(ROTSYNC_WERROR "Treat warnings as errors" OFF)
# Unity builds: each target's sources compiled four at a time, as one
# translation unit, so that the heavy headers (gRPC, protobuf, CLI11,
# GoogleTest) are parsed, and their inline code generated, once per four
# files instead of once per file: a clean build takes about half the CPU
# time. Turn it off while editing one file at a time.
option(ROTSYNC_UNITY_BUILD "Compile each target's sources in batches of four" ON)
if(ROTSYNC_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 4)
endif()

include(cmake/RotsyncWarnings.cmake)
# ROTSYNC_SANITIZE=address|thread|fuzzer: the sanitizer builds (before any
# target, so that the whole tree is instrumented).
include(cmake/RotsyncSanitizers.cmake)

find_package(glm CONFIG REQUIRED)
find_package(absl CONFIG REQUIRED)

# Layers, lowest first; each may use only those above it in this list.
add_subdirectory(math)    # orientation math: GLM only
add_subdirectory(proto)   # rotsync.v1 messages and gRPC stubs
add_subdirectory(wire)    # hand-written wire format: protobuf fields, COMPACT frames
add_subdirectory(server)  # config, core (no gRPC), runtime, codec, metrics, grpc, rotsyncd
add_subdirectory(client)  # the C++ client library: proto + math, not the server
add_subdirectory(cli)     # build/bin/rotsync
add_subdirectory(load)     # build/bin/rotsync-load

if(ROTSYNC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ROTSYNC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
