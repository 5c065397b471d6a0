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

}  // namespace rotsync::load
