// Printing what the server sends (rooms, objects, watch frames) as human
// text and as JSON, for the server subcommands.
#pragma once

#include <string>

#include "cli/output.h"
#include "rotsync/client/client.h"
#include "rotsync/math/types.h"

namespace rotsync::cli::rpc_internal {

// q as the server computed it: each component is a float, printed as the
// shortest text that reads back to that float (see rpc_output.cc).
math::Quat wire(const math::Quat& q);

// Times print as RFC 3339 in UTC with microseconds.
Json json_room(const client::Room& r);
std::string human_room(const client::Room& r);

Json json_object(const client::Object& o);
// The speed in both units: "S rad/s (D deg/s)".
std::string human_speed(double rad_per_s);
// The object on several lines, as `get` and `create-object` print it.
std::string human_object(const std::string& room, const client::Object& o);
// The object on one line, as `list` prints it.
std::string human_object_line(const client::Object& o);

Json json_frame(const client::Frame& f);
// "tick 1234 delta 3 objects: a (x y z w) b (x y z w) YXZ(90 0 0); removed: c"
std::string human_frame(const client::Frame& f);

}  // namespace rotsync::cli::rpc_internal
