// The room subcommands: create-room, get-room, list-rooms, delete-room.
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli/args.h"
#include "cli/output.h"
#include "cli/rpc_common.h"
#include "cli/rpc_output.h"
#include "cli/rpc_subcommands.h"
#include "cli/run.h"
#include "rotsync/client/client.h"
#include "rotsync/math/validate.h"

namespace rotsync::cli::rpc_internal {

using client::Client;

void add_create_room(CLI::App& app, const Env& env) {
  struct Options {
    Common common;
    std::string room;
    std::string tick_hz;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("create-room", "Create a room");
  add_notes(cmd, "The tick rate is 1 to 240 Hz; without --tick-hz the "
                 "server's default.");
  cmd->add_option("id", o->room, "The room's id")->required()->option_text(
      "ID REQUIRED");
  cmd->add_option("--tick-hz", o->tick_hz, "Ticks per second (hertz)")
      ->option_text("HZ");
  add_common(cmd, o->common);
  set_body(cmd, env, [o, env] {
    double hz = 0;
    if (!o->tick_hz.empty()) {
      hz = value_or_throw(math::check_finite(
          parse_number(o->tick_hz, "--tick-hz"), "--tick-hz"));
    }
    const Client c = connect(o->common);
    const client::Room r = or_fail(c.create_room(o->room, hz));
    print(env, o->common.json, json_room(r), human_room(r));
  });
}

void add_get_room(CLI::App& app, const Env& env) {
  struct Options {
    Common common;
    std::string room;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("get-room", "Show a room");
  add_notes(cmd, "");
  cmd->add_option("id", o->room, "The room's id")->required()->option_text(
      "ID REQUIRED");
  add_common(cmd, o->common);
  set_body(cmd, env, [o, env] {
    const client::Room r = or_fail(connect(o->common).get_room(o->room));
    print(env, o->common.json, json_room(r), human_room(r));
  });
}

void add_list_rooms(CLI::App& app, const Env& env) {
  auto o = std::make_shared<Common>();
  CLI::App* cmd = app.add_subcommand("list-rooms", "List every room");
  add_notes(cmd, "Rooms are ordered by id; all pages are read. --json "
                 "prints {\"rooms\": [...]}.");
  add_common(cmd, *o);
  set_body(cmd, env, [o, env] {
    const std::vector<client::Room> rooms = or_fail(connect(*o).list_rooms());
    Json list = Json::array();
    std::string text;
    for (const client::Room& r : rooms) {
      list.push_back(json_room(r));
      text += human_room(r);
    }
    if (rooms.empty()) text = "no rooms\n";
    print(env, o->json, Json{{"rooms", std::move(list)}}, text);
  });
}

void add_delete_room(CLI::App& app, const Env& env) {
  struct Options {
    Common common;
    std::string room;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd =
      app.add_subcommand("delete-room", "Delete a room and its objects");
  add_notes(cmd, "Its subscriptions (watch) end with NOT_FOUND.");
  cmd->add_option("id", o->room, "The room's id")->required()->option_text(
      "ID REQUIRED");
  add_common(cmd, o->common);
  set_body(cmd, env, [o, env] {
    or_fail(connect(o->common).delete_room(o->room));
    print(env, o->common.json, Json{{"room_id", o->room}, {"deleted", true}},
          "deleted room " + o->room + "\n");
  });
}

}  // namespace rotsync::cli::rpc_internal
