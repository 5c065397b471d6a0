#include "server/auth/policy.h"

#include <string>

#include "server/auth/text.h"

namespace rotsync::auth {
namespace {

enum class Need { kRead, kWrite, kBackend };

Need need(Action action) {
  switch (action) {
    case Action::kGetRoom:
    case Action::kGetObject:
    case Action::kListObjects:
    case Action::kSubscribe:
      return Need::kRead;
    case Action::kSetTargets:
    case Action::kSync:
      return Need::kWrite;
    case Action::kCreateRoom:
    case Action::kListRooms:
    case Action::kDeleteRoom:
    case Action::kCreateObject:
    case Action::kDeleteObject:
    case Action::kSetObjectSpeed:
      return Need::kBackend;
  }
  return Need::kBackend;  // an unknown action is the most restricted
}

std::string id(std::string_view s) { return quote(s, kMaxIdBytes); }

absl::Status denied(const Principal& p, std::string_view what) {
  return absl::PermissionDeniedError(p.describe() + " may not " + std::string(what));
}

}  // namespace

absl::Status authorize_action(const Principal& p, Action action, std::string_view method) {
  const Need n = need(action);
  const std::string call = "call " + std::string(method) + ": ";
  switch (p.role) {
    case Role::kBackend:
      return absl::OkStatus();
    case Role::kPlayer:
      if (n == Need::kBackend) return denied(p, call + "backends only");
      return absl::OkStatus();
    case Role::kSpectator:
      if (n == Need::kBackend) return denied(p, call + "backends only");
      if (n == Need::kWrite) {
        return denied(p, call + "it is read-only (Subscribe, GetRoom, GetObject, "
                                "ListObjects)");
      }
      return absl::OkStatus();
  }
  return denied(p, call + "unknown role");
}

absl::Status authorize_room(const Principal& p, std::string_view room_id) {
  if (p.in_scope(room_id)) return absl::OkStatus();
  return denied(p, "use room " + id(room_id) + ": not in its token's rooms");
}

absl::Status authorize_target(const Principal& p, std::string_view room_id,
                              std::string_view object_id, std::string_view owner) {
  if (absl::Status s = authorize_room(p, room_id); !s.ok()) return s;
  if (p.owns(owner)) return absl::OkStatus();
  const std::string what =
      "set the target of object " + id(object_id) + " in room " + id(room_id) + ": ";
  if (p.role == Role::kSpectator) return denied(p, what + "it is read-only");
  return denied(p, what + "it is owned by neither " + id(p.subject) +
                       " nor one of the token's owner labels");
}

}  // namespace rotsync::auth
