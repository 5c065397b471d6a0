// Authorization: what a Principal may do. Pure functions over the
// principal and the request's names; no state, no I/O.
//
// Roles (role x action):
//   action                                  backend  player  spectator
//   GetRoom, GetObject, ListObjects,           yes     yes      yes
//   Subscribe
//   Sync, SetTargets (SetTarget,               yes     yes      no
//   BatchSetTargets, PushTargets)
//   CreateRoom, DeleteRoom, ListRooms,         yes     no       no
//   CreateObject, DeleteObject, SetObjectSpeed
// On top of the role, a player or spectator reaches only the rooms of its
// token (authorize_room) and a player steers only the objects it owns
// (authorize_target). ListRooms is backend-only because its answer would
// name rooms outside a token's scope.
//
// Every denial is PERMISSION_DENIED with a message naming the principal
// (Principal::describe()) and the room or object, never the token:
//   "player 'alice' may not call CreateRoom: backends only"
//   "spectator 'bob' may not call SetTarget: it is read-only (Subscribe,
//    GetRoom, GetObject, ListObjects)"
//   "player 'alice' may not use room 'r2': not in its token's rooms"
//   "player 'alice' may not set the target of object 'x' in room 'r': it is
//    owned by neither 'alice' nor one of the token's owner labels"
// Room and object ids are quoted with quote() (text.h), up to 128 bytes.
//
// Thread-safety: pure functions.
#pragma once

#include <string_view>

#include <absl/status/status.h>

#include "server/auth/principal.h"

namespace rotsync::auth {

enum class Action {
  kCreateRoom,
  kGetRoom,
  kListRooms,
  kDeleteRoom,
  kCreateObject,
  kGetObject,
  kListObjects,
  kDeleteObject,
  kSetObjectSpeed,
  kSetTargets,  // SetTarget, BatchSetTargets, PushTargets
  kSubscribe,
  kSync,
};

// Whether the principal's role allows `action` (the table above). `method`
// is the RPC's name, for the message only ("SetTarget", "PushTargets").
absl::Status authorize_action(const Principal& p, Action action, std::string_view method);

// Whether the principal may use room `room_id` (Principal::in_scope).
absl::Status authorize_room(const Principal& p, std::string_view room_id);

// Whether the principal may set the target of object `object_id` in room
// `room_id`, whose owner label is `owner` (empty: no owner): first
// authorize_room, then a backend always, a player when p.owns(owner), a
// spectator never. The message does not reveal the object's owner label.
absl::Status authorize_target(const Principal& p, std::string_view room_id,
                              std::string_view object_id, std::string_view owner);

}  // namespace rotsync::auth
