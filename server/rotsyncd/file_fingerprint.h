// What rotsyncd compares to tell that a file it watches changed: its device,
// inode, size and modification and change times, after following symlinks
// (so that a Kubernetes secret's symlink swap, a rename over the file and an
// in-place rewrite all count).
#pragma once

#include <sys/stat.h>

#include <string>

namespace rotsync::rotsyncd {

struct FileFingerprint {
  bool exists = false;
  unsigned long long device = 0, inode = 0;
  long long size = 0, mtime_ns = 0, ctime_ns = 0;
  bool operator==(const FileFingerprint&) const = default;

  static FileFingerprint of(const std::string& path) {
    struct stat st {};
    FileFingerprint f;
    if (path.empty() || ::stat(path.c_str(), &st) != 0) return f;
    f.exists = true;
    f.device = st.st_dev;
    f.inode = st.st_ino;
    f.size = st.st_size;
    f.mtime_ns = static_cast<long long>(st.st_mtim.tv_sec) * 1'000'000'000 + st.st_mtim.tv_nsec;
    f.ctime_ns = static_cast<long long>(st.st_ctim.tv_sec) * 1'000'000'000 + st.st_ctim.tv_nsec;
    return f;
  }
};

}  // namespace rotsync::rotsyncd
