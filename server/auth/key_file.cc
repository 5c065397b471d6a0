#include "server/auth/key_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>

#include <absl/status/status.h>

#include "server/auth/crypto.h"
#include "server/auth/key_set.h"
#include "server/auth/text.h"

namespace rotsync::auth {
namespace {

struct FdCloser {
  int fd;
  ~FdCloser() { ::close(fd); }
};

absl::Status errno_status(int e, const std::string& what, std::string_view doing) {
  if (e == ENOENT || e == ENOTDIR) return absl::NotFoundError(what + "does not exist");
  if (e == EACCES || e == EPERM) {
    return absl::PermissionDeniedError(what + "cannot be read (permission denied)");
  }
  return absl::ErrnoToStatus(e, what + std::string(doing));
}

}  // namespace

KeyFile::~KeyFile() { crypto::cleanse(text); }

std::string key_file_prefix(std::string_view kind, const std::string& path) {
  return std::string(kind) + " " + quote(path, 4096) + ": ";
}

std::string octal_mode(unsigned mode) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04o", mode & 07777u);
  return buf;
}

absl::StatusOr<KeyFile> read_key_file(const std::string& path, std::string_view prefix) {
  const std::string what(prefix);
  // O_NONBLOCK: a FIFO put in place of the file must not hang the caller.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) return errno_status(errno, what, "cannot be opened");
  const FdCloser closer{fd};
  // The mode comes from the open file, not the path, so that it is the
  // mode of the bytes that are read.
  struct stat st {};
  if (::fstat(fd, &st) != 0) return errno_status(errno, what, "cannot be examined");
  if (!S_ISREG(st.st_mode)) return absl::InvalidArgumentError(what + "is not a regular file");
  KeyFile file;
  file.mode = static_cast<unsigned>(st.st_mode) & 07777u;
  if ((st.st_mode & (S_IWGRP | S_IWOTH)) != 0) {
    return absl::FailedPreconditionError(
        what + "is writable by its group or other users (mode " + octal_mode(file.mode) +
        "): they could put a key in it; chmod go-w it");
  }
  if (static_cast<std::uint64_t>(st.st_size) > kMaxKeySetBytes) {
    return absl::InvalidArgumentError(what + "is " + std::to_string(st.st_size) +
                                      " bytes; the maximum is " +
                                      std::to_string(kMaxKeySetBytes));
  }
  // One buffer of the largest size accepted plus one byte, never grown: a
  // reallocation would leave a copy of the secrets in freed memory.
  file.text.assign(kMaxKeySetBytes + 1, '\0');
  std::size_t used = 0;
  while (used < file.text.size()) {
    const ssize_t n = ::read(fd, file.text.data() + used, file.text.size() - used);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno_status(errno, what, "cannot be read");
    }
    used += static_cast<std::size_t>(n);
  }
  if (used > kMaxKeySetBytes) {  // it grew since fstat
    return absl::InvalidArgumentError(what + "is larger than " +
                                      std::to_string(kMaxKeySetBytes) + " bytes");
  }
  // Shrinking keeps the buffer: nothing is copied.
  file.text.resize(used);
  return file;
}

}  // namespace rotsync::auth
