#include "cli/rpc_commands.h"

#include <ostream>

#include <CLI/CLI.hpp>

#include "cli/rpc_common.h"
#include "cli/rpc_subcommands.h"

namespace rotsync::cli {

void add_rpc_commands(CLI::App& app, std::ostream& out, std::ostream& err,
                      int& exit_status) {
  using namespace rpc_internal;
  const Env env{&out, &err, &exit_status};
  add_create_room(app, env);
  add_get_room(app, env);
  add_list_rooms(app, env);
  add_delete_room(app, env);
  add_create_object(app, env);
  add_get_object(app, env);
  add_list_objects(app, env);
  add_delete_object(app, env);
  add_set_speed(app, env);
  add_set_target(app, env);
  add_watch(app, env);
  add_health(app, env);
}

}  // namespace rotsync::cli
