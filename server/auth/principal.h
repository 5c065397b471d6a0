// Principal: who is calling, as authentication established it, and what
// its credential lets it reach. The policy (policy.h) decides on it alone.
//
// A Principal is made by verify_token() (Source::kToken), by the service
// for a client certificate (certificate_backend) or when no authentication
// is configured (anonymous_backend, loopback only). It is a plain value:
// immutable once made, shared as std::shared_ptr<const Principal>, safe to
// read from any thread.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace rotsync::auth {

// What a caller may do (policy.h has the table):
//   kBackend   everything: the game's servers and operators;
//   kPlayer    read, subscribe, and steer the objects it owns;
//   kSpectator read and subscribe only. The least privilege, so it is the
//              role of a token that names none.
enum class Role { kBackend, kPlayer, kSpectator };

// "backend", "player", "spectator".
std::string_view role_name(Role role);
// The inverse of role_name (exact, lower case); nullopt for anything else.
std::optional<Role> parse_role(std::string_view name);

struct Principal {
  enum class Source { kAnonymous, kToken, kCertificate };

  Source source = Source::kAnonymous;
  Role role = Role::kSpectator;
  std::string subject;              // token `sub`; certificate name; "anonymous"
  std::string issuer;               // token `iss` (empty otherwise)
  std::string key_id;               // kid that verified the token
  bool all_rooms = false;           // `rooms` was "*" (or contained "*")
  std::vector<std::string> rooms;   // sorted, unique; ignored when all_rooms
  std::vector<std::string> owners;  // owner labels it may act for: `sub` and
                                    // the `own` labels; sorted, unique
  std::int64_t expires_at = 0;      // token `exp`, unix seconds; 0: does not expire

  // Whether it may use room `room_id`: a backend always; others when
  // all_rooms or the id is in `rooms` (byte-exact).
  bool in_scope(std::string_view room_id) const;

  // Whether it may act for objects whose owner label is `owner_label`: a
  // backend always; a player when the label is non-empty and in `owners`
  // (byte-exact); a spectator never. An object without an owner (empty
  // label) is thus steered by backends only.
  bool owns(std::string_view owner_label) const;

  // The key for per-client rate limits, one per credential holder:
  //   token:       "token:" + issuer + "\x1f" + subject (unambiguous: sub
  //                has no control characters, so the last \x1f ends the
  //                issuer)
  //   certificate: "cert:" + subject
  //   anonymous:   "anonymous"
  std::string limit_key() const;

  // For logs and messages: "player 'alice'", "backend 'cert:game-1'",
  // "anonymous". Names are quoted with quote() (text.h): safe to print.
  std::string describe() const;

  // The caller when no authentication is configured: a backend, subject
  // "anonymous". The service must only use it for loopback listeners.
  static Principal anonymous_backend();
  // A client that presented a certificate the service accepted, named
  // `name` (the service's choice: a SAN or the CN).
  static Principal certificate_backend(std::string name);
};

}  // namespace rotsync::auth
