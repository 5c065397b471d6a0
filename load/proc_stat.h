// CPU time and memory of a process on this host, from /proc/PID/stat and
// /proc/PID/status (Linux): what the report needs for "server CPU per
// delivered update" and server memory per stream and per object
// (--server-pid), and for telling whether the harness itself was the
// bottleneck.
//
// Units: seconds of user + system CPU time since the process started;
// bytes of resident memory.
// Thread-safety: a free function; reads one file.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>
#include <sys/types.h>

namespace rotsync::load {

// nullopt when the process does not exist or the file cannot be read.
std::optional<double> process_cpu_seconds(pid_t pid);

// The user + system ticks of one /proc/PID/stat line, in seconds given
// ticks_per_second; nullopt for a malformed line. Exposed for tests.
std::optional<double> parse_proc_stat_cpu(std::string_view line, double ticks_per_second);

struct ProcessMemory {
  std::uint64_t rss_bytes = 0;       // VmRSS: resident now
  std::uint64_t peak_rss_bytes = 0;  // VmHWM: the most resident so far
};

// nullopt when the process does not exist or the file cannot be read.
std::optional<ProcessMemory> process_memory(pid_t pid);

// VmRSS and VmHWM of a /proc/PID/status text; nullopt when either is
// missing or malformed. Exposed for tests.
std::optional<ProcessMemory> parse_proc_status_memory(std::string_view status);

}  // namespace rotsync::load
