// set-target: its eight target forms, the flags that go with them, and
// their parsing into a client::Target.
#include <array>
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <variant>

#include <CLI/CLI.hpp>

#include "cli/args.h"
#include "cli/output.h"
#include "cli/rpc_common.h"
#include "cli/rpc_output.h"
#include "cli/rpc_subcommands.h"
#include "cli/run.h"
#include "cli/units.h"
#include "rotsync/client/client.h"
#include "rotsync/math/euler.h"
#include "rotsync/math/look_at.h"
#include "rotsync/math/validate.h"

namespace rotsync::cli::rpc_internal {

using math::AngleUnit;
using math::Quat;
using math::Vec3;

namespace {

struct SetTargetOptions : RoomObject {
  Words quat, euler, axis_angle;
  Words rel_quat, rel_euler, rel_axis_angle;
  Words look_dir, look_point;
  Words up;
  std::string forward;
  UnitFlags units;
  bool snap = false;
  bool local = false;
  bool world = false;
  // The eight forms, in the order of the help; exactly one is given.
  std::array<CLI::Option*, 8> forms{};
  CLI::Option* up_opt = nullptr;
  CLI::Option* forward_opt = nullptr;
  CLI::Option* local_opt = nullptr;
  CLI::Option* world_opt = nullptr;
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
  if (!angles) refuse_unit_flags(o.units, "Euler and axis-angle targets", form);
  // Checked before anything is sent: the proto's angles carry a unit too.
  const AngleUnit unit = angles ? required_unit(o.units, form) : AngleUnit::kRadians;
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

}  // namespace

void add_set_target(CLI::App& app, const Env& env) {
  auto o = std::make_shared<SetTargetOptions>();
  CLI::App* cmd = app.add_subcommand("set-target", "Set an object's target");
  add_notes(
      cmd,
      "Give exactly one form. The object turns toward the target at its "
      "maximum speed\nfrom the room's next tick on, or is set at once with "
      "--snap.\n"
      "The forms with angles (--euler, --axis-angle, --relative-euler,\n"
      "--relative-axis-angle) need their unit: --degrees or --radians.\n"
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
  add_unit_flags(cmd, o->units, "Angles in degrees (Euler and axis-angle forms)",
                 "Angles in radians (Euler and axis-angle forms)");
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

}  // namespace rotsync::cli::rpc_internal
