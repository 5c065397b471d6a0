// The client's credentials without a server: which targets are loopback,
// which channel credentials are plaintext, the token checks, static_token,
// token_file (rewrites in place and by rename, errors), tls_credentials'
// file errors, connect()'s refusal to send a token in clear, and calls and
// streams whose token source fails (UNAUTHENTICATED before anything is
// sent). Label "unit": nothing listens; the addresses used are never
// dialled, or fail before dialling.
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>
#include <gtest/gtest.h>

#include "credentials_internal.h"
#include "rotsync/client/client.h"
#include "rotsync/client/credentials.h"
#include "tests/support/test_credentials.h"

namespace rotsync::client {
namespace {

using internal::is_loopback_target;
using ::testing::HasSubstr;
using ::testing::Not;
using rotsync::testing::replace_file;
using rotsync::testing::TempDir;
using rotsync::testing::write_file;

// A port nothing listens on is not needed: these calls fail before a
// connection is attempted. The address is loopback so that connect()
// accepts a token.
constexpr const char* kLoopback = "127.0.0.1:1";
const std::string kSecret = "eyJhbGciOiJFZERTQSJ9.c2VjcmV0.c2ln";

TEST(Loopback, LoopbackTargets) {
  for (const char* t :
       {"127.0.0.1:50051", "127.0.0.1", "127.255.0.9:1", "localhost:50051", "LocalHost:1",
        "localhost.:1", "localhost", "[::1]:50051", "[::1]", "::1", "[::ffff:127.0.0.1]:5",
        "dns:///localhost:50051", "dns:localhost:1", "dns://8.8.8.8/127.0.0.1:1",
        "dns:///[::1]:50051", "ipv4:127.0.0.1:1", "ipv4:127.0.0.1:1,127.0.0.2:2",
        "ipv4:///127.0.0.1:1", "ipv6:[::1]:1", "unix:/run/rotsync.sock",
        "unix:///run/rotsync.sock", "unix-abstract:rotsync"}) {
    EXPECT_TRUE(is_loopback_target(t)) << t;
  }
}

TEST(Loopback, OtherTargets) {
  for (const char* t :
       {"10.0.0.5:50051", "128.0.0.1:1", "0.0.0.0:50051", "rotsync.example:50051",
        "localhost.example:1", "mylocalhost:1", "[::2]:1", "[::ffff:10.0.0.1]:1",
        "dns:///rotsync.example:1", "dns://127.0.0.1/rotsync.example:1",
        "ipv4:127.0.0.1:1,10.0.0.1:1", "ipv6:[2001:db8::1]:1", "xds:///rotsync",
        "127.0.0.1:notaport", "[::1:1", "", "dns:", "ipv4:", "127.0.0.1.nip.io:1"}) {
    EXPECT_FALSE(is_loopback_target(t)) << t;
  }
}

TEST(Plaintext, NullAndInsecureCredentialsArePlaintextSslIsNot) {
  EXPECT_TRUE(internal::is_plaintext(nullptr));
  EXPECT_TRUE(internal::is_plaintext(grpc::InsecureChannelCredentials()));
  EXPECT_FALSE(internal::is_plaintext(grpc::SslCredentials(grpc::SslCredentialsOptions())));
}

TEST(CheckToken, RefusesWhatCannotBeAHeaderValueWithoutQuotingIt) {
  EXPECT_TRUE(internal::check_token(kSecret).ok());
  EXPECT_EQ(internal::check_token("").code(), absl::StatusCode::kUnauthenticated);
  const absl::Status space = internal::check_token("abc.def ghi");
  EXPECT_EQ(space.code(), absl::StatusCode::kUnauthenticated);
  EXPECT_THAT(space.message(), HasSubstr("position 7"));
  EXPECT_THAT(space.message(), Not(HasSubstr("abc")));
  const absl::Status newline = internal::check_token("abc\ndef");
  EXPECT_THAT(newline.message(), HasSubstr("position 3"));
  const absl::Status big = internal::check_token(std::string(internal::kMaxTokenBytes + 1, 'a'));
  EXPECT_EQ(big.code(), absl::StatusCode::kUnauthenticated);
  EXPECT_THAT(big.message(), HasSubstr("16385 bytes"));
  EXPECT_TRUE(internal::check_token(std::string(internal::kMaxTokenBytes, 'a')).ok());
}

TEST(StaticToken, TrimsSurroundingWhitespace) {
  const TokenSource s = static_token("  " + kSecret + "\n");
  ASSERT_TRUE(s().ok());
  EXPECT_EQ(*s(), kSecret);
  EXPECT_EQ(*s(), kSecret);
}

class TokenFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto d = TempDir::make();
    ASSERT_TRUE(d.ok()) << d.status();
    dir_.emplace(*std::move(d));
    path_ = dir_->file("token");
  }
  std::optional<TempDir> dir_;
  std::string path_;
};

TEST_F(TokenFileTest, ReadsTrimsAndFollowsRewrites) {
  ASSERT_TRUE(write_file(path_, "first.token.aaaa\n", 0600).ok());
  const TokenSource s = token_file(path_);
  ASSERT_TRUE(s().ok()) << s().status();
  EXPECT_EQ(*s(), "first.token.aaaa");
  // Replaced by rename (a new inode), as Kubernetes and careful writers do.
  ASSERT_TRUE(replace_file(path_, "second.token.bb\n", 0600).ok());
  EXPECT_EQ(*s(), "second.token.bb");
  // Rewritten in place with the same size, at once: same inode and size.
  // Still seen (by its times; where file times are coarse and come out
  // equal, because the file was modified within a second of the last read).
  ASSERT_TRUE(write_file(path_, "third..token.bb\n", 0600).ok());
  EXPECT_EQ(*s(), "third..token.bb");
  ASSERT_TRUE(write_file(path_, "forth..token.bb\n", 0600).ok());
  EXPECT_EQ(*s(), "forth..token.bb");
}

TEST_F(TokenFileTest, FollowsASymlinkSwapAsKubernetesDoes) {
  // token -> ..data/token, ..data -> v1; the update points ..data at v2.
  ASSERT_EQ(::mkdir(dir_->file("v1").c_str(), 0700), 0);
  ASSERT_EQ(::mkdir(dir_->file("v2").c_str(), 0700), 0);
  ASSERT_TRUE(write_file(dir_->file("v1/token"), "token.one", 0600).ok());
  ASSERT_TRUE(write_file(dir_->file("v2/token"), "token.two", 0600).ok());
  ASSERT_EQ(::symlink("v1", dir_->file("..data").c_str()), 0);
  ASSERT_EQ(::symlink("..data/token", path_.c_str()), 0);
  const TokenSource s = token_file(path_);
  EXPECT_EQ(*s(), "token.one");
  ASSERT_EQ(::symlink("v2", dir_->file("..data_tmp").c_str()), 0);
  ASSERT_EQ(::rename(dir_->file("..data_tmp").c_str(), dir_->file("..data").c_str()), 0);
  EXPECT_EQ(*s(), "token.two");
}

TEST_F(TokenFileTest, ErrorsNameTheFileAndTheOldTokenIsNotUsed) {
  const TokenSource missing = token_file(path_);
  EXPECT_EQ(missing().status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(missing().status().message(), HasSubstr("token file '" + path_ + "': does not exist"));

  ASSERT_TRUE(write_file(path_, " \n", 0600).ok());
  EXPECT_EQ(token_file(path_)().status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(token_file(path_)().status().message(), HasSubstr("is empty"));

  EXPECT_THAT(token_file(dir_->path())().status().message(), HasSubstr("is not a regular file"));

  ASSERT_TRUE(write_file(path_, std::string(70'000, 'a'), 0600).ok());
  EXPECT_THAT(token_file(path_)().status().message(), HasSubstr("is larger than 65536 bytes"));

  // A good read, then the file goes: an error, not the old token.
  ASSERT_TRUE(write_file(path_, kSecret, 0600).ok());
  const TokenSource s = token_file(path_);
  ASSERT_TRUE(s().ok());
  ASSERT_EQ(::unlink(path_.c_str()), 0);
  EXPECT_EQ(s().status().code(), absl::StatusCode::kNotFound);
  ASSERT_TRUE(write_file(path_, "back.again", 0600).ok());
  EXPECT_EQ(*s(), "back.again");
}

TEST_F(TokenFileTest, UnreadableIsPermissionDenied) {
  if (::geteuid() == 0) GTEST_SKIP() << "root reads files whatever their mode";
  ASSERT_TRUE(write_file(path_, kSecret, 0000).ok());
  EXPECT_EQ(token_file(path_)().status().code(), absl::StatusCode::kPermissionDenied);
}

TEST_F(TokenFileTest, ManyThreadsWhileTheFileIsReplaced) {
  ASSERT_TRUE(write_file(path_, "token.a", 0600).ok());
  const TokenSource s = token_file(path_);
  std::atomic<bool> stop{false};
  std::atomic<int> bad{0};
  std::vector<std::thread> readers;
  for (int i = 0; i < 4; ++i) {
    readers.emplace_back([&] {
      while (!stop.load()) {
        auto t = s();
        if (!t.ok() || (*t != "token.a" && *t != "token.b")) bad.fetch_add(1);
      }
    });
  }
  for (int i = 0; i < 200; ++i) {
    ASSERT_TRUE(replace_file(path_, i % 2 ? "token.a" : "token.b", 0600).ok());
  }
  stop.store(true);
  for (auto& t : readers) t.join();
  EXPECT_EQ(bad.load(), 0);
}

TEST(TlsCredentials, FileErrorsNameTheFile) {
  auto dir = TempDir::make();
  ASSERT_TRUE(dir.ok());
  TlsFiles missing;
  missing.root_ca_path = dir->file("nope.pem");
  auto r = tls_credentials(missing);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(r.status().message(), HasSubstr("root_ca_path '" + missing.root_ca_path + "'"));

  ASSERT_TRUE(write_file(dir->file("junk.pem"), "not a certificate\n", 0644).ok());
  TlsFiles junk;
  junk.root_ca_path = dir->file("junk.pem");
  EXPECT_EQ(tls_credentials(junk).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(tls_credentials(junk).status().message(), HasSubstr("no PEM block"));

  ASSERT_TRUE(write_file(dir->file("empty.pem"), "", 0644).ok());
  junk.root_ca_path = dir->file("empty.pem");
  EXPECT_THAT(tls_credentials(junk).status().message(), HasSubstr("is empty"));

  TlsFiles half;
  half.cert_chain_path = dir->file("junk.pem");
  EXPECT_EQ(tls_credentials(half).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(tls_credentials(half).status().message(), HasSubstr("private_key_path is not"));
  TlsFiles other_half;
  other_half.private_key_path = dir->file("junk.pem");
  EXPECT_THAT(tls_credentials(other_half).status().message(), HasSubstr("cert_chain_path is not"));

  // No files at all: the default roots.
  auto defaults = tls_credentials(TlsFiles{});
  ASSERT_TRUE(defaults.ok()) << defaults.status();
  EXPECT_FALSE(internal::is_plaintext(*defaults));
}

ConnectOptions with_token(TokenSource token) {
  ConnectOptions o;
  o.token = std::move(token);
  return o;
}

TEST(PlaintextToken, RefusedBeyondLoopbackUnlessAllowedOrEncrypted) {
  for (const char* address : {"10.0.0.5:50051", "rotsync.example:50051", "0.0.0.0:50051"}) {
    auto refused = Client::connect(address, with_token(static_token(kSecret)));
    ASSERT_EQ(refused.status().code(), absl::StatusCode::kFailedPrecondition) << address;
    EXPECT_THAT(refused.status().message(), HasSubstr(address));
    EXPECT_THAT(refused.status().message(), HasSubstr("allow_plaintext_token"));
    EXPECT_THAT(refused.status().message(), HasSubstr("TLS"));
    EXPECT_THAT(refused.status().message(), Not(HasSubstr(kSecret)));
  }
  // Insecure credentials named explicitly are plaintext too.
  ConnectOptions insecure = with_token(static_token(kSecret));
  insecure.credentials = grpc::InsecureChannelCredentials();
  EXPECT_EQ(Client::connect("10.0.0.5:50051", insecure).status().code(),
            absl::StatusCode::kFailedPrecondition);

  ConnectOptions allowed = with_token(static_token(kSecret));
  allowed.allow_plaintext_token = true;
  EXPECT_TRUE(Client::connect("10.0.0.5:50051", allowed).ok());
  ConnectOptions tls = with_token(static_token(kSecret));
  tls.credentials = grpc::SslCredentials(grpc::SslCredentialsOptions());
  EXPECT_TRUE(Client::connect("10.0.0.5:50051", tls).ok());
  EXPECT_TRUE(Client::connect("10.0.0.5:50051").ok());  // no token
  for (const char* address : {"127.0.0.1:50051", "localhost:50051", "[::1]:50051",
                              "unix:/tmp/rotsync.sock"}) {
    EXPECT_TRUE(Client::connect(address, with_token(static_token(kSecret))).ok()) << address;
  }
}

TEST(FromChannel, NullChannelIsInvalid) {
  EXPECT_EQ(Client::from_channel(nullptr).status().code(), absl::StatusCode::kInvalidArgument);
  auto c = Client::from_channel(grpc::CreateChannel(kLoopback, grpc::InsecureChannelCredentials()));
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->address(), "");
}

TEST(FailingTokenSource, CallsAndStreamsFailUnauthenticatedWithItsMessage) {
  std::atomic<int> calls{0};
  ConnectOptions o = with_token([&calls]() -> absl::StatusOr<std::string> {
    calls.fetch_add(1);
    return absl::NotFoundError("token file '/run/x': does not exist");
  });
  auto c = Client::connect(kLoopback, o);
  ASSERT_TRUE(c.ok()) << c.status();
  const absl::Status unary = c->get_room("r").status();
  EXPECT_EQ(unary.code(), absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(unary.message(), "token file '/run/x': does not exist");
  EXPECT_EQ(c->health().status().code(), absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(c->list_rooms().status().code(), absl::StatusCode::kUnauthenticated);

  Subscription sub = c->subscribe("r");
  EXPECT_FALSE(sub.next().has_value());
  EXPECT_EQ(sub.status().code(), absl::StatusCode::kUnauthenticated);
  sub.cancel();  // harmless on a stream that never started

  TargetPusher pusher = c->push_targets("r");
  EXPECT_FALSE(pusher.write("o", Target::quaternion(math::identity())));
  const auto finished = pusher.finish();
  EXPECT_EQ(finished.status().code(), absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(finished.status().message(), "token file '/run/x': does not exist");

  SyncStream sync = c->sync("r");
  EXPECT_FALSE(sync.push({{"o", Target::quaternion(math::identity())}}));
  EXPECT_FALSE(sync.refresh_token(kSecret));
  EXPECT_FALSE(sync.next().has_value());
  EXPECT_EQ(sync.status().code(), absl::StatusCode::kUnauthenticated);
  sync.close();

  auto cb = c->subscribe("r", {}, nullptr, [](absl::Status s) {
    EXPECT_EQ(s.code(), absl::StatusCode::kUnauthenticated);
  });
  cb->wait();
  // Once per call and per stream start.
  EXPECT_EQ(calls.load(), 7);
}

TEST(FailingTokenSource, ABadTokenIsRefusedWithoutQuotingIt) {
  auto c = Client::connect(kLoopback, with_token(static_token("secret-part one")));
  ASSERT_TRUE(c.ok());
  const absl::Status s = c->get_room("r").status();
  EXPECT_EQ(s.code(), absl::StatusCode::kUnauthenticated);
  EXPECT_THAT(s.message(), HasSubstr("position 11"));
  EXPECT_THAT(s.message(), Not(HasSubstr("secret")));
}

}  // namespace
}  // namespace rotsync::client
