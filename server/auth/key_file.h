// Reading a key file (a JWK Set for rotsyncd, a private JWK for the
// signer): bounded, from one open file, with its mode, and without copies
// of the secrets left in freed memory.
//
// Internal to rotsync::auth. Thread-safety: pure functions (of the file).
#pragma once

#include <string>
#include <string_view>

#include <absl/status/statusor.h>

namespace rotsync::auth {

struct KeyFile {
  KeyFile() = default;
  KeyFile(KeyFile&&) = default;
  KeyFile& operator=(KeyFile&&) = default;
  ~KeyFile();  // overwrites text

  std::string text;
  unsigned mode = 0;  // permission bits (07777) of the file that was read
};

// "token key file '/etc/rotsync/keys.json': ", the prefix of every message
// about the file (`kind` is "token key file", "signing key file").
std::string key_file_prefix(std::string_view kind, const std::string& path);

// The contents of the file at `path` (symbolic links followed), or, each
// message starting with `prefix`:
//  NOT_FOUND           "does not exist";
//  PERMISSION_DENIED   "cannot be read (permission denied)";
//  INVALID_ARGUMENT    "is not a regular file", "is N bytes; the maximum
//                      is 1048576" (kMaxKeySetBytes);
//  FAILED_PRECONDITION "is writable by other users (mode 0666): ..."
//                      (whoever can write a key file chooses the keys);
//  other errno values through absl::ErrnoToStatus.
// The mode checks for secrets are the caller's (it knows what it read).
absl::StatusOr<KeyFile> read_key_file(const std::string& path, std::string_view prefix);

// "0644".
std::string octal_mode(unsigned mode);

}  // namespace rotsync::auth
