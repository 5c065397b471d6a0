#include "cli/rpc_commands.h"

#include <pthread.h>
#include <signal.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <ctime>
#include <exception>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "cli/args.h"
#include "cli/output.h"
#include "cli/run.h"
#include "rotsync/client/client.h"
#include "rotsync/math/euler.h"
#include "rotsync/math/look_at.h"
#include "rotsync/math/validate.h"

namespace rotsync::cli {
namespace {

using client::Client;
using math::AngleUnit;
using math::Quat;
using math::Vec3;
using Words = std::vector<std::string>;

constexpr const char* kDefaultServer = "127.0.0.1:50051";

constexpr std::string_view kFooter =
    "Conventions:\n"
    "  Quaternions are written x y z w (scalar last); frames are "
    "right-handed,\n"
    "  world = q * local. Angles are radians unless --degrees; speeds "
    "radians\n"
    "  per second. Euler sequences: upper case intrinsic (YXZ), lower case\n"
    "  extrinsic (xyz). Orientations from the server are single precision.\n"
    "Exit status: 0 ok; 1 the server refused (\"rotsync CMD: CODE: "
    "message\");\n"
    "  2 bad input (nothing sent); 3 the server is unreachable "
    "(UNAVAILABLE).";

// Where a command writes, and where it leaves a server error's exit status.
struct Env {
  std::ostream* out;
  std::ostream* err;
  int* exit_status;
};

// A status from the server (or from gRPC), thrown out of a command's body
// and turned into one line on stderr by the command's callback.
class ServerError : public std::exception {
 public:
  explicit ServerError(absl::Status status) : status_(std::move(status)) {}
  const absl::Status& status() const noexcept { return status_; }
  const char* what() const noexcept override { return "server error"; }

 private:
  absl::Status status_;
};

template <typename T>
T or_fail(absl::StatusOr<T> r) {
  if (!r.ok()) throw ServerError(r.status());
  return *std::move(r);
}

void or_fail(const absl::Status& s) {
  if (!s.ok()) throw ServerError(s);
}

struct Common {
  std::string server = kDefaultServer;
  bool json = false;
};

void add_common(CLI::App* cmd, Common& c) {
  cmd->add_option("--server", c.server,
                  "Server address HOST:PORT (or any gRPC target)")
      ->default_str(kDefaultServer)
      ->option_text("HOST:PORT");
  cmd->add_flag("--json", c.json, "Print JSON instead of text");
}

void add_notes(CLI::App* cmd, std::string_view notes) {
  cmd->footer(std::string(notes) + (notes.empty() ? "" : "\n\n") +
              std::string(kFooter));
}

Client connect(const Common& c) {
  if (c.server.empty()) {
    throw UsageError("--server", "must not be empty; expected HOST:PORT");
  }
  return or_fail(Client::connect(c.server));
}

// The command's body runs in its CLI11 callback; a ServerError becomes
// "rotsync <cmd>: <CODE>: <message>" and the exit status. UsageError and
// other exceptions go on to run().
void set_body(CLI::App* cmd, const Env& env, std::function<void()> body) {
  const std::string path = "rotsync " + cmd->get_name();
  cmd->callback([env, path, body = std::move(body)] {
    try {
      body();
    } catch (const ServerError& e) {
      env.out->flush();
      const absl::StatusCode code = e.status().code();
      *env.err << path << ": " << absl::StatusCodeToString(code) << ": "
               << e.status().message() << "\n";
      *env.exit_status = code == absl::StatusCode::kUnavailable
                             ? kExitUnavailable
                             : kExitFailure;
    }
  });
}

CLI::Option* add_words(CLI::App* cmd, const std::string& name, Words& words,
                       int n, const std::string& type_name,
                       const std::string& description) {
  return cmd->add_option(name, words, description)
      ->expected(n)
      ->option_text(type_name);
}

// --- values the server sends -------------------------------------------------

// The server's numbers are floats: print the shortest text that reads back
// to the same float (0.70710677), not the float's exact double expansion
// (0.7071067690849304), which claims digits the server never computed.
double wire(double v) {
  const float f = static_cast<float>(v);
  char buf[32];
  const auto end = std::to_chars(buf, buf + sizeof buf, f).ptr;
  double d = 0;
  std::from_chars(buf, end, d);
  return d;
}

Quat wire(const Quat& q) {
  return math::quat_xyzw(wire(q.x), wire(q.y), wire(q.z), wire(q.w));
}

// RFC 3339 in UTC with microseconds: "2024-05-01T12:00:00.123456Z".
std::string rfc3339(std::chrono::system_clock::time_point t) {
  using namespace std::chrono;
  const auto us = duration_cast<microseconds>(t.time_since_epoch()).count();
  std::int64_t secs = us / 1'000'000;
  std::int64_t frac = us % 1'000'000;
  if (frac < 0) {
    frac += 1'000'000;
    --secs;
  }
  const std::time_t tt = static_cast<std::time_t>(secs);
  std::tm tm{};
  gmtime_r(&tt, &tm);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[48];
  std::snprintf(out, sizeof out, "%s.%06lldZ", date,
                static_cast<long long>(frac));
  return out;
}

Json json_room(const client::Room& r) {
  return {{"room_id", r.room_id},
          {"tick_hz", json_number(r.tick_hz)},
          {"object_count", r.object_count},
          {"moving_count", r.moving_count},
          {"last_tick", r.last_tick},
          {"missed_ticks", r.missed_ticks},
          {"create_time", rfc3339(r.create_time)}};
}

std::string human_room(const client::Room& r) {
  return "room " + r.room_id + ": " + human_number(r.tick_hz) + " Hz, " +
         std::to_string(r.object_count) + " objects (" +
         std::to_string(r.moving_count) + " moving), last tick " +
         std::to_string(r.last_tick) + ", missed ticks " +
         std::to_string(r.missed_ticks) + ", created " +
         rfc3339(r.create_time) + "\n";
}

Json json_object(const client::Object& o) {
  return {{"object_id", o.object_id},
          {"orientation", json_quat(wire(o.orientation))},
          {"target", json_quat(wire(o.target))},
          {"at_target", o.at_target},
          {"max_speed_rad_per_s", json_number(o.max_speed_rad_per_s)},
          {"owner", o.owner},
          {"position", o.position ? json_vec3(*o.position) : Json(nullptr)},
          {"last_changed_tick", o.last_changed_tick}};
}

std::string human_speed(double rad_per_s) {
  return human_number(rad_per_s) + " rad/s (" +
         human_number(math::from_radians(rad_per_s, AngleUnit::kDegrees)) +
         " deg/s)";
}

std::string human_object(const std::string& room, const client::Object& o) {
  return "object " + o.object_id + " in room " + room +
         "\n  orientation (x y z w): " + human_quat(wire(o.orientation)) +
         "\n  target (x y z w): " + human_quat(wire(o.target)) +
         "\n  at target: " + (o.at_target ? "yes" : "no (turning)") +
         "\n  max speed: " + human_speed(o.max_speed_rad_per_s) +
         "\n  owner: " + (o.owner.empty() ? "(none)" : o.owner) +
         "\n  position: " + (o.position ? human_vec3(*o.position) : "(none)") +
         "\n  last changed tick: " + std::to_string(o.last_changed_tick) +
         "\n";
}

std::string human_object_line(const client::Object& o) {
  return o.object_id + " (" + human_quat(wire(o.orientation)) + ") " +
         (o.at_target ? "at target" : "turning") + ", " +
         human_speed(o.max_speed_rad_per_s) +
         (o.owner.empty() ? "" : ", owner " + o.owner) +
         (o.position ? ", position " + human_vec3(*o.position) : "") + "\n";
}

Json json_frame(const client::Frame& f) {
  Json objects = Json::array();
  for (const client::ObjectState& s : f.objects) {
    Json o = {{"id", s.object_id}, {"quat", json_quat(wire(s.orientation))}};
    if (s.euler) {
      o["euler"] = {{"sequence", s.euler->sequence},
                    {"angles", json_vec3(s.euler->angles_deg)},
                    {"gimbal_lock", s.euler->gimbal_lock},
                    {"unit", "degrees"}};
    }
    objects.push_back(std::move(o));
  }
  return {{"room_id", f.room_id},
          {"tick", f.tick},
          {"server_time", rfc3339(f.server_time)},
          {"kind", client::frame_kind_name(f.kind)},
          {"objects", std::move(objects)},
          {"removed", f.removed_object_ids}};
}

// "tick 1234 delta 3 objects: a (x y z w) b (x y z w) YXZ(90 0 0); removed: c"
std::string human_frame(const client::Frame& f) {
  std::string line = "tick " + std::to_string(f.tick) + " " +
                     client::frame_kind_name(f.kind) + " " +
                     std::to_string(f.objects.size()) + " objects";
  for (std::size_t i = 0; i < f.objects.size(); ++i) {
    const client::ObjectState& s = f.objects[i];
    line += (i == 0 ? ": " : " ") + s.object_id + " (" +
            human_quat(wire(s.orientation)) + ")";
    if (s.euler) {
      line += " " + s.euler->sequence + "(" + human_vec3(s.euler->angles_deg) +
              (s.euler->gimbal_lock ? ", gimbal lock" : "") + ")";
    }
  }
  if (!f.removed_object_ids.empty()) {
    line += "; removed:";
    for (const std::string& id : f.removed_object_ids) line += " " + id;
  }
  return line + "\n";
}

void print(const Env& env, bool json, const Json& doc, const std::string& text) {
  if (json) {
    print_json(*env.out, doc);
  } else {
    *env.out << text;
  }
  env.out->flush();
}

// --- rooms -------------------------------------------------------------------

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

// --- objects -----------------------------------------------------------------

struct RoomObject {
  Common common;
  std::string room;
  std::string object;
};

void add_room_object(CLI::App* cmd, RoomObject& o) {
  cmd->add_option("room", o.room, "The room's id")
      ->required()
      ->option_text("ROOM REQUIRED");
  cmd->add_option("object", o.object, "The object's id")
      ->required()
      ->option_text("OBJECT REQUIRED");
  add_common(cmd, o.common);
}

double speed_value(const std::string& word, std::string_view field,
                   bool degrees) {
  const double v = value_or_throw(
      math::check_non_negative(parse_number(word, field), field));
  return degrees ? math::to_radians(v, AngleUnit::kDegrees) : v;
}

void add_create_object(CLI::App& app, const Env& env) {
  struct Options : RoomObject {
    Words quat;
    std::string max_speed;
    std::string max_speed_deg;
    std::string owner;
    Words position;
    CLI::Option* speed_opt = nullptr;
    CLI::Option* speed_deg_opt = nullptr;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("create-object", "Create an object in a room");
  add_notes(cmd,
            "Defaults: the identity orientation, speed 0 (the object holds "
            "still until\nset-speed), no owner, no position (needed for "
            "--look-at-point targets).");
  add_room_object(cmd, *o);
  add_words(cmd, "--quat", o->quat, 4, "X Y Z W", "Initial orientation");
  o->speed_opt = cmd->add_option("--max-speed", o->max_speed,
                                 "Maximum angular speed, radians per second")
                     ->option_text("RAD_PER_S");
  o->speed_deg_opt =
      cmd->add_option("--max-speed-deg", o->max_speed_deg,
                      "Maximum angular speed, degrees per second")
          ->option_text("DEG_PER_S");
  o->speed_opt->excludes(o->speed_deg_opt);
  cmd->add_option("--owner", o->owner, "A free-form label (a player, a team)")
      ->option_text("S");
  add_words(cmd, "--position", o->position, 3, "X Y Z",
            "Position in world coordinates");
  set_body(cmd, env, [o, env] {
    client::ObjectCreate create;
    create.object_id = o->object;
    if (!o->quat.empty()) create.orientation = parse_unit_quat(o->quat, "--quat");
    if (o->speed_opt->count() > 0) {
      create.max_speed_rad_per_s = speed_value(o->max_speed, "--max-speed", false);
    } else if (o->speed_deg_opt->count() > 0) {
      create.max_speed_rad_per_s =
          speed_value(o->max_speed_deg, "--max-speed-deg", true);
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
    bool degrees = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd =
      app.add_subcommand("set-speed", "Change an object's maximum angular speed");
  add_notes(cmd, "From the next tick on. 0 holds the object still.");
  add_room_object(cmd, *o);
  cmd->add_option("speed", o->speed,
                  "Maximum angular speed, radians per second (a true 3D "
                  "angle)")
      ->required()
      ->option_text("SPEED REQUIRED");
  cmd->add_flag("--degrees", o->degrees, "SPEED in degrees per second");
  set_body(cmd, env, [o, env] {
    const double rad = speed_value(o->speed, "speed", o->degrees);
    or_fail(connect(o->common).set_object_speed(o->room, o->object, rad));
    print(env, o->common.json,
          Json{{"room_id", o->room},
               {"object_id", o->object},
               {"max_speed_rad_per_s", json_number(rad)}},
          "max speed of " + o->object + " in room " + o->room + ": " +
              human_speed(rad) + "\n");
  });
}

// --- set-target --------------------------------------------------------------

struct SetTargetOptions : RoomObject {
  Words quat, euler, axis_angle;
  Words rel_quat, rel_euler, rel_axis_angle;
  Words look_dir, look_point;
  Words up;
  std::string forward;
  bool degrees = false;
  bool snap = false;
  bool local = false;
  bool world = false;
  // The eight forms, in the order of the help; exactly one is given.
  std::array<CLI::Option*, 8> forms{};
  CLI::Option* up_opt = nullptr;
  CLI::Option* forward_opt = nullptr;
  CLI::Option* local_opt = nullptr;
  CLI::Option* world_opt = nullptr;
  CLI::Option* degrees_opt = nullptr;
};

enum FormIndex {
  kQuatForm,
  kEulerForm,
  kAxisAngleForm,
  kRelQuatForm,
  kRelEulerForm,
  kRelAxisAngleForm,
  kLookDirForm,
  kLookPointForm
};

client::Rotation parse_quat_rotation(const Words& w, std::string_view field) {
  return client::Rotation::quaternion(parse_unit_quat(w, field));
}

client::Rotation parse_euler_rotation(const Words& w, const std::string& field,
                                      AngleUnit unit) {
  require_count(w, field, std::array<std::string_view, 4>{"SEQ", "A", "B", "C"});
  auto seq = math::EulerSequence::parse(w[0]);
  if (!seq) throw UsageError(field, seq.error().message);
  const auto a = parse_numbers(std::span(w).subspan(1), field,
                               std::array<std::string_view, 3>{"A", "B", "C"});
  const Vec3 angles =
      value_or_throw(math::check_finite(Vec3(a[0], a[1], a[2]), field));
  return client::Rotation::euler(w[0], angles, unit);
}

client::Rotation parse_axis_angle_rotation(const Words& w,
                                           const std::string& field,
                                           AngleUnit unit) {
  const auto v = parse_numbers(
      w, field, std::array<std::string_view, 4>{"ax", "ay", "az", "angle"});
  const Vec3 axis = value_or_throw(
      math::check_direction(Vec3(v[0], v[1], v[2]), field + " axis"));
  const double angle = value_or_throw(math::check_finite(v[3], field + " angle"));
  return client::Rotation::axis_angle(axis, angle, unit);
}

math::Forward parse_forward(const std::string& word) {
  if (word.empty() || word == "+z" || word == "z" || word == "+Z" ||
      word == "Z") {
    return math::Forward::kPlusZ;
  }
  if (word == "-z" || word == "-Z") return math::Forward::kMinusZ;
  throw UsageError("--forward",
                   "'" + word + "' is not a forward axis; expected +z or -z");
}

client::Target parse_target(const SetTargetOptions& o) {
  int given = -1;
  std::string names;
  int count = 0;
  for (std::size_t i = 0; i < o.forms.size(); ++i) {
    if (o.forms[i]->count() == 0) continue;
    given = static_cast<int>(i);
    names += (count++ == 0 ? "" : " and ") + o.forms[i]->get_name();
  }
  if (count != 1) {
    throw UsageError("", "give exactly one target: --quat, --euler, "
                         "--axis-angle, --relative-quat, --relative-euler, "
                         "--relative-axis-angle, --look-at-dir or "
                         "--look-at-point" +
                             (count == 0 ? std::string() : " (got " + names + ")"));
  }
  const bool relative = given == kRelQuatForm || given == kRelEulerForm ||
                        given == kRelAxisAngleForm;
  const bool look_at = given == kLookDirForm || given == kLookPointForm;
  const bool angles = given == kEulerForm || given == kAxisAngleForm ||
                      given == kRelEulerForm || given == kRelAxisAngleForm;
  const std::string& form = o.forms[static_cast<std::size_t>(given)]->get_name();
  if (!relative && (o.local || o.world)) {
    throw UsageError(o.local ? "--local" : "--world",
                     "applies to --relative-* targets only, not " + form);
  }
  if (o.local && o.world) {
    throw UsageError("--local", "give --local or --world, not both");
  }
  if (!look_at && (o.up_opt->count() > 0 || o.forward_opt->count() > 0)) {
    throw UsageError(o.up_opt->count() > 0 ? "--up" : "--forward",
                     "applies to --look-at-dir and --look-at-point only, not " +
                         form);
  }
  if (!angles && o.degrees) {
    throw UsageError("--degrees",
                     "applies to Euler and axis-angle targets only, not " + form);
  }
  const AngleUnit unit = o.degrees ? AngleUnit::kDegrees : AngleUnit::kRadians;
  const client::RelativeFrame frame =
      o.local ? client::RelativeFrame::kLocal : client::RelativeFrame::kWorld;
  const Vec3 up = o.up.empty() ? Vec3(0, 1, 0) : parse_direction(o.up, "--up");
  const math::Forward forward = parse_forward(o.forward);

  switch (given) {
    case kQuatForm:
      return client::Target::rotation(parse_quat_rotation(o.quat, "--quat"));
    case kEulerForm:
      return client::Target::rotation(
          parse_euler_rotation(o.euler, "--euler", unit));
    case kAxisAngleForm:
      return client::Target::rotation(
          parse_axis_angle_rotation(o.axis_angle, "--axis-angle", unit));
    case kRelQuatForm:
      return client::Target::relative(
          parse_quat_rotation(o.rel_quat, "--relative-quat"), frame);
    case kRelEulerForm:
      return client::Target::relative(
          parse_euler_rotation(o.rel_euler, "--relative-euler", unit), frame);
    case kRelAxisAngleForm:
      return client::Target::relative(
          parse_axis_angle_rotation(o.rel_axis_angle, "--relative-axis-angle",
                                    unit),
          frame);
    case kLookDirForm:
      return client::Target::look_at_direction(
          parse_direction(o.look_dir, "--look-at-dir"), up, forward);
    default:
      return client::Target::look_at_point(
          parse_point(o.look_point, "--look-at-point"), up, forward);
  }
}

void add_set_target(CLI::App& app, const Env& env) {
  auto o = std::make_shared<SetTargetOptions>();
  CLI::App* cmd = app.add_subcommand("set-target", "Set an object's target");
  add_notes(
      cmd,
      "Give exactly one form. The object turns toward the target at its "
      "maximum speed\nfrom the room's next tick on, or is set at once with "
      "--snap.\n"
      "Relative forms rotate the current target: about world axes (--world, "
      "the\ndefault: rotation * target) or the object's own axes (--local: "
      "target * rotation).\n"
      "Look-at turns the object's forward axis (--forward +z, the default, "
      "or -z)\ntoward the direction or point, and its +Y toward --up "
      "(default 0 1 0).\n--look-at-point needs an object created with "
      "--position.\n"
      "Prints the target as a quaternion (for relative forms: the rotation).");
  add_room_object(cmd, *o);
  o->forms[kQuatForm] =
      add_words(cmd, "--quat", o->quat, 4, "X Y Z W", "Target: a quaternion");
  o->forms[kEulerForm] = add_words(cmd, "--euler", o->euler, 4, "SEQ A B C",
                                   "Target: Euler angles in sequence SEQ");
  o->forms[kAxisAngleForm] =
      add_words(cmd, "--axis-angle", o->axis_angle, 4, "AX AY AZ ANGLE",
                "Target: ANGLE about the axis");
  o->forms[kRelQuatForm] =
      add_words(cmd, "--relative-quat", o->rel_quat, 4, "X Y Z W",
                "Rotate the current target by a quaternion");
  o->forms[kRelEulerForm] =
      add_words(cmd, "--relative-euler", o->rel_euler, 4, "SEQ A B C",
                "Rotate the current target by Euler angles");
  o->forms[kRelAxisAngleForm] =
      add_words(cmd, "--relative-axis-angle", o->rel_axis_angle, 4,
                "AX AY AZ ANGLE", "Rotate the current target about an axis");
  o->forms[kLookDirForm] = add_words(cmd, "--look-at-dir", o->look_dir, 3,
                                     "X Y Z", "Target: look along a direction");
  o->forms[kLookPointForm] =
      add_words(cmd, "--look-at-point", o->look_point, 3, "X Y Z",
                "Target: look at a point from the object's position");
  o->up_opt = add_words(cmd, "--up", o->up, 3, "X Y Z",
                        "Look-at: the desired up direction (default 0 1 0)");
  o->forward_opt = cmd->add_option("--forward", o->forward,
                                   "Look-at: the object's forward axis, +z "
                                   "(default) or -z")
                       ->option_text("+z|-z");
  o->degrees_opt =
      cmd->add_flag("--degrees", o->degrees, "Angles in degrees (default radians)");
  cmd->add_flag("--snap", o->snap, "Set the orientation at once instead of turning");
  o->local_opt = cmd->add_flag("--local", o->local,
                               "Relative forms: about the object's own axes");
  o->world_opt = cmd->add_flag("--world", o->world,
                               "Relative forms: about world axes (the default)");
  set_body(cmd, env, [o, env] {
    const client::Target target = parse_target(*o).snap(o->snap);
    const Quat q =
        or_fail(connect(o->common).set_target(o->room, o->object, target));
    const bool relative =
        std::holds_alternative<client::Target::Relative>(target.form());
    print(env, o->common.json,
          Json{{"room_id", o->room},
               {"object_id", o->object},
               {"resolved", json_quat(wire(q))},
               {"relative", relative},
               {"snap", o->snap}},
          std::string(relative ? "rotation" : "target") + " (x y z w): " +
              human_quat(wire(q)) +
              (relative ? " (applied to the current target at the next tick)"
                        : "") +
              "\n");
  });
}

// --- watch -------------------------------------------------------------------

// Stops a watch on SIGINT, SIGTERM or after --duration. The signals are
// blocked in every thread (the constructor runs before gRPC starts its
// threads, which inherit the mask) and taken by one thread with
// sigtimedwait, which then cancels the subscription: no signal handler, and
// nothing async-signal-unsafe runs in one.
class WatchStopper {
 public:
  WatchStopper() {
    sigemptyset(&signals_);
    sigaddset(&signals_, SIGINT);
    sigaddset(&signals_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals_, nullptr);
  }
  WatchStopper(const WatchStopper&) = delete;
  WatchStopper& operator=(const WatchStopper&) = delete;

  ~WatchStopper() { finish(); }

  // Ends the waiting thread and joins it; stop() is not called after this
  // returns.
  void finish() {
    if (!thread_.joinable()) return;
    if (!fired_.exchange(true)) {
      // The watch ended first: wake the waiting thread with a signal
      // directed at it alone (it is blocked there, so sigtimedwait takes it).
      pthread_kill(thread_.native_handle(), SIGTERM);
    }
    thread_.join();
  }

  // Calls stop() (once) on a signal, or after `duration` if set.
  void start(std::optional<std::chrono::duration<double>> duration,
             std::function<void()> stop) {
    thread_ = std::thread([this, duration, stop = std::move(stop)] {
      timespec ts{};
      if (duration) {
        const auto ns =
            std::chrono::duration_cast<std::chrono::nanoseconds>(*duration);
        ts.tv_sec = static_cast<std::time_t>(ns.count() / 1'000'000'000);
        ts.tv_nsec = static_cast<long>(ns.count() % 1'000'000'000);
      }
      for (;;) {
        const int r = duration ? sigtimedwait(&signals_, nullptr, &ts)
                               : sigwaitinfo(&signals_, nullptr);
        if (r >= 0 || errno == EAGAIN) break;  // a signal, or the duration
        // EINTR: interrupted by some other signal; wait again. (With a
        // duration this restarts the wait; other signals are not expected.)
      }
      if (!fired_.exchange(true)) {
        stopped_ = true;
        stop();
      }
    });
  }

  // True when a signal or the duration (not the stream) ended the watch.
  bool stopped() const noexcept { return stopped_.load(); }

 private:
  sigset_t signals_{};
  std::thread thread_;
  std::atomic<bool> fired_{false};
  std::atomic<bool> stopped_{false};
};

void add_watch(CLI::App& app, const Env& env) {
  struct Options {
    Common common;
    std::string room;
    Words objects;
    std::string euler;
    std::string count;
    std::string duration;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("watch", "Print a room's frames as they come");
  add_notes(cmd,
            "One line per frame: first a snapshot of every (requested) "
            "object, then a delta\nper tick with the objects that turned, "
            "or a coalesced frame after falling behind:\n"
            "  tick 1234 delta 2 objects: a (x y z w) b (x y z w); removed: c\n"
            "--json prints one JSON document per frame: {\"room_id\", "
            "\"tick\", \"server_time\"\n(RFC 3339), \"kind\" (snapshot, "
            "delta, coalesced), \"objects\": [{\"id\", \"quat\":\n{x, y, z, "
            "w}, \"euler\" (with --euler: {sequence, angles, gimbal_lock, "
            "unit})}],\n\"removed\": [ids]}.\n"
            "Ends after --count frames, after --duration seconds, on SIGINT "
            "or SIGTERM\n(exit status 0), or when the server ends the stream "
            "(deleted room: NOT_FOUND).");
  cmd->add_option("room", o->room, "The room's id")
      ->required()
      ->option_text("ROOM REQUIRED");
  cmd->add_option("--objects", o->objects,
                  "Only these objects (comma-separated ids); default all, "
                  "including later ones")
      ->delimiter(',')
      ->option_text("A,B,...");
  cmd->add_option("--euler", o->euler,
                  "Also print Euler angles (degrees) in this sequence, e.g. "
                  "YXZ")
      ->option_text("SEQ");
  cmd->add_option("--count", o->count, "Stop after N frames")->option_text("N");
  cmd->add_option("--duration", o->duration, "Stop after S seconds")
      ->option_text("S");
  add_common(cmd, o->common);
  set_body(cmd, env, [o, env] {
    std::uint64_t count = 0;  // 0: no limit
    if (!o->count.empty()) {
      count = parse_count(o->count, "--count", UINT64_MAX);
      if (count == 0) throw UsageError("--count", "must be at least 1, got '0'");
    }
    std::optional<std::chrono::duration<double>> duration;
    if (!o->duration.empty()) {
      const double s = parse_number(o->duration, "--duration");
      if (!(std::isfinite(s) && s > 0 && s < 1e9)) {
        throw UsageError("--duration",
                         "must be a number of seconds above 0 and below 1e9, "
                         "got '" + o->duration + "'");
      }
      duration = std::chrono::duration<double>(s);
    }
    if (!o->euler.empty()) {
      auto seq = math::EulerSequence::parse(o->euler);
      if (!seq) throw UsageError("--euler", seq.error().message);
    }
    for (const std::string& id : o->objects) {
      if (id.empty()) throw UsageError("--objects", "an empty object id");
    }

    WatchStopper stopper;  // before any gRPC thread exists
    const Client c = connect(o->common);
    client::Subscription sub =
        c.subscribe(o->room, {.object_ids = o->objects, .euler_sequence = o->euler});
    stopper.start(duration, [&sub] { sub.cancel(); });
    // However the loop ends, the stopper must be done with `sub` before
    // `sub` goes away.
    struct Disarm {
      WatchStopper& stopper;
      ~Disarm() { stopper.finish(); }
    } disarm{stopper};
    std::uint64_t seen = 0;
    while (std::optional<client::Frame> frame = sub.next()) {
      print(env, o->common.json, json_frame(*frame), human_frame(*frame));
      if (count != 0 && ++seen >= count) return;  // sub cancels as it goes
    }
    stopper.finish();
    if (stopper.stopped()) return;
    or_fail(sub.status());
  });
}

}  // namespace

void add_rpc_commands(CLI::App& app, std::ostream& out, std::ostream& err,
                      int& exit_status) {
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
}

}  // namespace rotsync::cli
