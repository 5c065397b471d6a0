// Temporary files for the key-file tests.
#pragma once

#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <functional>
#include <string>

#include <gtest/gtest.h>

namespace rotsync::auth::testing {

// A file under the test's temporary directory with `text` and `mode`,
// removed when the object goes.
class TempFile {
 public:
  TempFile(const std::string& text, mode_t mode) {
    static std::atomic<int> counter{0};
    path_ = ::testing::TempDir() + "rotsync_auth_" + std::to_string(::getpid()) + "_" +
            std::to_string(counter++) + ".json";
    std::ofstream(path_, std::ios::binary | std::ios::trunc) << text;
    ::chmod(path_.c_str(), mode);
  }
  ~TempFile() { std::remove(path_.c_str()); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;

  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Runs `body` in a child process as the unprivileged user nobody (65534)
// and returns its exit status: how a test running as root sees what an
// ordinary user would, since root reads every file whatever its mode.
inline int exit_status_as_nobody(const std::function<int()>& body) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(200);
    ::_exit(body());
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace rotsync::auth::testing
