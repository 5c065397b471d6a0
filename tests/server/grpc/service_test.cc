// The service's handlers over gRPC's in-process channel: real calls through
// the generated stubs (and raw bytes through a generic stub), a simulated
// clock, and ticks run by the test (TickDriver::run_due), so every frame
// and every tick is deterministic. The process-level tests (tests/service)
// cover the same API over sockets from another language.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>

#include "rotsync/v1/rotsync.grpc.pb.h"
#include "tests/server/grpc/await_subscribers.h"
#include "server/config/server_config.h"
#include "server/core/clock.h"
#include "server/grpc/service.h"
#include "server/runtime/room_registry.h"
#include "server/runtime/tick_driver.h"

namespace rotsync::grpc_service {
namespace {

using std::chrono::milliseconds;

class ServiceTest : public ::testing::Test {
 protected:
  explicit ServiceTest(config::ServerConfig config = {}) : config_(std::move(config)) {
    config_.idle_frame_interval_ms = 0;  // a frame every tick: tests count them
  }

  void SetUp() override {
    service_ = std::make_unique<Service>(
        ServiceDeps{config_, registry_, clock_, codec::WallClock{1'700'000'000'000'000'000}, nullptr,
                    nullptr});
    ::grpc::ServerBuilder builder;
    builder.RegisterService(service_->grpc_service());
    server_ = builder.BuildAndStart();
    ASSERT_TRUE(server_);
    channel_ = server_->InProcessChannel(::grpc::ChannelArguments());
    stub_ = v1::RotsyncService::NewStub(channel_);
  }

  void TearDown() override {
    service_->begin_shutdown();
    server_->Shutdown(std::chrono::system_clock::now());
  }

  void await_subscribers(const std::string& id, std::size_t n) {
    grpc_service::await_subscribers(registry_, id, n);
  }

  // Advances the simulated clock by one 60 Hz period and runs what is due.
  void tick() {
    clock_.advance(std::chrono::nanoseconds(1'000'000'000 / 60));
    driver_.run_due(clock_.now());
  }

  ::grpc::Status create_room(const std::string& id) {
    ::grpc::ClientContext ctx;
    v1::CreateRoomRequest req;
    req.set_room_id(id);
    req.set_tick_hz(60);
    v1::CreateRoomResponse resp;
    return stub_->CreateRoom(&ctx, req, &resp);
  }

  ::grpc::Status create_object(const std::string& room, const std::string& id, double speed = 1) {
    ::grpc::ClientContext ctx;
    v1::CreateObjectRequest req;
    req.set_room_id(room);
    req.set_object_id(id);
    req.set_max_speed_rad_per_s(speed);
    v1::CreateObjectResponse resp;
    return stub_->CreateObject(&ctx, req, &resp);
  }

  v1::Object get_object(const std::string& room, const std::string& id) {
    ::grpc::ClientContext ctx;
    v1::GetObjectRequest req;
    req.set_room_id(room);
    req.set_object_id(id);
    v1::GetObjectResponse resp;
    EXPECT_TRUE(stub_->GetObject(&ctx, req, &resp).ok());
    return resp.object();
  }

  std::uint64_t last_tick(const std::string& room) {
    ::grpc::ClientContext ctx;
    v1::GetRoomRequest req;
    req.set_room_id(room);
    v1::GetRoomResponse resp;
    EXPECT_TRUE(stub_->GetRoom(&ctx, req, &resp).ok());
    return resp.room().last_tick();
  }

  // A unary call with a raw request body, through a generic stub.
  ::grpc::Status raw_call(const std::string& method, const std::string& body) {
    ::grpc::GenericStub generic(channel_);
    ::grpc::ClientContext ctx;
    ::grpc::CompletionQueue cq;
    ::grpc::Slice slice(body);
    ::grpc::ByteBuffer request(&slice, 1);
    auto call = generic.PrepareUnaryCall(&ctx, "/rotsync.v1.RotsyncService/" + method, request, &cq);
    call->StartCall();
    ::grpc::ByteBuffer response;
    ::grpc::Status status;
    call->Finish(&response, &status, reinterpret_cast<void*>(1));
    void* tag = nullptr;
    bool ok = false;
    EXPECT_TRUE(cq.Next(&tag, &ok));
    cq.Shutdown();
    while (cq.Next(&tag, &ok)) {
    }
    return status;
  }

  config::ServerConfig config_;
  core::SimulatedClock clock_{std::chrono::seconds(1)};
  runtime::RoomRegistry registry_{100};
  runtime::TickDriver driver_{registry_, clock_, nullptr};
  std::unique_ptr<Service> service_;
  std::unique_ptr<::grpc::Server> server_;
  std::shared_ptr<::grpc::Channel> channel_;
  std::unique_ptr<v1::RotsyncService::Stub> stub_;
};

v1::Target euler_degrees(double first) {
  v1::Target t;
  t.mutable_euler()->set_sequence("YXZ");
  t.mutable_euler()->set_first(first);
  t.mutable_euler()->set_unit(v1::ANGLE_UNIT_DEGREES);
  return t;
}

TEST_F(ServiceTest, RequestThatIsNotProtobufIsInvalidArgumentNamingTheField) {
  // SetTargetRequest with room_id = "a\xff": field 1, length 2.
  const std::string body("\x0a\x02\x61\xff", 4);
  const ::grpc::Status s = raw_call("SetTarget", body);
  EXPECT_EQ(s.error_code(), ::grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("the request is not a valid rotsync.v1.SetTargetRequest"),
            std::string::npos)
      << s.error_message();
  EXPECT_NE(s.error_message().find("room_id: must be valid UTF-8"), std::string::npos)
      << s.error_message();
}

TEST_F(ServiceTest, TruncatedRequestNamesWhereItIsCutOff) {
  ASSERT_TRUE(create_room("r").ok());
  // BatchSetTargetsRequest: room_id "r", then targets (field 2) declaring
  // 9 bytes with 2 present.
  const std::string body("\x0a\x01r\x12\x09\x0a\x01", 7);
  const ::grpc::Status s = raw_call("BatchSetTargets", body);
  EXPECT_EQ(s.error_code(), ::grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("field 2 (targets) declares 9 bytes"), std::string::npos)
      << s.error_message();
}

TEST_F(ServiceTest, EveryUnaryMethodExplainsAnUnparsableBody) {
  const char* methods[] = {"CreateRoom",   "GetRoom",     "ListRooms",    "DeleteRoom",
                           "CreateObject", "GetObject",   "ListObjects",  "DeleteObject",
                           "SetObjectSpeed", "SetTarget", "BatchSetTargets"};
  for (const char* m : methods) {
    // Wire type 7 does not exist.
    const ::grpc::Status s = raw_call(m, std::string("\x0f", 1));
    EXPECT_EQ(s.error_code(), ::grpc::StatusCode::INVALID_ARGUMENT) << m;
    EXPECT_NE(s.error_message().find("wire type 7"), std::string::npos) << m << ": "
                                                                        << s.error_message();
  }
}

// With no authentication configured every caller is the anonymous backend:
// a token it happens to send (ROTSYNC_TOKEN left set) is not read.
TEST_F(ServiceTest, WithoutAuthenticationATokenIsNotRead) {
  ::grpc::ClientContext ctx;
  ctx.AddMetadata("authorization", "Bearer not.a.token");
  v1::CreateRoomRequest req;
  req.set_room_id("r");
  v1::CreateRoomResponse resp;
  const ::grpc::Status s = stub_->CreateRoom(&ctx, req, &resp);
  EXPECT_TRUE(s.ok()) << s.error_message();
}

TEST_F(ServiceTest, SetTargetTakesTheBatchPathAndAnswersTheResolvedTarget) {
  ASSERT_TRUE(create_room("r").ok());
  ASSERT_TRUE(create_object("r", "a").ok());
  {
    ::grpc::ClientContext ctx;
    v1::SetTargetRequest req;
    req.set_room_id("r");
    req.set_object_id("missing");
    *req.mutable_target() = euler_degrees(90);
    v1::SetTargetResponse resp;
    const ::grpc::Status s = stub_->SetTarget(&ctx, req, &resp);
    EXPECT_EQ(s.error_code(), ::grpc::StatusCode::NOT_FOUND);
    EXPECT_EQ(s.error_message(), "object_id: object 'missing' not found in room 'r'");
  }
  {
    ::grpc::ClientContext ctx;
    v1::SetTargetRequest req;
    req.set_room_id("r");
    req.set_object_id("a");
    v1::SetTargetResponse resp;
    const ::grpc::Status s = stub_->SetTarget(&ctx, req, &resp);
    EXPECT_EQ(s.error_code(), ::grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_EQ(s.error_message(), "target: is required");
  }
  ::grpc::ClientContext ctx;
  v1::SetTargetRequest req;
  req.set_room_id("r");
  req.set_object_id("a");
  *req.mutable_target() = euler_degrees(90);
  v1::SetTargetResponse resp;
  ASSERT_TRUE(stub_->SetTarget(&ctx, req, &resp).ok());
  // 90 degrees about Y.
  EXPECT_NEAR(resp.resolved().y(), std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(resp.resolved().w(), std::sqrt(0.5), 1e-6);
  tick();
  const v1::Object o = get_object("r", "a");
  EXPECT_FALSE(o.at_target());
  EXPECT_NEAR(o.target().y(), std::sqrt(0.5), 1e-6);
  EXPECT_EQ(o.last_changed_tick(), last_tick("r"));
}

TEST_F(ServiceTest, SubscribeGetsASnapshotAtTheNextTickThenDeltas) {
  ASSERT_TRUE(create_room("r").ok());
  ASSERT_TRUE(create_object("r", "a", 100).ok());
  ::grpc::ClientContext ctx;
  v1::SubscribeRequest req;
  req.set_room_id("r");
  auto reader = stub_->Subscribe(&ctx, req);
  await_subscribers("r", 1);
  tick();  // the object's creation and the subscriber's snapshot
  v1::SubscribeResponse frame;
  ASSERT_TRUE(reader->Read(&frame));
  EXPECT_EQ(frame.frame().kind(), v1::FRAME_KIND_SNAPSHOT);
  const std::uint64_t snapshot_tick = frame.frame().tick();
  ASSERT_EQ(frame.frame().objects_size(), 1);
  EXPECT_EQ(frame.frame().objects(0).object_id(), "a");
  {
    ::grpc::ClientContext c;
    v1::BatchSetTargetsRequest b;
    b.set_room_id("r");
    auto* t = b.add_targets();
    t->set_object_id("a");
    *t->mutable_target() = euler_degrees(45);
    v1::BatchSetTargetsResponse r;
    ASSERT_TRUE(stub_->BatchSetTargets(&c, b, &r).ok());
    EXPECT_EQ(r.accepted_count(), 1u);
  }
  tick();
  ASSERT_TRUE(reader->Read(&frame));
  EXPECT_EQ(frame.frame().kind(), v1::FRAME_KIND_DELTA);
  EXPECT_EQ(frame.frame().tick(), snapshot_tick + 1);
  ASSERT_EQ(frame.frame().objects_size(), 1);
  ctx.TryCancel();
  while (reader->Read(&frame)) {
  }
  EXPECT_EQ(reader->Finish().error_code(), ::grpc::StatusCode::CANCELLED);
}

TEST_F(ServiceTest, PushTargetsCountsAcceptedAndNamesTheBadMessage) {
  ASSERT_TRUE(create_room("r").ok());
  ASSERT_TRUE(create_object("r", "a").ok());
  ::grpc::ClientContext ctx;
  v1::PushTargetsResponse resp;
  auto writer = stub_->PushTargets(&ctx, &resp);
  v1::PushTargetsRequest good;
  good.set_room_id("r");
  auto* t = good.add_targets();
  t->set_object_id("a");
  *t->mutable_target() = euler_degrees(10);
  ASSERT_TRUE(writer->Write(good));
  ASSERT_TRUE(writer->Write(good));
  writer->WritesDone();
  ASSERT_TRUE(writer->Finish().ok());
  EXPECT_EQ(resp.accepted_count(), 2u);

  ::grpc::ClientContext ctx2;
  auto writer2 = stub_->PushTargets(&ctx2, &resp);
  ASSERT_TRUE(writer2->Write(good));
  v1::PushTargetsRequest bad = good;
  bad.mutable_targets(0)->set_object_id("nope");
  writer2->Write(bad);
  writer2->WritesDone();
  const ::grpc::Status s = writer2->Finish();
  EXPECT_EQ(s.error_code(), ::grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(s.error_message(),
            "message 1: targets[0].object_id: object 'nope' not found in room 'r'");
}

TEST_F(ServiceTest, DeletingARoomEndsItsSubscriptionsWithNotFound) {
  ASSERT_TRUE(create_room("r").ok());
  ::grpc::ClientContext ctx;
  v1::SubscribeRequest req;
  req.set_room_id("r");
  auto reader = stub_->Subscribe(&ctx, req);
  await_subscribers("r", 1);
  tick();
  v1::SubscribeResponse frame;
  ASSERT_TRUE(reader->Read(&frame));
  {
    ::grpc::ClientContext c;
    v1::DeleteRoomRequest d;
    d.set_room_id("r");
    v1::DeleteRoomResponse r;
    ASSERT_TRUE(stub_->DeleteRoom(&c, d, &r).ok());
  }
  while (reader->Read(&frame)) {
  }
  const ::grpc::Status s = reader->Finish();
  EXPECT_EQ(s.error_code(), ::grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(s.error_message(), "room 'r' was deleted");
  // The id is free again.
  EXPECT_TRUE(create_room("r").ok());
}

}  // namespace
}  // namespace rotsync::grpc_service
