# Tests mirror the source tree: tests/math for math/, tests/cli for cli/,
# tests/reference for comparisons against independent implementations.
#
# Labels: "unit" (fast, default), "reference" (scipy oracle), "cli", "fuzz"
# (the fuzz corpora replayed, default), and "soak" (long runs, excluded from
# ./scripts/test; run with ./scripts/test --soak).
find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

find_program(ROTSYNC_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT ROTSYNC_PYTHON3)
  message(FATAL_ERROR "/usr/bin/python3 (Debian's, with python3-scipy) is "
                      "needed by the tests; run ./scripts/deps")
endif()

# The ThreadSanitizer build holds only the tests TSan can judge: those of
# the libraries without gRPC (Debian's gRPC is not instrumented, so its
# threads would be reported falsely) that run threads of their own.
if(ROTSYNC_SANITIZE STREQUAL "thread")
  add_subdirectory(server/core)
  add_subdirectory(server/runtime)
  add_subdirectory(server/limits)
  add_subdirectory(server/auth)
  return()
endif()

add_subdirectory(math)
add_subdirectory(reference)
add_subdirectory(cli)
add_subdirectory(support)
add_subdirectory(server)
add_subdirectory(wire)
add_subdirectory(client)
add_subdirectory(service)
add_subdirectory(proto)
add_subdirectory(load)
add_subdirectory(fuzz)
