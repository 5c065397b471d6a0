# The rotsync binary, driven as a user would (Python stdlib unittest; numpy
# and scipy as independent oracles).
add_test(NAME cli_math
  COMMAND ${ROTSYNC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/cli_math_test.py
          $<TARGET_FILE:rotsync>)
set_tests_properties(cli_math PROPERTIES LABELS "cli" TIMEOUT 120)
