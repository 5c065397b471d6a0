#include "server/auth/principal.h"

#include <gtest/gtest.h>

namespace rotsync::auth {
namespace {

Principal scoped_principal(Role role) {
  Principal p;
  p.source = Principal::Source::kToken;
  p.role = role;
  p.subject = "alice";
  p.issuer = "game";
  p.rooms = {"r1", "r3"};
  p.owners = {"alice", "team-a"};
  return p;
}

TEST(Role, NamesRoundTrip) {
  for (const Role r : {Role::kBackend, Role::kPlayer, Role::kSpectator}) {
    EXPECT_EQ(parse_role(role_name(r)), r);
  }
  EXPECT_EQ(role_name(Role::kBackend), "backend");
  EXPECT_EQ(role_name(Role::kPlayer), "player");
  EXPECT_EQ(role_name(Role::kSpectator), "spectator");
  EXPECT_EQ(parse_role("Backend"), std::nullopt);
  EXPECT_EQ(parse_role("admin"), std::nullopt);
  EXPECT_EQ(parse_role(""), std::nullopt);
}

TEST(Principal, DefaultIsAnAnonymousSpectator) {
  const Principal p;
  EXPECT_EQ(p.source, Principal::Source::kAnonymous);
  EXPECT_EQ(p.role, Role::kSpectator);
  EXPECT_FALSE(p.in_scope("r1"));
  EXPECT_FALSE(p.owns("anything"));
}

TEST(Principal, InScope) {
  const Principal player = scoped_principal(Role::kPlayer);
  EXPECT_TRUE(player.in_scope("r1"));
  EXPECT_TRUE(player.in_scope("r3"));
  EXPECT_FALSE(player.in_scope("r2"));
  EXPECT_FALSE(player.in_scope("R1"));  // byte-exact
  EXPECT_FALSE(player.in_scope(""));

  Principal all = player;
  all.all_rooms = true;
  EXPECT_TRUE(all.in_scope("r2"));

  const Principal spectator = scoped_principal(Role::kSpectator);
  EXPECT_TRUE(spectator.in_scope("r1"));
  EXPECT_FALSE(spectator.in_scope("r2"));

  Principal backend = scoped_principal(Role::kBackend);
  backend.rooms.clear();
  EXPECT_TRUE(backend.in_scope("r2"));
}

TEST(Principal, Owns) {
  const Principal player = scoped_principal(Role::kPlayer);
  EXPECT_TRUE(player.owns("alice"));
  EXPECT_TRUE(player.owns("team-a"));
  EXPECT_FALSE(player.owns("team-b"));
  EXPECT_FALSE(player.owns(""));  // an object without owner: backends only

  const Principal spectator = scoped_principal(Role::kSpectator);
  EXPECT_FALSE(spectator.owns("alice"));

  const Principal backend = scoped_principal(Role::kBackend);
  EXPECT_TRUE(backend.owns("anyone"));
  EXPECT_TRUE(backend.owns(""));
}

TEST(Principal, LimitKey) {
  EXPECT_EQ(scoped_principal(Role::kPlayer).limit_key(), std::string("token:game\x1f" "alice"));
  EXPECT_EQ(Principal::certificate_backend("game-1").limit_key(), "cert:game-1");
  EXPECT_EQ(Principal::anonymous_backend().limit_key(), "anonymous");
  // Issuers do not share a key space.
  Principal other = scoped_principal(Role::kPlayer);
  other.issuer = "other";
  EXPECT_NE(other.limit_key(), scoped_principal(Role::kPlayer).limit_key());
}

TEST(Principal, Describe) {
  EXPECT_EQ(scoped_principal(Role::kPlayer).describe(), "player 'alice'");
  EXPECT_EQ(scoped_principal(Role::kSpectator).describe(), "spectator 'alice'");
  EXPECT_EQ(Principal::certificate_backend("game-1").describe(), "backend 'cert:game-1'");
  EXPECT_EQ(Principal::anonymous_backend().describe(), "anonymous");
  Principal odd = scoped_principal(Role::kPlayer);
  odd.subject = "o'neil";
  EXPECT_EQ(odd.describe(), "player 'o\\'neil'");
  EXPECT_EQ(Principal::certificate_backend("a\nb").describe(), "backend 'cert:a\\x0ab'");
}

TEST(Principal, Factories) {
  const Principal anon = Principal::anonymous_backend();
  EXPECT_EQ(anon.source, Principal::Source::kAnonymous);
  EXPECT_EQ(anon.role, Role::kBackend);
  EXPECT_EQ(anon.subject, "anonymous");
  const Principal cert = Principal::certificate_backend("game-1");
  EXPECT_EQ(cert.source, Principal::Source::kCertificate);
  EXPECT_EQ(cert.role, Role::kBackend);
  EXPECT_EQ(cert.subject, "game-1");
  EXPECT_TRUE(cert.issuer.empty());
}

}  // namespace
}  // namespace rotsync::auth
