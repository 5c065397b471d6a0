#include "server/auth/key_file.h"

#include <sys/stat.h>
#include <unistd.h>

#include <string>

#include <gtest/gtest.h>

#include "file_util.h"
#include "test_util.h"

namespace rotsync::auth {
namespace {

using testing::TempFile;

TEST(ReadKeyFile, ReadsTheFileAndItsMode) {
  const TempFile f("{\"keys\":[]}", 0640);
  const absl::StatusOr<KeyFile> file = read_key_file(f.path(), "p: ");
  ASSERT_TRUE(file.ok()) << file.status();
  EXPECT_EQ(file->text, "{\"keys\":[]}");
  EXPECT_EQ(file->mode, 0640u);
}

TEST(ReadKeyFile, MissingFile) {
  EXPECT_STATUS(read_key_file("/nonexistent/keys.json", "p: "),
                absl::StatusCode::kNotFound, "p: does not exist");
}

TEST(ReadKeyFile, NotARegularFile) {
  EXPECT_INVALID(read_key_file(::testing::TempDir(), "p: "), "p: is not a regular file");
  // A FIFO is refused at once: opening it does not wait for a writer.
  const std::string fifo = ::testing::TempDir() + "rotsync_auth_fifo_" +
                           std::to_string(::getpid());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_INVALID(read_key_file(fifo, "p: "), "p: is not a regular file");
  ::unlink(fifo.c_str());
}

TEST(ReadKeyFile, TooLarge) {
  const TempFile f(std::string(kMaxKeySetBytes + 1, ' '), 0600);
  EXPECT_INVALID(read_key_file(f.path(), "p: "), "p: is 1048577 bytes; the maximum is 1048576");
  const TempFile ok(std::string(kMaxKeySetBytes, ' '), 0600);
  EXPECT_TRUE(read_key_file(ok.path(), "p: ").ok());
}

TEST(ReadKeyFile, WritableByGroupOrOthers) {
  for (const unsigned mode : {0666u, 0620u, 0602u}) {
    const TempFile f("{}", mode);
    EXPECT_STATUS(read_key_file(f.path(), "p: "), absl::StatusCode::kFailedPrecondition,
                  "p: is writable by its group or other users (mode " + octal_mode(mode) +
                      "): they could put a key in it; chmod go-w it");
  }
}

TEST(ReadKeyFile, PermissionDenied) {
  const TempFile f("{}", 0600);
  const auto code_of_read = [&] {
    return static_cast<int>(read_key_file(f.path(), "p: ").status().code());
  };
  if (::geteuid() == 0) {
    EXPECT_EQ(testing::exit_status_as_nobody(code_of_read),
              static_cast<int>(absl::StatusCode::kPermissionDenied));
  } else {
    ::chmod(f.path().c_str(), 0000);
    EXPECT_STATUS(read_key_file(f.path(), "p: "), absl::StatusCode::kPermissionDenied,
                  "p: cannot be read (permission denied)");
  }
}

TEST(KeyFilePrefix, QuotesThePath) {
  EXPECT_EQ(key_file_prefix("token key file", "/etc/rotsync/keys.json"),
            "token key file '/etc/rotsync/keys.json': ");
  EXPECT_EQ(key_file_prefix("token key file", "/tmp/a\nb"), "token key file '/tmp/a\\x0ab': ");
}

TEST(OctalMode, FourDigits) {
  EXPECT_EQ(octal_mode(0644), "0644");
  EXPECT_EQ(octal_mode(0600), "0600");
  EXPECT_EQ(octal_mode(04755), "4755");
}

}  // namespace
}  // namespace rotsync::auth
