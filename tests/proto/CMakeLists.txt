# The API as a product: buf's STANDARD lint and its formatter on proto/.
set(ROTSYNC_BUF ${PROJECT_SOURCE_DIR}/node_modules/.bin/buf)
add_test(NAME buf_lint
  COMMAND ${ROTSYNC_BUF} lint
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/proto)
add_test(NAME buf_format
  COMMAND ${ROTSYNC_BUF} format --diff --exit-code
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/proto)
set_tests_properties(buf_lint buf_format PROPERTIES LABELS "api")

# docs/api.md, generated from the proto's comments, must be current: after
# changing the proto, run scripts/gen-api-docs and commit the page.
add_test(NAME api_docs_current
  COMMAND ${ROTSYNC_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/gen-api-docs --check
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(api_docs_current PROPERTIES LABELS "api")

# The generator itself, on testdata/docs_test.proto.
add_test(NAME gen_api_docs
  COMMAND ${ROTSYNC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/gen_api_docs_test.py
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(gen_api_docs PROPERTIES LABELS "unit")

# The compatibility promise: proto/ against the last release's proto
# (proto/released/), and a check that the check catches a breaking change.
add_test(NAME buf_breaking
  COMMAND ${ROTSYNC_BUF} breaking --against released/v1.0.0
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/proto)
add_test(NAME buf_breaking_catches
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/buf_breaking_catches_test.sh ${ROTSYNC_BUF}
          ${PROJECT_SOURCE_DIR}/proto)
set_tests_properties(buf_breaking buf_breaking_catches PROPERTIES LABELS "api")
