# Sanitizer builds of the whole tree, chosen with ROTSYNC_SANITIZE:
#
#   address  AddressSanitizer + UndefinedBehaviorSanitizer (gcc or clang),
#            every UB finding fatal (-fno-sanitize-recover=all); build-asan
#   thread   ThreadSanitizer; build-tsan (scripts/test builds only the
#            tests it can judge: see tests/CMakeLists.txt)
#   fuzzer   libFuzzer with ASan + UBSan (clang only): the code is
#            instrumented for coverage and tests/fuzz builds real fuzzers;
#            build-fuzz, made by scripts/fuzz
#
# Each is meant to be built with -DCMAKE_BUILD_TYPE=Debug: assertions stay
# on, and Debug's flags are replaced by -O1 -g1 (fast enough to run every
# test, with line numbers in reports).
#
# The sanitizers' run-time options (ASAN_OPTIONS and the others) and the
# suppressions of third-party reports are compiled into every program
# (cmake/sanitizers/defaults.cc), so that ctest, the discovery of gtest
# cases at build time, and the rotsyncd processes that the Python tests
# start all run with them, whatever their environment. The environment can
# still add to them.
set(ROTSYNC_SANITIZE "" CACHE STRING "Sanitizer build: '', address, thread or fuzzer")
set_property(CACHE ROTSYNC_SANITIZE PROPERTY STRINGS "" address thread fuzzer)
set(ROTSYNC_FUZZ OFF)

if(ROTSYNC_SANITIZE STREQUAL "")
  return()
endif()

set(_san_common -fno-omit-frame-pointer -fno-sanitize-recover=all)
if(ROTSYNC_SANITIZE STREQUAL "address")
  set(_san -fsanitize=address,undefined)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # Clang's "undefined" includes it; GCC's does not.
    list(APPEND _san -fsanitize=float-cast-overflow)
  endif()
  add_compile_options(${_san} ${_san_common})
  add_link_options(${_san})
elseif(ROTSYNC_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread ${_san_common})
  add_link_options(-fsanitize=thread)
  # TurnSet's stepping loop is cloned for AVX2 and chosen by an ifunc
  # resolver (math/src/turn_set.cc), which runs before TSan's run-time is up
  # and crashes in its instrumentation: the baseline loop only.
  add_compile_definitions(ROTSYNC_NO_STEP_CLONES)
elseif(ROTSYNC_SANITIZE STREQUAL "fuzzer")
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ROTSYNC_SANITIZE=fuzzer needs clang (libFuzzer): "
                        "-DCMAKE_CXX_COMPILER=clang++-14 (scripts/fuzz does this)")
  endif()
  # Coverage instrumentation everywhere; the fuzzers themselves link
  # libFuzzer's main (tests/fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined ${_san_common})
  add_link_options(-fsanitize=address,undefined)
  set(ROTSYNC_FUZZ ON)
else()
  message(FATAL_ERROR "ROTSYNC_SANITIZE must be '', address, thread or fuzzer, "
                      "not '${ROTSYNC_SANITIZE}'")
endif()

set(CMAKE_CXX_FLAGS_DEBUG "-O1 -g1" CACHE STRING "Flags of sanitizer builds" FORCE)

# Linked into every target made after this point (the whole tree): the
# run-time options and suppressions.
add_library(rotsync_sanitizer_defaults OBJECT ${CMAKE_CURRENT_LIST_DIR}/sanitizers/defaults.cc)
target_compile_definitions(rotsync_sanitizer_defaults PRIVATE
  ROTSYNC_SANITIZE_${ROTSYNC_SANITIZE}=1)
link_libraries(rotsync_sanitizer_defaults)
message(STATUS "rotsync: sanitizer build (${ROTSYNC_SANITIZE})")
