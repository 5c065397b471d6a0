#include "load/proc_stat.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <string>

namespace rotsync::load {

std::optional<double> parse_proc_stat_cpu(std::string_view line, double ticks_per_second) {
  // The command name (field 2) is in parentheses and may hold spaces and
  // ')': fields are counted from the last ')'.
  const auto close = line.rfind(')');
  if (close == std::string_view::npos || ticks_per_second <= 0) return std::nullopt;
  std::string_view rest = line.substr(close + 1);
  unsigned long long fields[2] = {0, 0};  // utime, stime: fields 14 and 15
  for (int field = 3; field <= 15; ++field) {
    const auto start = rest.find_first_not_of(' ');
    if (start == std::string_view::npos) return std::nullopt;
    rest.remove_prefix(start);
    const auto end = std::min(rest.find(' '), rest.size());
    if (field >= 14) {
      const auto [ptr, ec] =
          std::from_chars(rest.data(), rest.data() + end, fields[field - 14]);
      if (ec != std::errc() || ptr != rest.data() + end) return std::nullopt;
    }
    rest.remove_prefix(end);
  }
  return static_cast<double>(fields[0] + fields[1]) / ticks_per_second;
}

std::optional<double> process_cpu_seconds(pid_t pid) {
  const std::string path = "/proc/" + std::to_string(pid) + "/stat";
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  char buf[4096];
  const ssize_t n = ::read(fd, buf, sizeof buf - 1);
  ::close(fd);
  if (n <= 0) return std::nullopt;
  return parse_proc_stat_cpu(std::string_view(buf, static_cast<std::size_t>(n)),
                             static_cast<double>(::sysconf(_SC_CLK_TCK)));
}

namespace {

// The value of a "Name:   1234 kB" line, in bytes.
std::optional<std::uint64_t> kib_field(std::string_view status, std::string_view name) {
  std::size_t at = 0;
  while (at < status.size()) {
    const std::size_t eol = std::min(status.find('\n', at), status.size());
    std::string_view line = status.substr(at, eol - at);
    at = eol + 1;
    if (line.size() <= name.size() || line.substr(0, name.size()) != name ||
        line[name.size()] != ':') {
      continue;
    }
    line.remove_prefix(name.size() + 1);
    const auto start = line.find_first_not_of(" \t");
    if (start == std::string_view::npos) return std::nullopt;
    line.remove_prefix(start);
    std::uint64_t kib = 0;
    const auto [ptr, ec] = std::from_chars(line.data(), line.data() + line.size(), kib);
    if (ec != std::errc() || std::string_view(ptr, line.data() + line.size() - ptr) != " kB") {
      return std::nullopt;
    }
    return kib * 1024;
  }
  return std::nullopt;
}

}  // namespace

std::optional<ProcessMemory> parse_proc_status_memory(std::string_view status) {
  const auto rss = kib_field(status, "VmRSS");
  const auto hwm = kib_field(status, "VmHWM");
  if (!rss || !hwm) return std::nullopt;
  return ProcessMemory{*rss, *hwm};
}

std::optional<ProcessMemory> process_memory(pid_t pid) {
  const std::string path = "/proc/" + std::to_string(pid) + "/status";
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  std::string text;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    text.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return parse_proc_status_memory(text);
}

}  // namespace rotsync::load
