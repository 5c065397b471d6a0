#include "server/config/host_port.h"

#include <arpa/inet.h>
#include <netinet/in.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstring>
#include <system_error>

namespace rotsync::config {
namespace {

std::string quoted(std::string_view s) { return "'" + std::string(s) + "'"; }

// The host part of host:port, brackets removed; a host alone (with no
// port, or a bare IPv6 address) as it is.
std::string_view host_of(std::string_view host_port) {
  if (!host_port.empty() && host_port.front() == '[') {
    const std::size_t close = host_port.find(']');
    if (close == std::string_view::npos) return host_port;
    const std::string_view rest = host_port.substr(close + 1);
    if (!rest.empty() && rest.front() != ':') return host_port;
    return host_port.substr(1, close - 1);
  }
  const std::size_t colon = host_port.find(':');
  if (colon == std::string_view::npos || host_port.find(':', colon + 1) != std::string_view::npos) {
    return host_port;
  }
  return host_port.substr(0, colon);
}

}  // namespace

std::string host_port_problem(std::string_view value, std::string_view setting,
                              bool allow_empty) {
  const std::string name(setting);
  if (value.empty()) {
    if (allow_empty) return "";
    return name + " must not be empty (host:port)";
  }
  const auto colon = value.rfind(':');
  if (colon == std::string_view::npos || colon == 0) {
    return name + " is " + quoted(value) + "; expected host:port, e.g. 127.0.0.1:50051";
  }
  const std::string_view host = value.substr(0, colon);
  const std::string_view port = value.substr(colon + 1);
  if (host.front() == '[' ? host.back() != ']' : host.find(':') != std::string_view::npos) {
    return name + " is " + quoted(value) + "; an IPv6 host goes in brackets, e.g. [::1]:50051";
  }
  unsigned n = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), n);
  if (port.empty() || ec != std::errc() || end != port.data() + port.size() || n > 65535) {
    return name + " is " + quoted(value) + "; the port " + quoted(port) +
           " is not a number from 0 to 65535";
  }
  return "";
}

bool is_loopback_host(std::string_view host_port) {
  const std::string host(host_of(host_port));
  // inet_pton reads a C string: "127.0.0.1\0.example.com" must not pass.
  if (host.find('\0') != std::string::npos) return false;
  if (host.size() == 9 &&
      std::equal(host.begin(), host.end(), "localhost", [](char a, char b) {
        return std::tolower(static_cast<unsigned char>(a)) == b;
      })) {
    return true;
  }
  // inet_pton takes only the four-part dotted-decimal form for IPv4 (not
  // inet_aton's "127.1" or octal), and IPv6 text without zone or brackets.
  in_addr v4{};
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) {
    return (ntohl(v4.s_addr) >> 24) == 127;
  }
  in6_addr v6{};
  if (inet_pton(AF_INET6, host.c_str(), &v6) == 1) {
    return std::memcmp(&v6, &in6addr_loopback, sizeof v6) == 0;
  }
  return false;
}

}  // namespace rotsync::config
