# The API as a product: buf's STANDARD lint and its formatter on proto/.
set(ROTSYNC_BUF ${PROJECT_SOURCE_DIR}/node_modules/.bin/buf)
add_test(NAME buf_lint
  COMMAND ${ROTSYNC_BUF} lint
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/proto)
add_test(NAME buf_format
  COMMAND ${ROTSYNC_BUF} format --diff --exit-code
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/proto)
set_tests_properties(buf_lint buf_format PROPERTIES LABELS "api")
