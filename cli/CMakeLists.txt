# build/bin/rotsync: the command-line tool.
#
#   rotsync_cli_common  running a CLI11 app (exit statuses, one-line errors),
#                       parsing numbers and printing math types (text, JSON),
#                       angle units (units.h); shared by every group of
#                       subcommands.
#   rotsync_cli_math    the `rotsync math ...` subcommands (no server needed):
#                       math_commands.cc adds them, math_common.* holds what
#                       they share, math_<subcommands>.cc one group each.
#   rotsync_cli_rpc     the subcommands that talk to a server (create-room,
#                       set-target, watch...), through rotsync::client:
#                       rpc_commands.cc adds them, rpc_common.* and
#                       rpc_output.* hold what they share, room_commands.cc,
#                       object_commands.cc, target_command.cc,
#                       watch_command.cc and health_command.cc define them.
#   rotsync_cli_token   the `rotsync token keygen|mint|inspect` subcommands,
#                       through rotsync::auth's signer (server/auth: the CLI
#                       is an executable and may use it; rotsync::client
#                       may not).
#   rotsync             main() only: wires the groups into one CLI11 app.
find_package(CLI11 CONFIG REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(nlohmann_json 3.11 CONFIG REQUIRED)

add_library(rotsync_cli_common
  args.cc
  output.cc
  run.cc
  units.cc)
target_include_directories(rotsync_cli_common PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/..>)
target_compile_features(rotsync_cli_common PUBLIC cxx_std_20)
target_link_libraries(rotsync_cli_common PUBLIC
  rotsync::math CLI11::CLI11 nlohmann_json::nlohmann_json)
rotsync_warnings(rotsync_cli_common)

add_library(rotsync_cli_math
  math_commands.cc
  math_common.cc
  math_convert_explain.cc
  math_angle_slerp_compose.cc
  math_between_look_at.cc
  math_towards_rotate.cc)
target_link_libraries(rotsync_cli_math PUBLIC rotsync_cli_common)
rotsync_warnings(rotsync_cli_math)

add_library(rotsync_cli_rpc
  rpc_commands.cc
  rpc_common.cc
  rpc_output.cc
  room_commands.cc
  object_commands.cc
  target_command.cc
  watch_command.cc
  health_command.cc)
target_link_libraries(rotsync_cli_rpc PUBLIC rotsync_cli_common
  PRIVATE rotsync::client gRPC::grpc)
rotsync_warnings(rotsync_cli_rpc)

add_library(rotsync_cli_token token_commands.cc)
target_link_libraries(rotsync_cli_token PUBLIC rotsync_cli_common
  PRIVATE rotsync::auth)
rotsync_warnings(rotsync_cli_token)

add_executable(rotsync main.cc)
target_link_libraries(rotsync PRIVATE rotsync_cli_math rotsync_cli_rpc
  rotsync_cli_token absl::synchronization)
rotsync_warnings(rotsync)
