# rotsync::config — rotsyncd's settings: ServerConfig, the settings table
# (names, help, bounds, text forms) and validation. No flags, environment
# or files here: main() (server/rotsyncd) reads those.
add_library(rotsync_config
  host_port.cc
  server_config.cc
  settings_table.cc
  value_text.cc)
add_library(rotsync::config ALIAS rotsync_config)
target_include_directories(rotsync_config PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_features(rotsync_config PUBLIC cxx_std_20)
target_link_libraries(rotsync_config PUBLIC absl::status)
rotsync_warnings(rotsync_config)
