# Comparisons of rotsync::math against an independent implementation:
# scipy.spatial.transform.Rotation (Debian's python3-scipy), through
# math_oracle, a line-protocol wrapper of the library (see its header).

# Test helper, not a user-facing program: it stays out of build/bin.
add_executable(math_oracle math_oracle.cc)
target_link_libraries(math_oracle PRIVATE rotsync::math)
set_target_properties(math_oracle PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
rotsync_warnings(math_oracle)

add_test(NAME scipy_reference
  COMMAND ${ROTSYNC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/scipy_reference_test.py
          --oracle $<TARGET_FILE:math_oracle>)
set_tests_properties(scipy_reference PROPERTIES
  LABELS "reference"
  TIMEOUT 300)
