// The object subcommands: create-object, get, list, delete, set-speed.
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli/args.h"
#include "cli/output.h"
#include "cli/rpc_common.h"
#include "cli/rpc_output.h"
#include "cli/rpc_subcommands.h"
#include "cli/run.h"
#include "cli/units.h"
#include "rotsync/client/client.h"
#include "rotsync/math/validate.h"

namespace rotsync::cli::rpc_internal {

using math::AngleUnit;

namespace {

double speed_value(const std::string& word, std::string_view field,
                   AngleUnit unit) {
  const double v = value_or_throw(
      math::check_non_negative(parse_number(word, field), field));
  return math::to_radians(v, unit);
}

}  // namespace

void add_create_object(CLI::App& app, const Env& env) {
  struct Options : RoomObject {
    Words quat;
    std::string max_speed;
    std::string max_speed_rad;
    std::string max_speed_deg;
    std::string owner;
    Words position;
    CLI::Option* speed_opt = nullptr;
    CLI::Option* speed_rad_opt = nullptr;
    CLI::Option* speed_deg_opt = nullptr;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("create-object", "Create an object in a room");
  add_notes(cmd,
            "Defaults: the identity orientation, speed 0 (the object holds "
            "still until\nset-speed), no owner, no position (needed for "
            "--look-at-point targets).\nThe speed's unit is in the option's "
            "name: --max-speed-rad or --max-speed-deg.");
  add_room_object(cmd, *o);
  add_words(cmd, "--quat", o->quat, 4, "X Y Z W", "Initial orientation");
  o->speed_rad_opt =
      cmd->add_option("--max-speed-rad", o->max_speed_rad,
                      "Maximum angular speed, radians per second")
          ->option_text("RAD_PER_S");
  o->speed_deg_opt =
      cmd->add_option("--max-speed-deg", o->max_speed_deg,
                      "Maximum angular speed, degrees per second")
          ->option_text("DEG_PER_S");
  // Without a unit in its name: refused with a pointer to the two that
  // have one (not in the help).
  o->speed_opt = cmd->add_option("--max-speed", o->max_speed)->group("");
  o->speed_rad_opt->excludes(o->speed_deg_opt);
  cmd->add_option("--owner", o->owner, "A free-form label (a player, a team)")
      ->option_text("S");
  add_words(cmd, "--position", o->position, 3, "X Y Z",
            "Position in world coordinates");
  set_body(cmd, env, [o, env] {
    client::ObjectCreate create;
    create.object_id = o->object;
    if (!o->quat.empty()) create.orientation = parse_unit_quat(o->quat, "--quat");
    if (o->speed_opt->count() > 0) {
      throw UsageError("", "--max-speed needs a unit: use --max-speed-rad or "
                           "--max-speed-deg");
    }
    if (o->speed_rad_opt->count() > 0) {
      create.max_speed_rad_per_s =
          speed_value(o->max_speed_rad, "--max-speed-rad", AngleUnit::kRadians);
    } else if (o->speed_deg_opt->count() > 0) {
      create.max_speed_rad_per_s =
          speed_value(o->max_speed_deg, "--max-speed-deg", AngleUnit::kDegrees);
    }
    create.owner = o->owner;
    if (!o->position.empty()) {
      create.position = parse_point(o->position, "--position");
    }
    const client::Object obj =
        or_fail(connect(o->common).create_object(o->room, create));
    print(env, o->common.json, json_object(obj), human_object(o->room, obj));
  });
}

void add_get_object(CLI::App& app, const Env& env) {
  auto o = std::make_shared<RoomObject>();
  CLI::App* cmd = app.add_subcommand("get", "Show an object");
  add_notes(cmd, "The state as of the room's last tick.");
  add_room_object(cmd, *o);
  set_body(cmd, env, [o, env] {
    const client::Object obj =
        or_fail(connect(o->common).get_object(o->room, o->object));
    print(env, o->common.json, json_object(obj), human_object(o->room, obj));
  });
}

void add_list_objects(CLI::App& app, const Env& env) {
  struct Options {
    Common common;
    std::string room;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("list", "List a room's objects");
  add_notes(cmd, "Objects are ordered by id; all pages are read. --json "
                 "prints {\"room_id\": ..., \"objects\": [...]}.");
  cmd->add_option("room", o->room, "The room's id")
      ->required()
      ->option_text("ROOM REQUIRED");
  add_common(cmd, o->common);
  set_body(cmd, env, [o, env] {
    const std::vector<client::Object> objects =
        or_fail(connect(o->common).list_objects(o->room));
    Json list = Json::array();
    std::string text;
    for (const client::Object& obj : objects) {
      list.push_back(json_object(obj));
      text += human_object_line(obj);
    }
    if (objects.empty()) text = "no objects in room " + o->room + "\n";
    print(env, o->common.json,
          Json{{"room_id", o->room}, {"objects", std::move(list)}}, text);
  });
}

void add_delete_object(CLI::App& app, const Env& env) {
  auto o = std::make_shared<RoomObject>();
  CLI::App* cmd = app.add_subcommand("delete", "Delete an object");
  add_notes(cmd, "The deletion appears in the room's next frame.");
  add_room_object(cmd, *o);
  set_body(cmd, env, [o, env] {
    or_fail(connect(o->common).delete_object(o->room, o->object));
    print(env, o->common.json,
          Json{{"room_id", o->room}, {"object_id", o->object}, {"deleted", true}},
          "deleted object " + o->object + " from room " + o->room + "\n");
  });
}

void add_set_speed(CLI::App& app, const Env& env) {
  struct Options : RoomObject {
    std::string speed;
    UnitFlags units;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd =
      app.add_subcommand("set-speed", "Change an object's maximum angular speed");
  add_notes(cmd, "From the next tick on. 0 holds the object still. SPEED "
                 "needs its unit:\n--degrees or --radians (per second).");
  add_room_object(cmd, *o);
  cmd->add_option("speed", o->speed,
                  "Maximum angular speed per second (a true 3D angle)")
      ->required()
      ->option_text("SPEED REQUIRED");
  add_unit_flags(cmd, o->units, "SPEED in degrees per second",
                 "SPEED in radians per second");
  set_body(cmd, env, [o, env] {
    const AngleUnit unit = required_unit(o->units, "speed");
    const double rad = speed_value(o->speed, "speed", unit);
    or_fail(connect(o->common).set_object_speed(o->room, o->object, rad));
    print(env, o->common.json,
          Json{{"room_id", o->room},
               {"object_id", o->object},
               {"max_speed_rad_per_s", json_number(rad)}},
          "max speed of " + o->object + " in room " + o->room + ": " +
              human_speed(rad) + "\n");
  });
}

}  // namespace rotsync::cli::rpc_internal
