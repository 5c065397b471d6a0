// The server subcommands, one adder each; add_rpc_commands (rpc_commands.cc)
// adds them to the app in the order of this list, which is the help's order.
#pragma once

#include <CLI/CLI.hpp>

#include "cli/rpc_common.h"

namespace rotsync::cli::rpc_internal {

// room_commands.cc
void add_create_room(CLI::App& app, const Env& env);
void add_get_room(CLI::App& app, const Env& env);
void add_list_rooms(CLI::App& app, const Env& env);
void add_delete_room(CLI::App& app, const Env& env);

// object_commands.cc
void add_create_object(CLI::App& app, const Env& env);
void add_get_object(CLI::App& app, const Env& env);
void add_list_objects(CLI::App& app, const Env& env);
void add_delete_object(CLI::App& app, const Env& env);
void add_set_speed(CLI::App& app, const Env& env);

// target_command.cc
void add_set_target(CLI::App& app, const Env& env);

// watch_command.cc
void add_watch(CLI::App& app, const Env& env);

// health_command.cc
void add_health(CLI::App& app, const Env& env);

}  // namespace rotsync::cli::rpc_internal
