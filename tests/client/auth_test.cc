// rotsync::client's credentials against real rotsyncds (tests/support) with
// keys and certificates made at test time (tests/support/test_credentials.h):
// bearer tokens (EdDSA and HS256; roles; missing, expired, refused), a
// token file that changes, TLS with a root CA and a server name override,
// mTLS with a backend's client certificate, and SyncStream::refresh_token
// keeping a stream past its first token's expiry.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>
#include <grpcpp/support/channel_arguments.h>
#include <gtest/gtest.h>

#include "rotsync/client/client.h"
#include "tests/support/rotsyncd_process.h"
#include "tests/support/test_credentials.h"

namespace rotsync::client {
namespace {

using auth::Algorithm;
using rotsync::testing::backend;
using rotsync::testing::CertFiles;
using rotsync::testing::CertUse;
using rotsync::testing::player;
using rotsync::testing::RotsyncdOptions;
using rotsync::testing::RotsyncdProcess;
using rotsync::testing::spectator;
using rotsync::testing::TempDir;
using rotsync::testing::TestCa;
using rotsync::testing::TestKeys;
using rotsync::testing::unix_now;
using ::testing::HasSubstr;
using ::testing::Not;
using std::chrono::milliseconds;
using std::chrono::seconds;

// Cancels a stream after `timeout` unless the test is done with it first,
// so that a stream that never ends fails the test instead of hanging it.
class Watchdog {
 public:
  template <typename Stream>
  Watchdog(Stream& stream, milliseconds timeout)
      : thread_([this, &stream, timeout] {
          std::unique_lock lock(mutex_);
          if (!cv_.wait_for(lock, timeout, [this] { return done_; })) {
            fired_ = true;
            stream.cancel();
          }
        }) {}
  ~Watchdog() {
    {
      std::lock_guard lock(mutex_);
      done_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  bool fired() const { return fired_.load(); }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool done_ = false;
  std::atomic<bool> fired_{false};
  std::thread thread_;
};

ConnectOptions with_token(std::string token) {
  ConnectOptions o;
  o.token = static_token(std::move(token));
  o.connect_timeout = seconds(5);
  return o;
}

std::int64_t unix_seconds(std::chrono::system_clock::time_point t) {
  return std::chrono::duration_cast<seconds>(t.time_since_epoch()).count();
}

// --- bearer tokens -------------------------------------------------------------

class TokenTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto dir = TempDir::make();
    ASSERT_TRUE(dir.ok()) << dir.status();
    dir_ = new TempDir(*std::move(dir));
    auto keys = TestKeys::make(dir_->path(), {{"ed-1", Algorithm::kEdDSA},
                                              {"hs-1", Algorithm::kHS256}});
    ASSERT_TRUE(keys.ok()) << keys.status();
    keys_ = new TestKeys(*std::move(keys));
    RotsyncdOptions o;
    o.auth_keys = keys_->jwks_path();
    auto server = RotsyncdProcess::start(o);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = std::move(server).value().release();
  }
  static void TearDownTestSuite() {
    if (server_ != nullptr) {
      const rotsync::testing::ExitStatus status = server_->terminate();
      EXPECT_TRUE(status.clean()) << status.to_string() << "\n" << server_->stderr_text();
    }
    delete server_;
    delete keys_;
    delete dir_;
    server_ = nullptr;
    keys_ = nullptr;
    dir_ = nullptr;
  }
  void SetUp() override {
    ASSERT_NE(server_, nullptr);
    room_ = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  }

  std::string mint(const std::string& kid, auth::MintRequest r) {
    auto t = keys_->mint(kid, std::move(r));
    EXPECT_TRUE(t.ok()) << t.status();
    return t.ok() ? *t : std::string();
  }
  Client client_with(const std::string& token) {
    auto c = Client::connect(server_->address(), with_token(token));
    EXPECT_TRUE(c.ok()) << c.status();
    return *std::move(c);
  }
  Client backend_client() { return client_with(mint("ed-1", backend("game-1"))); }

  static TempDir* dir_;
  static TestKeys* keys_;
  static RotsyncdProcess* server_;
  std::string room_;
};

TempDir* TokenTest::dir_ = nullptr;
TestKeys* TokenTest::keys_ = nullptr;
RotsyncdProcess* TokenTest::server_ = nullptr;

TEST_F(TokenTest, EdDsaAndHs256BackendTokensAreAccepted) {
  for (const char* kid : {"ed-1", "hs-1"}) {
    SCOPED_TRACE(kid);
    const Client c = client_with(mint(kid, backend("game-1")));
    const std::string room = room_ + "-" + kid;
    auto r = c.create_room(room, 30);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_TRUE(c.get_room(room).ok());
    EXPECT_TRUE(c.delete_room(room).ok());
  }
}

TEST_F(TokenTest, FromChannelAttachesTheTokenToACallersChannel) {
  // A channel the caller made (its own arguments); the token source still
  // applies to every call and stream.
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  auto channel =
      grpc::CreateCustomChannel(server_->address(), grpc::InsecureChannelCredentials(), args);
  ConnectOptions o;
  o.token = static_token(mint("ed-1", backend("game-1")));
  o.connect_timeout = seconds(5);
  auto c = Client::from_channel(channel, o);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->address(), "");
  auto r = c->create_room(room_, 30);
  ASSERT_TRUE(r.ok()) << r.status();
  Subscription sub = c->subscribe(room_);
  Watchdog dog(sub, seconds(10));
  EXPECT_TRUE(sub.next().has_value()) << sub.status();
  sub.cancel();
  EXPECT_TRUE(c->delete_room(room_).ok());
  // Without the token the same channel is refused.
  auto bare = Client::from_channel(channel);
  ASSERT_TRUE(bare.ok());
  EXPECT_EQ(bare->list_rooms().status().code(), absl::StatusCode::kUnauthenticated);
}

TEST_F(TokenTest, RolesDecide) {
  const Client admin = backend_client();
  ASSERT_TRUE(admin.create_room(room_, 30).ok());
  ObjectCreate mine;
  mine.object_id = "mine";
  mine.owner = "alice";
  ASSERT_TRUE(admin.create_object(room_, mine).ok());
  ObjectCreate theirs;
  theirs.object_id = "theirs";
  theirs.owner = "bob";
  ASSERT_TRUE(admin.create_object(room_, theirs).ok());

  const Client alice = client_with(mint("ed-1", player("alice", {room_})));
  const absl::Status create = alice.create_room(room_ + "-2", 30).status();
  EXPECT_EQ(create.code(), absl::StatusCode::kPermissionDenied) << create;
  EXPECT_THAT(create.message(), HasSubstr("alice"));
  EXPECT_TRUE(alice.get_room(room_).ok());
  const Target t = Target::quaternion(math::identity());
  EXPECT_TRUE(alice.set_target(room_, "mine", t).ok());
  const absl::Status foreign = alice.set_target(room_, "theirs", t).status();
  EXPECT_EQ(foreign.code(), absl::StatusCode::kPermissionDenied) << foreign;
  EXPECT_THAT(foreign.message(), HasSubstr("theirs"));
  // A room outside the token.
  EXPECT_EQ(alice.get_room("elsewhere").status().code(), absl::StatusCode::kPermissionDenied);

  const Client watcher = client_with(mint("hs-1", spectator("watcher", {room_})));
  EXPECT_TRUE(watcher.get_room(room_).ok());
  EXPECT_EQ(watcher.set_target(room_, "mine", t).status().code(),
            absl::StatusCode::kPermissionDenied);
  EXPECT_TRUE(admin.delete_room(room_).ok());
}

TEST_F(TokenTest, MissingTokenIsUnauthenticated) {
  ConnectOptions o;
  o.connect_timeout = seconds(5);
  auto c = Client::connect(server_->address(), o);
  ASSERT_TRUE(c.ok()) << c.status();
  const absl::Status s = c->list_rooms().status();
  EXPECT_EQ(s.code(), absl::StatusCode::kUnauthenticated) << s;
  EXPECT_THAT(s.message(), HasSubstr("carries no credentials"));
  Subscription sub = c->subscribe("anything");
  EXPECT_FALSE(sub.next().has_value());
  EXPECT_EQ(sub.status().code(), absl::StatusCode::kUnauthenticated);
  // The health service answers without credentials, as load balancers need.
  auto health = c->health();
  ASSERT_TRUE(health.ok()) << health.status();
  EXPECT_EQ(*health, HealthStatus::kServing);
}

TEST_F(TokenTest, ExpiredAndForgedTokensAreUnauthenticated) {
  auth::MintRequest old = backend("game-1");
  old.now_unix_s = unix_now() - 7200;  // expired an hour ago, beyond any leeway
  const std::string expired = mint("ed-1", old);
  const absl::Status s = client_with(expired).list_rooms().status();
  EXPECT_EQ(s.code(), absl::StatusCode::kUnauthenticated) << s;
  EXPECT_THAT(s.message(), HasSubstr("expired"));
  EXPECT_THAT(s.message(), Not(HasSubstr(expired)));

  // A valid token with its signature's last character changed.
  std::string forged = mint("ed-1", backend("game-1"));
  forged.back() = forged.back() == 'A' ? 'Q' : 'A';
  const absl::Status bad = client_with(forged).list_rooms().status();
  EXPECT_EQ(bad.code(), absl::StatusCode::kUnauthenticated) << bad;

  // The stream forms too.
  SyncStream sync = client_with(expired).sync("r");
  EXPECT_FALSE(sync.next().has_value());
  EXPECT_EQ(sync.status().code(), absl::StatusCode::kUnauthenticated);
}

TEST_F(TokenTest, TokenFileIsReadAgainWhenItChanges) {
  const std::string path = dir_->file("token-" + room_);
  // First a spectator's token: it may read the room but not create it.
  ASSERT_TRUE(rotsync::testing::write_file(
                  path, mint("ed-1", spectator("deploy", {room_})) + "\n", 0600)
                  .ok());
  std::atomic<int> calls{0};
  const TokenSource file = token_file(path);
  ConnectOptions o;
  o.token = [&calls, file] {
    calls.fetch_add(1);
    return file();
  };
  auto c = Client::connect(server_->address(), o);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->create_room(room_, 30).status().code(), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(calls.load(), 1);

  // The deployment rotates it: a backend's token for the same subject,
  // written by rename. The next call carries the new one.
  ASSERT_TRUE(rotsync::testing::replace_file(path, mint("ed-1", backend("deploy")), 0600).ok());
  auto r = c->create_room(room_, 30);
  EXPECT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(calls.load(), 2);

  // Rewritten in place with an expired one: refused again.
  auth::MintRequest old = backend("deploy");
  old.now_unix_s = unix_now() - 7200;
  ASSERT_TRUE(rotsync::testing::write_file(path, mint("ed-1", old), 0600).ok());
  EXPECT_EQ(c->get_room(room_).status().code(), absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(calls.load(), 3);

  // Removed: the call fails before it is sent, naming the file.
  ASSERT_TRUE(rotsync::testing::replace_file(path, mint("ed-1", backend("deploy")), 0600).ok());
  EXPECT_TRUE(c->delete_room(room_).ok());
  ASSERT_EQ(::unlink(path.c_str()), 0);
  const absl::Status gone = c->get_room(room_).status();
  EXPECT_EQ(gone.code(), absl::StatusCode::kUnauthenticated);
  EXPECT_THAT(gone.message(), HasSubstr("token file '" + path + "': does not exist"));
}

// --- TLS -----------------------------------------------------------------------

class TlsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto dir = TempDir::make();
    ASSERT_TRUE(dir.ok()) << dir.status();
    dir_.emplace(*std::move(dir));
    auto ca = TestCa::make(dir_->path(), "ca");
    ASSERT_TRUE(ca.ok()) << ca.status();
    ca_.emplace(*std::move(ca));
    auto other = TestCa::make(dir_->path(), "other-ca");
    ASSERT_TRUE(other.ok()) << other.status();
    other_ca_.emplace(*std::move(other));
  }

  absl::StatusOr<std::unique_ptr<RotsyncdProcess>> start(const CertFiles& cert,
                                                         RotsyncdOptions o = {}) {
    o.tls_cert = cert.cert_path;
    o.tls_key = cert.key_path;
    return RotsyncdProcess::start(o);
  }

  ConnectOptions tls(const std::string& ca_path, const CertFiles* client_cert = nullptr) {
    TlsFiles files;
    files.root_ca_path = ca_path;
    if (client_cert != nullptr) {
      files.cert_chain_path = client_cert->cert_path;
      files.private_key_path = client_cert->key_path;
    }
    auto creds = tls_credentials(files);
    EXPECT_TRUE(creds.ok()) << creds.status();
    ConnectOptions o;
    o.credentials = creds.ok() ? *creds : nullptr;
    o.call_timeout = seconds(5);
    return o;
  }

  std::optional<TempDir> dir_;
  std::optional<TestCa> ca_;
  std::optional<TestCa> other_ca_;
};

std::string port_of(const std::string& address) { return address.substr(address.rfind(':') + 1); }

TEST_F(TlsTest, ARootCaAndTokensOverTls) {
  auto cert = ca_->issue("server", "localhost", "DNS:localhost,IP:127.0.0.1", CertUse::kServer);
  ASSERT_TRUE(cert.ok()) << cert.status();
  auto keys = TestKeys::make(dir_->path(), {{"ed", Algorithm::kEdDSA}});
  ASSERT_TRUE(keys.ok()) << keys.status();
  RotsyncdOptions so;
  so.auth_keys = keys->jwks_path();
  auto server = start(*cert, so);
  ASSERT_TRUE(server.ok()) << server.status();
  EXPECT_TRUE((*server)->tls());

  auto token = keys->mint("ed", backend("game-1"));
  ASSERT_TRUE(token.ok()) << token.status();
  for (const std::string& address :
       {(*server)->address(), "localhost:" + port_of((*server)->address())}) {
    SCOPED_TRACE(address);
    ConnectOptions o = tls(ca_->cert_path());
    o.token = static_token(*token);
    auto c = Client::connect(address, o);
    ASSERT_TRUE(c.ok()) << c.status();
    auto r = c->create_room("tls-room", 30);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_TRUE(c->delete_room("tls-room").ok());
  }
  // Plaintext to a TLS port, and TLS with a CA that did not sign the
  // server's certificate, do not get through the handshake.
  ConnectOptions plain;
  plain.token = static_token(*token);
  plain.call_timeout = seconds(5);
  auto p = Client::connect((*server)->address(), plain);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->list_rooms().status().code(), absl::StatusCode::kUnavailable);
  ConnectOptions wrong = tls(other_ca_->cert_path());
  wrong.token = static_token(*token);
  auto w = Client::connect((*server)->address(), wrong);
  ASSERT_TRUE(w.ok());
  EXPECT_EQ(w->list_rooms().status().code(), absl::StatusCode::kUnavailable);
}

TEST_F(TlsTest, TheServerNameOverrideIsTheNameChecked) {
  // A certificate for a name only: connecting by address needs the
  // override, and the override does not excuse a foreign CA.
  auto cert = ca_->issue("named", "rotsync.test", "DNS:rotsync.test", CertUse::kServer);
  ASSERT_TRUE(cert.ok()) << cert.status();
  auto server = start(*cert);
  ASSERT_TRUE(server.ok()) << server.status();

  auto by_address = Client::connect((*server)->address(), tls(ca_->cert_path()));
  ASSERT_TRUE(by_address.ok());
  EXPECT_EQ(by_address->list_rooms().status().code(), absl::StatusCode::kUnavailable);

  ConnectOptions named = tls(ca_->cert_path());
  named.tls_server_name = "rotsync.test";
  auto c = Client::connect((*server)->address(), named);
  ASSERT_TRUE(c.ok());
  auto rooms = c->list_rooms();
  EXPECT_TRUE(rooms.ok()) << rooms.status();

  ConnectOptions foreign = tls(other_ca_->cert_path());
  foreign.tls_server_name = "rotsync.test";
  auto f = Client::connect((*server)->address(), foreign);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->list_rooms().status().code(), absl::StatusCode::kUnavailable);
}

TEST_F(TlsTest, MutualTlsWithABackendCertificate) {
  auto cert = ca_->issue("server", "localhost", "DNS:localhost,IP:127.0.0.1", CertUse::kServer);
  ASSERT_TRUE(cert.ok()) << cert.status();
  auto game = ca_->issue("game-server", "game-server", "DNS:game-server", CertUse::kClient);
  ASSERT_TRUE(game.ok()) << game.status();
  auto intruder = ca_->issue("intruder", "intruder", "DNS:intruder", CertUse::kClient);
  ASSERT_TRUE(intruder.ok()) << intruder.status();
  auto forged = other_ca_->issue("forged", "game-server", "DNS:game-server", CertUse::kClient);
  ASSERT_TRUE(forged.ok()) << forged.status();
  RotsyncdOptions so;
  so.tls_client_ca = ca_->cert_path();
  so.tls_client_auth = "require";
  so.backend_principals = {"game-server"};
  auto server = start(*cert, so);
  ASSERT_TRUE(server.ok()) << server.status();

  // The backend's certificate is its credential: no token.
  auto c = Client::connect((*server)->address(), tls(ca_->cert_path(), &*game));
  ASSERT_TRUE(c.ok());
  auto r = c->create_room("mtls-room", 30);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(c->delete_room("mtls-room").ok());

  // A certificate from the CA whose name is not a backend's.
  auto i = Client::connect((*server)->address(), tls(ca_->cert_path(), &*intruder));
  ASSERT_TRUE(i.ok());
  const absl::Status refused = i->list_rooms().status();
  EXPECT_EQ(refused.code(), absl::StatusCode::kPermissionDenied) << refused;
  EXPECT_THAT(refused.message(), HasSubstr("intruder"));

  // No certificate, or one from another CA: the handshake is refused.
  auto none = Client::connect((*server)->address(), tls(ca_->cert_path()));
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->list_rooms().status().code(), absl::StatusCode::kUnavailable);
  auto f = Client::connect((*server)->address(), tls(ca_->cert_path(), &*forged));
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->list_rooms().status().code(), absl::StatusCode::kUnavailable);
}

// --- Sync token refresh ------------------------------------------------------

class RefreshTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto dir = TempDir::make();
    ASSERT_TRUE(dir.ok()) << dir.status();
    dir_.emplace(*std::move(dir));
    auto keys = TestKeys::make(dir_->path(), {{"ed", Algorithm::kEdDSA}});
    ASSERT_TRUE(keys.ok()) << keys.status();
    keys_.emplace(*std::move(keys));
    RotsyncdOptions o;
    o.auth_keys = keys_->jwks_path();
    o.auth_leeway = "0s";  // a stream ends at its token's exp, to the second
    auto server = RotsyncdProcess::start(o);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
    auto admin = Client::connect(server_->address(), with_token(mint(backend("game-1"), 3600)));
    ASSERT_TRUE(admin.ok());
    ASSERT_TRUE(admin->create_room("r", 60).ok());
    ObjectCreate o1;
    o1.object_id = "ship";
    o1.owner = "alice";
    o1.max_speed_rad_per_s = 1;
    ASSERT_TRUE(admin->create_object("r", o1).ok());
  }

  // A player token for alice in room r, valid for ttl_s from now.
  std::string mint(auth::MintRequest r, std::int64_t ttl_s) {
    r.ttl_s = ttl_s;
    auto t = keys_->mint("ed", std::move(r));
    EXPECT_TRUE(t.ok()) << t.status();
    return t.ok() ? *t : std::string();
  }
  std::string alice(std::int64_t ttl_s) { return mint(player("alice", {"r"}), ttl_s); }

  std::optional<TempDir> dir_;
  std::optional<TestKeys> keys_;
  std::unique_ptr<RotsyncdProcess> server_;
};

TEST_F(RefreshTest, ASyncStreamWithoutRefreshEndsAtItsTokensExpiry) {
  const std::int64_t exp = unix_now() + 2;
  auto c = Client::connect(server_->address(), with_token(alice(2)));
  ASSERT_TRUE(c.ok());
  SyncStream sync = c->sync("r");
  Watchdog dog(sync, seconds(20));
  std::optional<Frame> last;
  while (std::optional<Frame> f = sync.next()) last = std::move(f);
  ASSERT_FALSE(dog.fired()) << "the stream outlived its token by far";
  ASSERT_TRUE(last.has_value()) << sync.status();  // it was open and sending
  EXPECT_EQ(sync.status().code(), absl::StatusCode::kUnauthenticated) << sync.status();
  EXPECT_THAT(sync.status().message(), HasSubstr("expired"));
  EXPECT_GE(unix_now(), exp);
}

TEST_F(RefreshTest, RefreshTokenKeepsTheStreamPastTheFirstTokensExpiry) {
  const std::int64_t first_exp = unix_now() + 2;
  auto c = Client::connect(server_->address(), with_token(alice(2)));
  ASSERT_TRUE(c.ok());
  SyncStream sync = c->sync("r");
  Watchdog dog(sync, seconds(20));
  std::optional<Frame> f = sync.next();
  ASSERT_TRUE(f.has_value()) << sync.status();
  ASSERT_TRUE(sync.refresh_token(alice(60)));
  // Push a target so that frames come every tick, and read on until the
  // server's clock is well past the first token's exp (+0 s leeway).
  ASSERT_TRUE(sync.push({{"ship", Target::euler("YXZ", {179, 0, 0}, math::AngleUnit::kDegrees)}}));
  std::uint64_t frames = 0;
  while ((f = sync.next())) {
    ++frames;
    if (unix_seconds(f->server_time) >= first_exp + 2) break;
  }
  ASSERT_TRUE(f.has_value()) << "the stream ended: " << sync.status();
  EXPECT_FALSE(dog.fired());
  EXPECT_GT(frames, 1u);
  // Still a working stream: a push is accepted and the stream stays open.
  EXPECT_TRUE(sync.push({{"ship", Target::quaternion(math::identity())}}));
  EXPECT_TRUE(sync.next().has_value()) << sync.status();
  sync.cancel();
  while (sync.next()) {
  }
  EXPECT_EQ(sync.status().code(), absl::StatusCode::kCancelled) << sync.status();
}

TEST_F(RefreshTest, ATokenForAnotherPrincipalEndsTheStream) {
  auto c = Client::connect(server_->address(), with_token(alice(60)));
  ASSERT_TRUE(c.ok());
  SyncStream sync = c->sync("r");
  Watchdog dog(sync, seconds(20));
  ASSERT_TRUE(sync.next().has_value()) << sync.status();
  sync.refresh_token(mint(player("mallory", {"r"}), 60));
  while (sync.next()) {
  }
  EXPECT_FALSE(dog.fired());
  EXPECT_EQ(sync.status().code(), absl::StatusCode::kPermissionDenied) << sync.status();
  EXPECT_THAT(sync.status().message(), HasSubstr("bearer_token"));
}

}  // namespace
}  // namespace rotsync::client
