# The rotsync binary, driven as a user would (Python stdlib unittest; numpy
# and scipy as independent oracles).
add_test(NAME cli_math
  COMMAND ${ROTSYNC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/cli_math_test.py
          $<TARGET_FILE:rotsync>)
set_tests_properties(cli_math PROPERTIES LABELS "cli" TIMEOUT 120)

# The server subcommands (create-room, set-target, watch...) against a real
# rotsyncd, which the test starts itself; registered once the tree has one.
if(TARGET rotsyncd)
  add_test(NAME cli_rpc
    COMMAND ${ROTSYNC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/cli_rpc_test.py
            $<TARGET_FILE:rotsync> $<TARGET_FILE:rotsyncd>)
  set_tests_properties(cli_rpc PROPERTIES LABELS "cli" TIMEOUT 300)

  # `rotsync token keygen|mint|inspect`, and the credential options of the
  # server subcommands, against rotsyncds with the keys the CLI made, TLS
  # and mTLS (certificates from the openssl tool).
  add_test(NAME cli_token
    COMMAND ${ROTSYNC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/cli_token_test.py
            $<TARGET_FILE:rotsync> $<TARGET_FILE:rotsyncd>)
  set_tests_properties(cli_token PROPERTIES LABELS "cli" TIMEOUT 300)
endif()
