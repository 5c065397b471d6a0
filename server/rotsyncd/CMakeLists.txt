# rotsyncd: the server executable and the libraries its main() wires.
#
#   rotsyncd_config   flags, environment and config file -> ServerConfig
#                     (--help, --print-config; the settings table itself is
#                     rotsync::config's)
#   rotsyncd_logging  the "rotsyncd" spdlog logger, human or JSON lines
find_package(nlohmann_json 3.11 CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
# toml++ reads the config file. Its headers only: settings.cc compiles the
# parser in (TOML_HEADER_ONLY), so rotsyncd needs no libtomlplusplus.so at
# run time; the package's imported target would link that library.
find_package(tomlplusplus 3.3 CONFIG REQUIRED)
get_target_property(ROTSYNC_TOMLPLUSPLUS_INCLUDE tomlplusplus::tomlplusplus
  INTERFACE_INCLUDE_DIRECTORIES)

add_library(rotsyncd_config
  flags.cc
  settings.cc)
target_include_directories(rotsyncd_config PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_features(rotsyncd_config PUBLIC cxx_std_20)
target_include_directories(rotsyncd_config SYSTEM PRIVATE ${ROTSYNC_TOMLPLUSPLUS_INCLUDE})
target_link_libraries(rotsyncd_config
  PUBLIC rotsync::config absl::statusor
  PRIVATE nlohmann_json::nlohmann_json)
rotsync_warnings(rotsyncd_config)

add_library(rotsyncd_logging
  logging.cc)
target_include_directories(rotsyncd_logging PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_features(rotsyncd_logging PUBLIC cxx_std_20)
target_link_libraries(rotsyncd_logging PUBLIC spdlog::spdlog rotsync::config)
rotsync_warnings(rotsyncd_logging)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
  find_package(gRPC CONFIG REQUIRED)
  find_package(OpenSSL 3 REQUIRED)
  # What main wires and tests use: the token key file's reloading and the
  # TLS credentials.
  add_library(rotsyncd_security key_reloader.cc tls_files.cc tls_setup.cc)
  target_include_directories(rotsyncd_security PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
  target_link_libraries(rotsyncd_security
    PUBLIC rotsync::auth rotsync::config rotsync::metrics gRPC::grpc++ absl::statusor
    PRIVATE spdlog::spdlog OpenSSL::SSL OpenSSL::Crypto)
  rotsync_warnings(rotsyncd_security)
  add_executable(rotsyncd main.cc demo_room.cc)
  target_link_libraries(rotsyncd PRIVATE rotsyncd_config rotsyncd_logging rotsyncd_security
    rotsync::grpc_service rotsync::metrics gRPC::grpc++_reflection nlohmann_json::nlohmann_json
    absl::synchronization)
  rotsync_warnings(rotsyncd)
endif()
