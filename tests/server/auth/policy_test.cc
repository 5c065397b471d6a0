#include "server/auth/policy.h"

#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "test_util.h"

namespace rotsync::auth {
namespace {

using testing::message;

Principal token_principal(Role role, std::string sub = "alice") {
  Principal p;
  p.source = Principal::Source::kToken;
  p.role = role;
  p.subject = std::move(sub);
  p.issuer = "game";
  p.rooms = {"r1"};
  p.owners = {p.subject, "team-a"};
  std::sort(p.owners.begin(), p.owners.end());
  return p;
}

struct ActionCase {
  Action action;
  const char* method;
  bool player;
  bool spectator;
};

// The whole table of policy.h: backends may do everything.
constexpr ActionCase kMatrix[] = {
    {Action::kCreateRoom, "CreateRoom", false, false},
    {Action::kGetRoom, "GetRoom", true, true},
    {Action::kListRooms, "ListRooms", false, false},
    {Action::kDeleteRoom, "DeleteRoom", false, false},
    {Action::kCreateObject, "CreateObject", false, false},
    {Action::kGetObject, "GetObject", true, true},
    {Action::kListObjects, "ListObjects", true, true},
    {Action::kDeleteObject, "DeleteObject", false, false},
    {Action::kSetObjectSpeed, "SetObjectSpeed", false, false},
    {Action::kSetTargets, "SetTarget", true, false},
    {Action::kSubscribe, "Subscribe", true, true},
    {Action::kSync, "Sync", true, false},
};

TEST(AuthorizeAction, RoleByActionMatrix) {
  const Principal backends[] = {token_principal(Role::kBackend),
                                Principal::anonymous_backend(),
                                Principal::certificate_backend("game-1")};
  const Principal player = token_principal(Role::kPlayer);
  const Principal spectator = token_principal(Role::kSpectator, "bob");
  for (const ActionCase& c : kMatrix) {
    for (const Principal& b : backends) {
      EXPECT_TRUE(authorize_action(b, c.action, c.method).ok()) << c.method;
    }
    const absl::Status p = authorize_action(player, c.action, c.method);
    EXPECT_EQ(p.ok(), c.player) << c.method;
    const absl::Status s = authorize_action(spectator, c.action, c.method);
    EXPECT_EQ(s.ok(), c.spectator) << c.method;
    for (const absl::Status& denied : {p, s}) {
      if (denied.ok()) continue;
      EXPECT_EQ(denied.code(), absl::StatusCode::kPermissionDenied);
      EXPECT_NE(message(denied).find(std::string("may not call ") + c.method + ": "),
                std::string::npos)
          << denied;
    }
  }
  EXPECT_EQ(std::size(kMatrix), 12u);  // every Action
}

TEST(AuthorizeAction, Messages) {
  const Principal alice = token_principal(Role::kPlayer);
  const Principal bob = token_principal(Role::kSpectator, "bob");
  EXPECT_STATUS(authorize_action(alice, Action::kCreateRoom, "CreateRoom"),
                absl::StatusCode::kPermissionDenied,
                "player 'alice' may not call CreateRoom: backends only");
  EXPECT_STATUS(authorize_action(bob, Action::kSetTargets, "SetTarget"),
                absl::StatusCode::kPermissionDenied,
                "spectator 'bob' may not call SetTarget: it is read-only (Subscribe, GetRoom, "
                "GetObject, ListObjects)");
  EXPECT_STATUS(authorize_action(bob, Action::kSetTargets, "PushTargets"),
                absl::StatusCode::kPermissionDenied,
                "spectator 'bob' may not call PushTargets: it is read-only (Subscribe, "
                "GetRoom, GetObject, ListObjects)");
  EXPECT_STATUS(authorize_action(bob, Action::kDeleteRoom, "DeleteRoom"),
                absl::StatusCode::kPermissionDenied,
                "spectator 'bob' may not call DeleteRoom: backends only");
  EXPECT_STATUS(authorize_action(Principal(), Action::kSync, "Sync"),
                absl::StatusCode::kPermissionDenied,
                "anonymous may not call Sync: it is read-only (Subscribe, GetRoom, GetObject, "
                "ListObjects)");
}

TEST(AuthorizeRoom, Scope) {
  const Principal alice = token_principal(Role::kPlayer);
  EXPECT_TRUE(authorize_room(alice, "r1").ok());
  EXPECT_STATUS(authorize_room(alice, "r2"), absl::StatusCode::kPermissionDenied,
                "player 'alice' may not use room 'r2': not in its token's rooms");
  EXPECT_STATUS(authorize_room(token_principal(Role::kSpectator, "bob"), "r2"),
                absl::StatusCode::kPermissionDenied,
                "spectator 'bob' may not use room 'r2': not in its token's rooms");
  EXPECT_STATUS(authorize_room(alice, "it's"), absl::StatusCode::kPermissionDenied,
                "player 'alice' may not use room 'it\\'s': not in its token's rooms");
  Principal everywhere = alice;
  everywhere.all_rooms = true;
  EXPECT_TRUE(authorize_room(everywhere, "r2").ok());
  EXPECT_TRUE(authorize_room(token_principal(Role::kBackend), "r2").ok());
  EXPECT_TRUE(authorize_room(Principal::anonymous_backend(), "r2").ok());
}

TEST(AuthorizeTarget, Ownership) {
  const Principal alice = token_principal(Role::kPlayer);
  EXPECT_TRUE(authorize_target(alice, "r1", "ship", "alice").ok());   // sub
  EXPECT_TRUE(authorize_target(alice, "r1", "ship", "team-a").ok());  // own
  const absl::Status other = authorize_target(alice, "r1", "x", "bob");
  EXPECT_STATUS(other, absl::StatusCode::kPermissionDenied,
                "player 'alice' may not set the target of object 'x' in room 'r1': it is "
                "owned by neither 'alice' nor one of the token's owner labels");
  EXPECT_EQ(message(other).find("bob"), std::string::npos);  // the owner stays secret
  // An object without an owner: backends only.
  EXPECT_STATUS(authorize_target(alice, "r1", "x", ""), absl::StatusCode::kPermissionDenied,
                "player 'alice' may not set the target of object 'x' in room 'r1': it is "
                "owned by neither 'alice' nor one of the token's owner labels");
  EXPECT_TRUE(authorize_target(token_principal(Role::kBackend), "r1", "x", "").ok());
  EXPECT_TRUE(authorize_target(Principal::certificate_backend("g"), "r9", "x", "bob").ok());
  EXPECT_STATUS(authorize_target(token_principal(Role::kSpectator, "bob"), "r1", "x", "bob"),
                absl::StatusCode::kPermissionDenied,
                "spectator 'bob' may not set the target of object 'x' in room 'r1': it is "
                "read-only");
}

TEST(AuthorizeTarget, ChecksTheRoomFirst) {
  EXPECT_STATUS(authorize_target(token_principal(Role::kPlayer), "r2", "ship", "alice"),
                absl::StatusCode::kPermissionDenied,
                "player 'alice' may not use room 'r2': not in its token's rooms");
}

}  // namespace
}  // namespace rotsync::auth
