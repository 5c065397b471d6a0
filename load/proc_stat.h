// CPU time of a process on this host, from /proc/PID/stat (Linux): what
// the report needs for "server CPU per delivered update" (--server-pid) and
// for telling whether the harness itself was the bottleneck.
//
// Units: seconds of user + system CPU time since the process started.
// Thread-safety: a free function; reads one file.
#pragma once

#include <optional>
#include <string_view>
#include <sys/types.h>

namespace rotsync::load {

// nullopt when the process does not exist or the file cannot be read.
std::optional<double> process_cpu_seconds(pid_t pid);

// The user + system ticks of one /proc/PID/stat line, in seconds given
// ticks_per_second; nullopt for a malformed line. Exposed for tests.
std::optional<double> parse_proc_stat_cpu(std::string_view line, double ticks_per_second);

}  // namespace rotsync::load
