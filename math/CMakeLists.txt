# rotsync::math — orientation math. Depends on GLM and nothing else, so that
# the server, the client library and the CLI can all use it.
add_library(rotsync_math
  src/euler.cc
  src/explain.cc
  src/look_at.cc
  src/matrix.cc
  src/quaternion.cc
  src/rotate_towards.cc
  src/turn_set.cc
  src/validate.cc)
add_library(rotsync::math ALIAS rotsync_math)
target_include_directories(rotsync_math PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(rotsync_math PUBLIC cxx_std_20)
target_link_libraries(rotsync_math PUBLIC glm::glm)
rotsync_warnings(rotsync_math)
