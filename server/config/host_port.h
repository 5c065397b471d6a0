// host:port addresses as rotsyncd's settings take them (--listen,
// --metrics-listen): their form, and whether one stays on this machine.
#pragma once

#include <string>
#include <string_view>

namespace rotsync::config {

// "" when `value` is host:port with a port from 0 to 65535 (0: pick a free
// port, for tests), the host a name, an IPv4 address or a bracketed IPv6
// address; else the message, naming `setting` ("--listen is 'x'; ...").
// Empty is accepted when allow_empty.
std::string host_port_problem(std::string_view value, std::string_view setting,
                              bool allow_empty);

// Whether the host of `host_port` (host:port, or a host alone) is a
// loopback address: 127.0.0.0/8 in dotted-quad form, [::1] (or ::1), or
// "localhost" in any case. Everything else is not: 0.0.0.0 and [::] (every
// interface), other addresses, other names (127.0.0.1.example.com), and
// the IPv4-mapped [::ffff:127.0.0.1], which is refused rather than
// reasoned about: write 127.0.0.1. For the rule that rotsyncd listens
// beyond this machine only with authentication (or --insecure).
bool is_loopback_host(std::string_view host_port);

}  // namespace rotsync::config
