#include "server/auth/principal.h"

#include <algorithm>
#include <utility>

#include "server/auth/text.h"

namespace rotsync::auth {

std::string_view role_name(Role role) {
  switch (role) {
    case Role::kBackend:
      return "backend";
    case Role::kPlayer:
      return "player";
    case Role::kSpectator:
      return "spectator";
  }
  return "spectator";
}

std::optional<Role> parse_role(std::string_view name) {
  for (const Role r : {Role::kBackend, Role::kPlayer, Role::kSpectator}) {
    if (role_name(r) == name) return r;
  }
  return std::nullopt;
}

bool Principal::in_scope(std::string_view room_id) const {
  if (role == Role::kBackend || all_rooms) return true;
  return std::binary_search(rooms.begin(), rooms.end(), room_id);
}

bool Principal::owns(std::string_view owner_label) const {
  switch (role) {
    case Role::kBackend:
      return true;
    case Role::kPlayer:
      return !owner_label.empty() &&
             std::binary_search(owners.begin(), owners.end(), owner_label);
    case Role::kSpectator:
      return false;
  }
  return false;
}

std::string Principal::limit_key() const {
  switch (source) {
    case Source::kToken:
      return "token:" + issuer + "\x1f" + subject;
    case Source::kCertificate:
      return "cert:" + subject;
    case Source::kAnonymous:
      return "anonymous";
  }
  return "anonymous";
}

std::string Principal::describe() const {
  switch (source) {
    case Source::kToken:
      return std::string(role_name(role)) + " " + quote(subject, kMaxIdBytes);
    case Source::kCertificate:
      return std::string(role_name(role)) + " " + quote("cert:" + subject, kMaxIdBytes);
    case Source::kAnonymous:
      return "anonymous";
  }
  return "anonymous";
}

Principal Principal::anonymous_backend() {
  Principal p;
  p.source = Source::kAnonymous;
  p.role = Role::kBackend;
  p.subject = "anonymous";
  return p;
}

Principal Principal::certificate_backend(std::string name) {
  Principal p;
  p.source = Source::kCertificate;
  p.role = Role::kBackend;
  p.subject = std::move(name);
  return p;
}

}  // namespace rotsync::auth
