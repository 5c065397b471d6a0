// The call gate through the service's handlers, over gRPC's in-process
// channel: tokens (minted with rotsync::auth's signer, verified by the
// service), roles, rooms, owners, and the per-client limits, on a simulated
// clock so that expiry and refills are exact. The process-level tests
// (tests/service/test_auth.py, test_limits.py) cover the same from Python,
// with tokens from python3-jwt.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "rotsync/v1/rotsync.grpc.pb.h"
#include "tests/server/grpc/await_subscribers.h"
#include "server/auth/authenticator.h"
#include "server/auth/key_set.h"
#include "server/auth/signer.h"
#include "server/config/server_config.h"
#include "server/core/clock.h"
#include "server/grpc/service.h"
#include "server/runtime/room_registry.h"
#include "server/runtime/tick_driver.h"

namespace rotsync::grpc_service {
namespace {

using ::grpc::StatusCode;

// Unix time of the simulated clock's start, so tokens' times line up.
constexpr std::int64_t kUnixStart = 1'700'000'000;

class TrustTest : public ::testing::Test {
 protected:
  TrustTest() {
    config_.auth_keys = "in-memory";  // authentication configured
    config_.auth_leeway = std::chrono::seconds(0);
    config_.idle_frame_interval_ms = 0;
  }

  void start() {
    auto generated = auth::generate_key(auth::Algorithm::kEdDSA, "k1");
    ASSERT_TRUE(generated.ok());
    auto signing = auth::parse_signing_jwk(generated->private_jwk);
    ASSERT_TRUE(signing.ok());
    signing_ = std::make_unique<auth::SigningKey>(std::move(*signing));
    auto jwks = auth::add_to_key_set("", generated->public_jwk);
    ASSERT_TRUE(jwks.ok());
    auto keys = auth::KeySet::parse(*jwks);
    ASSERT_TRUE(keys.ok());
    auth::AuthenticatorOptions options;
    options.verify.leeway_s = config_.auth_leeway.count();
    tokens_ = std::make_unique<auth::Authenticator>(options);
    tokens_->set_keys(*keys);

    // unix = steady + offset, with steady starting at 1 s.
    const codec::WallClock wall{kUnixStart * 1'000'000'000 - 1'000'000'000};
    service_ = std::make_unique<Service>(
        ServiceDeps{config_, registry_, clock_, wall, nullptr, nullptr, tokens_.get()});
    ::grpc::ServerBuilder builder;
    builder.RegisterService(service_->grpc_service());
    server_ = builder.BuildAndStart();
    ASSERT_TRUE(server_);
    channel_ = server_->InProcessChannel(::grpc::ChannelArguments());
    stub_ = v1::RotsyncService::NewStub(channel_);
    backend_ = token("game", auth::Role::kBackend);
  }

  void TearDown() override {
    if (service_) service_->begin_shutdown();
    if (server_) server_->Shutdown(std::chrono::system_clock::now());
  }

  std::int64_t unix_now() const {
    return kUnixStart + (clock_.now().count() - 1'000'000'000) / 1'000'000'000;
  }

  std::string token(const std::string& sub, auth::Role role, std::vector<std::string> rooms = {},
                    std::vector<std::string> own = {}, std::int64_t ttl_s = 3600) {
    auth::MintRequest r;
    r.subject = sub;
    r.role = role;
    r.rooms = std::move(rooms);
    r.own = std::move(own);
    r.now_unix_s = unix_now();
    r.ttl_s = ttl_s;
    auto t = auth::mint(*signing_, r);
    EXPECT_TRUE(t.ok()) << t.status();
    return t.ok() ? *t : std::string();
  }

  std::unique_ptr<::grpc::ClientContext> as(const std::string& tok) {
    auto ctx = std::make_unique<::grpc::ClientContext>();
    if (!tok.empty()) ctx->AddMetadata("authorization", "Bearer " + tok);
    return ctx;
  }

  ::grpc::Status create_room(const std::string& tok, const std::string& id) {
    v1::CreateRoomRequest req;
    req.set_room_id(id);
    v1::CreateRoomResponse resp;
    return stub_->CreateRoom(as(tok).get(), req, &resp);
  }

  ::grpc::Status create_object(const std::string& room, const std::string& id,
                               const std::string& owner) {
    v1::CreateObjectRequest req;
    req.set_room_id(room);
    req.set_object_id(id);
    req.set_owner(owner);
    req.set_max_speed_rad_per_s(1);
    v1::CreateObjectResponse resp;
    return stub_->CreateObject(as(backend_).get(), req, &resp);
  }

  ::grpc::Status get_room(const std::string& tok, const std::string& id) {
    v1::GetRoomRequest req;
    req.set_room_id(id);
    v1::GetRoomResponse resp;
    return stub_->GetRoom(as(tok).get(), req, &resp);
  }

  static v1::Target about_x() {
    v1::Target t;
    t.mutable_quaternion()->set_x(1);
    return t;
  }

  ::grpc::Status batch(const std::string& tok, const std::string& room,
                       const std::vector<std::string>& objects) {
    v1::BatchSetTargetsRequest req;
    req.set_room_id(room);
    for (const auto& o : objects) {
      auto* t = req.add_targets();
      t->set_object_id(o);
      *t->mutable_target() = about_x();
    }
    v1::BatchSetTargetsResponse resp;
    return stub_->BatchSetTargets(as(tok).get(), req, &resp);
  }

  bool at_rest(const std::string& room, const std::string& id) {
    v1::GetObjectRequest req;
    req.set_room_id(room);
    req.set_object_id(id);
    v1::GetObjectResponse resp;
    EXPECT_TRUE(stub_->GetObject(as(backend_).get(), req, &resp).ok());
    return resp.object().at_target() && resp.object().target().w() == 1.0f;
  }

  void tick() {
    clock_.advance(std::chrono::nanoseconds(1'000'000'000 / 60));
    driver_.run_due(clock_.now());
  }

  config::ServerConfig config_;
  core::SimulatedClock clock_{std::chrono::seconds(1)};
  runtime::RoomRegistry registry_{100};
  runtime::TickDriver driver_{registry_, clock_, nullptr};
  std::unique_ptr<auth::SigningKey> signing_;
  std::unique_ptr<auth::Authenticator> tokens_;
  std::unique_ptr<Service> service_;
  std::unique_ptr<::grpc::Server> server_;
  std::shared_ptr<::grpc::Channel> channel_;
  std::unique_ptr<v1::RotsyncService::Stub> stub_;
  std::string backend_;
};

TEST_F(TrustTest, ACallWithoutATokenIsUnauthenticated) {
  start();
  const ::grpc::Status s = get_room("", "r");
  EXPECT_EQ(s.error_code(), StatusCode::UNAUTHENTICATED);
  EXPECT_NE(s.error_message().find("no credentials"), std::string::npos) << s.error_message();
  const ::grpc::Status bad = get_room(backend_ + "x", "r");
  EXPECT_EQ(bad.error_code(), StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(bad.error_message().find(backend_), std::string::npos) << "the token echoed";
}

TEST_F(TrustTest, RolesRoomsAndOwners) {
  start();
  ASSERT_TRUE(create_room(backend_, "r1").ok());
  ASSERT_TRUE(create_room(backend_, "r2").ok());
  ASSERT_TRUE(create_object("r1", "mine", "alice").ok());
  ASSERT_TRUE(create_object("r1", "team", "red").ok());
  ASSERT_TRUE(create_object("r1", "theirs", "bob").ok());
  const std::string alice = token("alice", auth::Role::kPlayer, {"r1"}, {"red"});
  EXPECT_EQ(create_room(alice, "r3").error_code(), StatusCode::PERMISSION_DENIED);
  EXPECT_TRUE(get_room(alice, "r1").ok());
  const ::grpc::Status out = get_room(alice, "r2");
  EXPECT_EQ(out.error_code(), StatusCode::PERMISSION_DENIED);
  EXPECT_NE(out.error_message().find("'r2'"), std::string::npos) << out.error_message();
  EXPECT_TRUE(batch(alice, "r1", {"mine", "team"}).ok());
  // One foreign object: nothing of the batch applies, the index is named.
  ASSERT_TRUE(create_object("r1", "mine2", "alice").ok());
  const ::grpc::Status foreign = batch(alice, "r1", {"mine2", "theirs"});
  EXPECT_EQ(foreign.error_code(), StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(foreign.error_message().rfind("targets[1].object_id: player 'alice'", 0), 0u)
      << foreign.error_message();
  tick();
  EXPECT_TRUE(at_rest("r1", "mine2"));
  EXPECT_TRUE(at_rest("r1", "theirs"));
  EXPECT_FALSE(at_rest("r1", "mine"));
  const std::string spectator = token("eve", auth::Role::kSpectator, {"*"});
  EXPECT_TRUE(get_room(spectator, "r2").ok());
  EXPECT_EQ(batch(spectator, "r1", {"mine"}).error_code(), StatusCode::PERMISSION_DENIED);
}

TEST_F(TrustTest, ATokenIsRefusedOnceItExpiresEvenFromTheCache) {
  start();
  ASSERT_TRUE(create_room(backend_, "r").ok());
  const std::string shortlived = token("alice", auth::Role::kPlayer, {"r"}, {}, 10);
  EXPECT_TRUE(get_room(shortlived, "r").ok());  // verified and cached
  clock_.advance(std::chrono::seconds(9));
  EXPECT_TRUE(get_room(shortlived, "r").ok());  // the last second before exp
  clock_.advance(std::chrono::seconds(1));  // exp itself is past (RFC 7519 4.1.4)
  const ::grpc::Status s = get_room(shortlived, "r");
  EXPECT_EQ(s.error_code(), StatusCode::UNAUTHENTICATED);
  EXPECT_NE(s.error_message().find("expired"), std::string::npos) << s.error_message();
}

class LimitedTrustTest : public TrustTest {
 protected:
  LimitedTrustTest() {
    config_.limit_rpcs_per_s = 1;
    config_.limit_rpc_burst = 20;
    config_.limit_streams = 1;
    config_.limit_rooms = 1;
    config_.max_pending_commands_per_principal = 2;
  }
};

TEST_F(LimitedTrustTest, CallsBeyondTheBurstWaitForTheRefill) {
  start();
  const std::string alice = token("alice", auth::Role::kPlayer, {"*"});
  int ok = 0;
  ::grpc::Status last;
  for (int i = 0; i < 25 && (last = get_room(alice, "none")).error_code() !=
                                StatusCode::RESOURCE_EXHAUSTED;
       ++i) {
    ++ok;
  }
  EXPECT_EQ(ok, 20);  // the burst (NOT_FOUND answers count as calls)
  EXPECT_NE(last.error_message().find("--limit-rpcs-per-s"), std::string::npos);
  // Another principal is not affected.
  EXPECT_EQ(get_room(backend_, "none").error_code(), StatusCode::NOT_FOUND);
  clock_.advance(std::chrono::seconds(1));
  EXPECT_EQ(get_room(alice, "none").error_code(), StatusCode::NOT_FOUND);
  EXPECT_EQ(get_room(alice, "none").error_code(), StatusCode::RESOURCE_EXHAUSTED);
}

TEST_F(LimitedTrustTest, RoomsAreCountedUntilDeleted) {
  start();
  ASSERT_TRUE(create_room(backend_, "a").ok());
  EXPECT_EQ(create_room(backend_, "a").error_code(), StatusCode::RESOURCE_EXHAUSTED);
  const ::grpc::Status s = create_room(backend_, "b");
  EXPECT_EQ(s.error_code(), StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(s.error_message().find("--limit-rooms"), std::string::npos) << s.error_message();
  {
    v1::DeleteRoomRequest req;
    req.set_room_id("a");
    v1::DeleteRoomResponse resp;
    ASSERT_TRUE(stub_->DeleteRoom(as(backend_).get(), req, &resp).ok());
  }
  EXPECT_TRUE(create_room(backend_, "b").ok());
}

TEST_F(LimitedTrustTest, APrincipalHoldsOnlyItsShareOfARoomsQueue) {
  start();
  ASSERT_TRUE(create_room(backend_, "r").ok());
  for (const char* id : {"a1", "a2", "a3", "b1"}) {
    ASSERT_TRUE(create_object("r", id, id[0] == 'a' ? "alice" : "bob").ok());
  }
  const std::string alice = token("alice", auth::Role::kPlayer, {"r"});
  const std::string bob = token("bob", auth::Role::kPlayer, {"r"});
  EXPECT_TRUE(batch(alice, "r", {"a1", "a2"}).ok());
  const ::grpc::Status over = batch(alice, "r", {"a3"});
  EXPECT_EQ(over.error_code(), StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(over.error_message().find("--max-pending-commands-per-principal"), std::string::npos)
      << over.error_message();
  EXPECT_TRUE(batch(bob, "r", {"b1"}).ok());
  tick();
  EXPECT_TRUE(batch(alice, "r", {"a3"}).ok());
}

TEST_F(LimitedTrustTest, StreamsBeyondThePrincipalsLimitAreRefused) {
  start();
  ASSERT_TRUE(create_room(backend_, "r").ok());
  auto first_ctx = as(backend_);
  v1::SubscribeRequest req;
  req.set_room_id("r");
  auto first = stub_->Subscribe(first_ctx.get(), req);
  // The first stream is admitted when the server takes it; the second
  // then finds the principal's one slot in use.
  v1::SubscribeResponse frame;
  await_subscribers(registry_, "r", 1);
  tick();
  ASSERT_TRUE(first->Read(&frame));
  auto second_ctx = as(backend_);
  auto second = stub_->Subscribe(second_ctx.get(), req);
  EXPECT_FALSE(second->Read(&frame));
  const ::grpc::Status s = second->Finish();
  EXPECT_EQ(s.error_code(), StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(s.error_message().find("--limit-streams"), std::string::npos) << s.error_message();
  first_ctx->TryCancel();
  while (first->Read(&frame)) {
  }
  first->Finish();
}

}  // namespace
}  // namespace rotsync::grpc_service
