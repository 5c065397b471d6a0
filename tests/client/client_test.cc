// rotsync::client against a real rotsyncd (tests/support): every method of
// Client and of the stream objects, their errors, and the support library
// itself.
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "rotsync/client/client.h"
#include "rotsync/client/room_state.h"
#include "rotsync/math/quaternion.h"
#include "tests/support/rotsyncd_process.h"
#include "tests/support/stream_watchdog.h"

namespace rotsync::client {
namespace {

using math::AngleUnit;
using math::Quat;
using math::Vec3;
using ::testing::AnyOf;
using ::testing::HasSubstr;
using rotsync::testing::StreamWatchdog;
using testing_support = rotsync::testing::RotsyncdProcess;
using std::chrono::milliseconds;
using std::chrono::seconds;

const double kS = std::sqrt(0.5);
// The server stores float orientations.
constexpr double kFloatTol = 1e-6;

::testing::AssertionResult Near(const Quat& a, const Quat& b,
                                double tol = kFloatTol) {
  const double angle = math::angle_between(a, b);
  if (angle <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "(" << a.x << " " << a.y << " " << a.z << " " << a.w << ") vs ("
         << b.x << " " << b.y << " " << b.z << " " << b.w << "): " << angle
         << " rad apart";
}

// Reads frames until pred(frame) holds; nullopt if the stream ends first.
template <typename Stream, typename Pred>
std::optional<Frame> next_where(Stream& stream, Pred pred) {
  while (std::optional<Frame> f = stream.next()) {
    if (pred(*f)) return f;
  }
  return std::nullopt;
}

const ObjectState* find(const Frame& f, const std::string& id) {
  for (const ObjectState& s : f.objects) {
    if (s.object_id == id) return &s;
  }
  return nullptr;
}

// Builders: GCC 12 warns (-Wmissing-field-initializers) about designated
// initializers that leave members out.
struct Spec {
  ObjectCreate o;
  explicit Spec(std::string id) { o.object_id = std::move(id); }
  Spec& orientation(const Quat& q) {
    o.orientation = q;
    return *this;
  }
  Spec& speed(double s) {
    o.max_speed_rad_per_s = s;
    return *this;
  }
  Spec& owner(std::string s) {
    o.owner = std::move(s);
    return *this;
  }
  Spec& position(std::optional<Vec3> p) {
    o.position = p;
    return *this;
  }
  operator const ObjectCreate&() const { return o; }  // NOLINT: by design
};

SubscribeOptions only(std::vector<std::string> ids, std::string euler = {}) {
  SubscribeOptions s;
  s.object_ids = std::move(ids);
  s.euler_sequence = std::move(euler);
  return s;
}

SubscribeOptions euler(std::string sequence) { return only({}, std::move(sequence)); }

rotsync::testing::RotsyncdOptions server_args(std::vector<std::string> args) {
  rotsync::testing::RotsyncdOptions o;
  o.extra_args = std::move(args);
  return o;
}

ConnectOptions connect_options(milliseconds call_timeout,
                               milliseconds connect_timeout) {
  ConnectOptions o;
  o.call_timeout = call_timeout;
  o.connect_timeout = connect_timeout;
  return o;
}

class ClientTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto server = testing_support::start();
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = std::move(server).value().release();
  }
  static void TearDownTestSuite() {
    if (server_ == nullptr) return;
    const rotsync::testing::ExitStatus status = server_->terminate();
    EXPECT_TRUE(status.clean()) << status.to_string() << "\n"
                                << server_->stderr_text();
    delete server_;
    server_ = nullptr;
  }

  void SetUp() override {
    ASSERT_NE(server_, nullptr);
    auto c = Client::connect(server_->address());
    ASSERT_TRUE(c.ok()) << c.status();
    client_.emplace(*std::move(c));
    // Each test has its own room, named after it.
    room_ = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  }

  // A room at a fast tick so that tests do not wait long for frames.
  void make_room(double hz = 100) {
    auto r = client_->create_room(room_, hz);
    ASSERT_TRUE(r.ok()) << r.status();
  }
  void make_object(const std::string& id, double speed = 0,
                   std::optional<Vec3> position = std::nullopt) {
    auto o = client_->create_object(room_,
                                    Spec(id).speed(speed).position(position));
    ASSERT_TRUE(o.ok()) << o.status();
  }

  // Speeds and targets take effect at the room's next tick, and GetObject
  // shows the state as of the last tick: wait until `ticks` more have run.
  void wait_ticks(std::uint64_t ticks = 2) {
    auto r = client_->get_room(room_);
    ASSERT_TRUE(r.ok()) << r.status();
    const std::uint64_t until = r->last_tick + ticks;
    const auto deadline = std::chrono::steady_clock::now() + seconds(5);
    while (r->last_tick < until) {
      ASSERT_LT(std::chrono::steady_clock::now(), deadline)
          << "room " << room_ << " stopped ticking at " << r->last_tick;
      std::this_thread::sleep_for(milliseconds(5));
      r = client_->get_room(room_);
      ASSERT_TRUE(r.ok()) << r.status();
    }
  }

  static rotsync::testing::RotsyncdProcess* server_;
  std::optional<Client> client_;
  std::string room_;
};

rotsync::testing::RotsyncdProcess* ClientTest::server_ = nullptr;

// --- support library ----------------------------------------------------------

TEST_F(ClientTest, SupportReadsTheReadyLine) {
  EXPECT_THAT(server_->address(), HasSubstr("127.0.0.1:"));
  EXPECT_NE(server_->address(), "127.0.0.1:0");
  EXPECT_THAT(server_->metrics_address(), HasSubstr("127.0.0.1:"));
  EXPECT_GT(server_->pid(), 0);
  EXPECT_THAT(server_->ready_line(), HasSubstr("\"event\":\"ready\""));
}

// --- health --------------------------------------------------------------------

TEST_F(ClientTest, HealthIsServingForTheServerAndTheService) {
  auto whole = client_->health();
  ASSERT_TRUE(whole.ok()) << whole.status();
  EXPECT_EQ(*whole, rotsync::client::HealthStatus::kServing);
  auto service = client_->health("rotsync.v1.RotsyncService");
  ASSERT_TRUE(service.ok()) << service.status();
  EXPECT_EQ(*service, rotsync::client::HealthStatus::kServing);
  EXPECT_STREQ(rotsync::client::health_status_name(*service), "SERVING");
  EXPECT_EQ(client_->health("no.such.Service").status().code(), absl::StatusCode::kNotFound);
}

TEST(Support, BadFlagFailsWithTheServersStderr) {
  auto server = testing_support::start(server_args({"--no-such-flag"}));
  ASSERT_FALSE(server.ok());
  EXPECT_THAT(server.status().message(), HasSubstr("ended before it was ready"));
  EXPECT_THAT(server.status().message(), HasSubstr("exit status 2"));
  EXPECT_THAT(server.status().message(), HasSubstr("no-such-flag"));
}

TEST(Support, MissingBinaryFails) {
  auto server = testing_support::start([] {
    rotsync::testing::RotsyncdOptions o;
    o.binary = "/nonexistent/rotsyncd";
    return o;
  }());
  ASSERT_FALSE(server.ok());
  EXPECT_EQ(server.status().code(), absl::StatusCode::kFailedPrecondition);
}

// --- connecting ----------------------------------------------------------------

TEST(Connect, EmptyAddressIsInvalid) {
  EXPECT_EQ(Client::connect("").status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(Connect, NobodyListeningIsUnavailable) {
  // A port that was just free: bind a server, note its port, stop it.
  auto server = testing_support::start();
  ASSERT_TRUE(server.ok()) << server.status();
  const std::string address = (*server)->address();
  (*server)->terminate();
  auto c = Client::connect(address);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->get_room("x").status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(Client::connect(address, connect_options(seconds(10), milliseconds(300)))
                .status()
                .code(),
            absl::StatusCode::kUnavailable);
}

TEST(Connect, CallTimeoutGivesDeadlineExceeded) {
  auto server = testing_support::start();
  ASSERT_TRUE(server.ok()) << server.status();
  auto c = Client::connect((*server)->address(),
                           connect_options(milliseconds(300), seconds(5)));
  ASSERT_TRUE(c.ok()) << c.status();
  (*server)->pause();
  const auto status = c->list_rooms().status();
  (*server)->resume();
  EXPECT_EQ(status.code(), absl::StatusCode::kDeadlineExceeded) << status;
}

// --- rooms ----------------------------------------------------------------------

TEST_F(ClientTest, RoomLifecycle) {
  const auto before = std::chrono::system_clock::now();
  auto created = client_->create_room(room_, 30);
  ASSERT_TRUE(created.ok()) << created.status();
  EXPECT_EQ(created->room_id, room_);
  EXPECT_EQ(created->tick_hz, 30);
  EXPECT_EQ(created->object_count, 0u);
  EXPECT_EQ(created->moving_count, 0u);
  EXPECT_LE(std::chrono::abs(created->create_time - before), seconds(5));

  auto got = client_->get_room(room_);
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_EQ(got->room_id, room_);
  EXPECT_EQ(got->tick_hz, 30);
  EXPECT_EQ(got->create_time, created->create_time);

  auto again = client_->create_room(room_, 30);
  EXPECT_EQ(again.status().code(), absl::StatusCode::kAlreadyExists);

  auto all = client_->list_rooms();
  ASSERT_TRUE(all.ok()) << all.status();
  EXPECT_TRUE(std::any_of(all->begin(), all->end(),
                          [&](const Room& r) { return r.room_id == room_; }));

  EXPECT_TRUE(client_->delete_room(room_).ok());
  EXPECT_EQ(client_->get_room(room_).status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->delete_room(room_).code(), absl::StatusCode::kNotFound);
}

TEST_F(ClientTest, CreateRoomDefaultTickRate) {
  auto r = client_->create_room(room_);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_GE(r->tick_hz, 1);
  EXPECT_LE(r->tick_hz, 240);
}

TEST_F(ClientTest, CreateRoomRejectsBadInput) {
  for (double hz : {-1.0, 241.0, 1e9, std::nan("")}) {
    auto r = client_->create_room(room_, hz);
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << hz;
    EXPECT_THAT(r.status().message(), HasSubstr("tick_hz")) << hz;
  }
  auto empty = client_->create_room("", 30);
  EXPECT_EQ(empty.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(empty.status().message(), HasSubstr("room_id"));
  auto big = client_->create_room(std::string(129, 'x'), 30);
  EXPECT_EQ(big.status().code(), absl::StatusCode::kInvalidArgument);
}

TEST_F(ClientTest, ListRoomsFollowsEveryPage) {
  std::vector<std::string> ids;
  for (int i = 0; i < 5; ++i) {
    ids.push_back(room_ + "-" + std::to_string(i));
    ASSERT_TRUE(client_->create_room(ids.back(), 10).ok());
  }
  auto page = client_->list_rooms_page(2);
  ASSERT_TRUE(page.ok()) << page.status();
  EXPECT_EQ(page->items.size(), 2u);
  EXPECT_FALSE(page->next_page_token.empty());

  auto all = client_->list_rooms(2);
  ASSERT_TRUE(all.ok()) << all.status();
  std::vector<std::string> listed;
  for (const Room& r : *all) listed.push_back(r.room_id);
  EXPECT_TRUE(std::is_sorted(listed.begin(), listed.end()));
  for (const std::string& id : ids) {
    EXPECT_NE(std::find(listed.begin(), listed.end(), id), listed.end()) << id;
  }
  for (const std::string& id : ids) ASSERT_TRUE(client_->delete_room(id).ok());
}

// --- objects --------------------------------------------------------------------

TEST_F(ClientTest, ObjectLifecycle) {
  make_room();
  const Quat q = math::quat_xyzw(0, kS, 0, kS);
  auto created = client_->create_object(
      room_, Spec("ship").orientation(q).speed(2.5).owner("alice").position(
                 Vec3(1, 2, 3)));
  ASSERT_TRUE(created.ok()) << created.status();
  EXPECT_EQ(created->object_id, "ship");
  EXPECT_TRUE(Near(created->orientation, q));
  EXPECT_TRUE(Near(created->target, q));
  EXPECT_TRUE(created->at_target);
  EXPECT_EQ(created->max_speed_rad_per_s, 2.5);
  EXPECT_EQ(created->owner, "alice");
  ASSERT_TRUE(created->position.has_value());
  EXPECT_EQ(*created->position, Vec3(1, 2, 3));

  auto got = client_->get_object(room_, "ship");
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_TRUE(Near(got->orientation, q));
  EXPECT_EQ(got->owner, "alice");

  auto plain = client_->create_object(room_, Spec("rock"));
  ASSERT_TRUE(plain.ok()) << plain.status();
  EXPECT_FALSE(plain->position.has_value());
  EXPECT_TRUE(Near(plain->orientation, math::identity()));
  EXPECT_EQ(plain->max_speed_rad_per_s, 0);

  EXPECT_EQ(client_->create_object(room_, Spec("ship")).status().code(),
            absl::StatusCode::kAlreadyExists);

  auto room = client_->get_room(room_);
  ASSERT_TRUE(room.ok());
  EXPECT_EQ(room->object_count, 2u);

  EXPECT_TRUE(client_->delete_object(room_, "ship").ok());
  EXPECT_EQ(client_->get_object(room_, "ship").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->delete_object(room_, "ship").code(),
            absl::StatusCode::kNotFound);
}

TEST_F(ClientTest, ObjectsOfAnUnknownRoomAreNotFound) {
  EXPECT_EQ(client_->create_object("no-such-room", Spec("a"))
                .status()
                .code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->get_object("no-such-room", "a").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->list_objects("no-such-room").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->delete_object("no-such-room", "a").code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->set_object_speed("no-such-room", "a", 1).code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->set_target("no-such-room", "a",
                                Target::quaternion(math::identity()))
                .status()
                .code(),
            absl::StatusCode::kNotFound);
}

TEST_F(ClientTest, CreateObjectRejectsBadInput) {
  make_room();
  auto far = client_->create_object(
      room_, Spec("a").orientation(math::quat_xyzw(0, 0, 0, 2)));
  EXPECT_EQ(far.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(far.status().message(), HasSubstr("orientation"));

  auto zero = client_->create_object(
      room_, Spec("a").orientation(math::quat_xyzw(0, 0, 0, 0)));
  EXPECT_EQ(zero.status().code(), absl::StatusCode::kInvalidArgument);

  auto neg = client_->create_object(room_, Spec("a").speed(-1));
  EXPECT_EQ(neg.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(neg.status().message(), HasSubstr("max_speed_rad_per_s"));

  auto nan_pos = client_->create_object(
      room_, Spec("a").position(Vec3(0, std::nan(""), 0)));
  EXPECT_EQ(nan_pos.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(nan_pos.status().message(), HasSubstr("position"));

  auto empty = client_->create_object(room_, Spec(""));
  EXPECT_EQ(empty.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(empty.status().message(), HasSubstr("object_id"));

  // Nothing was created by the rejected requests.
  auto all = client_->list_objects(room_);
  ASSERT_TRUE(all.ok());
  EXPECT_TRUE(all->empty());

  // Near-unit quaternions are normalised, as the proto says.
  auto near = client_->create_object(
      room_, Spec("b").orientation(math::quat_xyzw(0.7, 0, 0, 0.7)));
  ASSERT_TRUE(near.ok()) << near.status();
  EXPECT_TRUE(Near(near->orientation, math::quat_xyzw(kS, 0, 0, kS)));
}

TEST_F(ClientTest, ListObjectsFollowsEveryPage) {
  make_room();
  for (const char* id : {"e", "b", "a", "d", "c"}) make_object(id);
  auto page = client_->list_objects_page(room_, 2);
  ASSERT_TRUE(page.ok()) << page.status();
  ASSERT_EQ(page->items.size(), 2u);
  EXPECT_EQ(page->items[0].object_id, "a");
  EXPECT_EQ(page->items[1].object_id, "b");
  EXPECT_FALSE(page->next_page_token.empty());

  auto all = client_->list_objects(room_, 2);
  ASSERT_TRUE(all.ok()) << all.status();
  std::vector<std::string> ids;
  for (const Object& o : *all) ids.push_back(o.object_id);
  EXPECT_EQ(ids, (std::vector<std::string>{"a", "b", "c", "d", "e"}));
}

TEST_F(ClientTest, SetObjectSpeed) {
  make_room();
  make_object("a", 1);
  EXPECT_TRUE(client_->set_object_speed(room_, "a", 4.5).ok());
  wait_ticks();
  auto got = client_->get_object(room_, "a");
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->max_speed_rad_per_s, 4.5);

  const absl::Status neg = client_->set_object_speed(room_, "a", -0.5);
  EXPECT_EQ(neg.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(neg.message(), HasSubstr("max_speed_rad_per_s"));
  EXPECT_EQ(client_->set_object_speed(room_, "a", INFINITY).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(client_->set_object_speed(room_, "zz", 1).code(),
            absl::StatusCode::kNotFound);
  wait_ticks();
  got = client_->get_object(room_, "a");
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->max_speed_rad_per_s, 4.5);
}

// --- targets --------------------------------------------------------------------

TEST_F(ClientTest, SetTargetResolvesEveryForm) {
  make_room();
  make_object("a", 1, Vec3(0, 0, 0));
  const Quat y90 = math::quat_xyzw(0, kS, 0, kS);
  struct Case {
    const char* name;
    Target target;
    Quat expected;
  };
  const std::vector<Case> cases = {
      {"quaternion", Target::quaternion(y90), y90},
      {"euler YXZ degrees", Target::euler("YXZ", Vec3(90, 0, 0), AngleUnit::kDegrees),
       y90},
      {"euler xyz radians",
       Target::euler("xyz", Vec3(0, math::kPi / 2, 0), AngleUnit::kRadians), y90},
      {"axis-angle", Target::axis_angle(Vec3(0, 5, 0), 90, AngleUnit::kDegrees),
       y90},
      {"relative world",
       Target::relative(Rotation::axis_angle(Vec3(0, 1, 0), math::kPi / 2,
                                             AngleUnit::kRadians),
                        RelativeFrame::kWorld),
       y90},
      {"relative local quaternion", Target::relative(y90, RelativeFrame::kLocal),
       y90},
      // +Z forward turned to +X: 90 degrees about +Y.
      {"look-at direction", Target::look_at_direction(Vec3(1, 0, 0)), y90},
      // -Z forward turned to +X: -90 degrees about +Y.
      {"look-at direction -Z",
       Target::look_at_direction(Vec3(2, 0, 0), Vec3(0, 1, 0),
                                 math::Forward::kMinusZ),
       math::quat_xyzw(0, -kS, 0, kS)},
      {"look-at point", Target::look_at_point(Vec3(5, 0, 0)), y90},
      {"snapped", Target::quaternion(y90).snap(), y90},
  };
  for (const Case& c : cases) {
    auto q = client_->set_target(room_, "a", c.target);
    ASSERT_TRUE(q.ok()) << c.name << ": " << q.status();
    EXPECT_TRUE(Near(*q, c.expected)) << c.name;
  }
}

TEST_F(ClientTest, SetTargetRejectsBadInput) {
  make_room();
  make_object("a", 1);  // no position
  struct Case {
    const char* name;
    Target target;
    const char* field;  // the message names it
  };
  const std::vector<Case> cases = {
      {"far quaternion", Target::quaternion(math::quat_xyzw(0, 0, 0, 3)),
       "quaternion"},
      {"nan quaternion", Target::quaternion(math::quat_xyzw(0, std::nan(""), 0, 1)),
       "quaternion"},
      {"bad sequence", Target::euler("XXY", Vec3(0, 0, 0), AngleUnit::kDegrees),
       "sequence"},
      {"zero axis", Target::axis_angle(Vec3(0, 0, 0), 1, AngleUnit::kRadians),
       "axis"},
      {"infinite angle",
       Target::axis_angle(Vec3(1, 0, 0), INFINITY, AngleUnit::kRadians), "angle"},
      {"zero direction", Target::look_at_direction(Vec3(0, 0, 0)), "direction"},
      {"zero up", Target::look_at_direction(Vec3(1, 0, 0), Vec3(0, 0, 0)), "up"},
  };
  for (const Case& c : cases) {
    auto q = client_->set_target(room_, "a", c.target);
    EXPECT_EQ(q.status().code(), absl::StatusCode::kInvalidArgument) << c.name;
    EXPECT_THAT(q.status().message(), HasSubstr(c.field)) << c.name;
  }
  // Look-at-point needs a position.
  auto no_pos = client_->set_target(room_, "a", Target::look_at_point(Vec3(1, 0, 0)));
  EXPECT_THAT(no_pos.status().code(),
              AnyOf(absl::StatusCode::kInvalidArgument,
                    absl::StatusCode::kFailedPrecondition))
      << no_pos.status();
  EXPECT_EQ(client_->set_target(room_, "zz", Target::quaternion(math::identity()))
                .status()
                .code(),
            absl::StatusCode::kNotFound);
  // Nothing changed.
  wait_ticks();
  auto got = client_->get_object(room_, "a");
  ASSERT_TRUE(got.ok());
  EXPECT_TRUE(Near(got->target, math::identity()));
}

TEST_F(ClientTest, BatchSetTargetsIsAllOrNothing) {
  make_room();
  make_object("a");
  make_object("b");
  const Quat x90 = math::quat_xyzw(kS, 0, 0, kS);
  auto n = client_->batch_set_targets(
      room_, {{"a", Target::quaternion(x90)},
              {"b", Target::euler("YXZ", Vec3(0, 90, 0), AngleUnit::kDegrees)}});
  ASSERT_TRUE(n.ok()) << n.status();
  EXPECT_EQ(*n, 2u);
  wait_ticks();
  auto a = client_->get_object(room_, "a");
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(Near(a->target, x90));

  auto bad = client_->batch_set_targets(
      room_, {{"a", Target::quaternion(math::identity())},
              {"b", Target::axis_angle(Vec3(0, 0, 0), 1, AngleUnit::kRadians)}});
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(bad.status().message(), HasSubstr("1"));  // the entry's index
  wait_ticks();
  a = client_->get_object(room_, "a");
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(Near(a->target, x90)) << "a rejected batch changed a target";

  auto unknown = client_->batch_set_targets(
      room_, {{"zz", Target::quaternion(math::identity())}});
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kNotFound);
}

TEST_F(ClientTest, PushTargetsCountsAcceptedTargets) {
  make_room();
  make_object("a");
  make_object("b");
  TargetPusher pusher = client_->push_targets(room_);
  for (int i = 1; i <= 10; ++i) {
    ASSERT_TRUE(pusher.write(
        {{"a", Target::axis_angle(Vec3(0, 1, 0), 9.0 * i, AngleUnit::kDegrees)},
         {"b", Target::axis_angle(Vec3(1, 0, 0), 9.0 * i, AngleUnit::kDegrees)}}));
  }
  ASSERT_TRUE(pusher.write("a", Target::quaternion(math::quat_xyzw(0, 0, kS, kS))));
  auto n = pusher.finish();
  ASSERT_TRUE(n.ok()) << n.status();
  EXPECT_EQ(*n, 21u);
  EXPECT_EQ(pusher.finish().status().code(),
            absl::StatusCode::kFailedPrecondition);
  wait_ticks();
  auto a = client_->get_object(room_, "a");
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(Near(a->target, math::quat_xyzw(0, 0, kS, kS)));
  auto b = client_->get_object(room_, "b");
  ASSERT_TRUE(b.ok());
  EXPECT_TRUE(Near(b->target, math::quat_xyzw(kS, 0, 0, kS)));
}

TEST_F(ClientTest, PushTargetsStopsAtABadTargetAndKeepsTheEarlierOnes) {
  make_room();
  make_object("a");
  const Quat z90 = math::quat_xyzw(0, 0, kS, kS);
  TargetPusher pusher = client_->push_targets(room_);
  ASSERT_TRUE(pusher.write("a", Target::quaternion(z90)));
  pusher.write("a", Target::quaternion(math::quat_xyzw(0, 0, 0, 0)));
  // Further writes may or may not still succeed locally; the server has
  // ended the stream.
  pusher.write("a", Target::quaternion(math::identity()));
  auto n = pusher.finish();
  EXPECT_EQ(n.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(n.status().message(), HasSubstr("1"));  // the message's index
  wait_ticks();
  auto a = client_->get_object(room_, "a");
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(Near(a->target, z90));
}

TEST_F(ClientTest, DestroyingAnUnfinishedPusherCancels) {
  make_room();
  make_object("a");
  {
    TargetPusher pusher = client_->push_targets(room_);
    ASSERT_TRUE(pusher.write("a", Target::quaternion(math::identity())));
  }
  // The server is still fine.
  EXPECT_TRUE(client_->get_object(room_, "a").ok());
}

// --- frames ---------------------------------------------------------------------

TEST_F(ClientTest, SubscribeSnapshotThenDeltas) {
  make_room();
  make_object("a", 1);
  make_object("b", 1);
  Subscription sub = client_->subscribe(room_);
  StreamWatchdog dog(sub, seconds(10));
  std::optional<Frame> first = sub.next();
  ASSERT_TRUE(first.has_value()) << sub.status();
  EXPECT_EQ(first->kind, FrameKind::kSnapshot);
  EXPECT_EQ(first->room_id, room_);
  ASSERT_EQ(first->objects.size(), 2u);
  EXPECT_NE(find(*first, "a"), nullptr);
  EXPECT_NE(find(*first, "b"), nullptr);
  EXPECT_LE(std::chrono::abs(first->server_time - std::chrono::system_clock::now()),
            seconds(5));

  const Quat y90 = math::quat_xyzw(0, kS, 0, kS);
  ASSERT_TRUE(client_->set_target(room_, "a", Target::quaternion(y90).snap()).ok());
  auto delta = next_where(sub, [](const Frame& f) { return find(f, "a"); });
  ASSERT_TRUE(delta.has_value()) << sub.status();
  EXPECT_NE(delta->kind, FrameKind::kSnapshot);
  EXPECT_GT(delta->tick, first->tick);
  const ObjectState* a = find(*delta, "a");
  ASSERT_NE(a, nullptr);
  EXPECT_TRUE(Near(a->orientation, y90));
  EXPECT_EQ(find(*delta, "b"), nullptr) << "b did not change";

  // Created and deleted objects show up.
  make_object("c");
  auto created = next_where(sub, [](const Frame& f) { return find(f, "c"); });
  ASSERT_TRUE(created.has_value()) << sub.status();
  ASSERT_TRUE(client_->delete_object(room_, "b").ok());
  auto removed = next_where(sub, [](const Frame& f) {
    return std::find(f.removed_object_ids.begin(), f.removed_object_ids.end(),
                     "b") != f.removed_object_ids.end();
  });
  ASSERT_TRUE(removed.has_value()) << sub.status();

  sub.cancel();
  EXPECT_FALSE(next_where(sub, [](const Frame&) { return false; }).has_value());
  EXPECT_EQ(sub.status().code(), absl::StatusCode::kCancelled);
  EXPECT_FALSE(dog.fired());
}

TEST_F(ClientTest, SubscribeTurnsAtMostMaxSpeedPerTick) {
  const double hz = 50;
  const double speed = math::kPi;  // 180 degrees per second
  make_room(hz);
  make_object("a", speed);
  Subscription sub = client_->subscribe(room_, only({"a"}));
  StreamWatchdog dog(sub, seconds(10));
  auto snap = sub.next();
  ASSERT_TRUE(snap.has_value()) << sub.status();
  const Quat target = math::quat_xyzw(0, kS, 0, kS);  // 90 degrees: 0.5 s
  ASSERT_TRUE(client_->set_target(room_, "a", Target::quaternion(target)).ok());
  Quat last = math::identity();
  std::uint64_t last_tick = snap->tick;
  int frames = 0;
  while (!Near(last, target, 1e-5)) {
    auto f = sub.next();
    ASSERT_TRUE(f.has_value()) << sub.status();
    const ObjectState* a = find(*f, "a");
    if (a == nullptr) continue;
    const double step = math::angle_between(last, a->orientation);
    const double ticks = static_cast<double>(f->tick - last_tick);
    EXPECT_LE(step, speed / hz * ticks + 1e-5) << "tick " << f->tick;
    last = a->orientation;
    last_tick = f->tick;
    ++frames;
  }
  EXPECT_GE(frames, 10);  // 0.5 s at 50 Hz is ~25 ticks, not one jump
  auto obj = client_->get_object(room_, "a");
  ASSERT_TRUE(obj.ok());
  EXPECT_TRUE(obj->at_target);
}

// COMPACT frames decode to the same objects as PROTO frames of the same
// ticks, within the bound the frames state; a frame interval sends frames
// at its multiples only; a PROTO stream resumes from a tick it held.
TEST_F(ClientTest, CompactFramesIntervalsAndResume) {
  make_room(100);
  for (int i = 0; i < 20; ++i) make_object("o" + std::to_string(i), 2.0);
  Subscription proto = client_->subscribe(room_);
  SubscribeOptions compact_options;
  compact_options.encoding = FrameEncoding::kCompact;
  compact_options.frame_interval_ticks = 3;
  Subscription compact = client_->subscribe(room_, compact_options);
  StreamWatchdog dog_p(proto, seconds(20));
  StreamWatchdog dog_c(compact, seconds(20));
  TargetList targets;
  for (int i = 0; i < 20; ++i) {
    targets.push_back({"o" + std::to_string(i), Target::axis_angle(Vec3(0, 1, 0), 1.0 + 0.1 * i,
                                                                   math::AngleUnit::kRadians)});
  }
  ASSERT_TRUE(client_->batch_set_targets(room_, targets).ok());

  std::map<std::uint64_t, RoomState> by_tick;  // the PROTO stream's state after each tick
  RoomState p, c;
  int compared = 0;
  for (int frames = 0; frames < 400 && compared < 15; ++frames) {
    auto cf = compact.next();
    ASSERT_TRUE(cf.has_value()) << compact.status();
    EXPECT_GT(cf->max_error_deg, 0);
    if (cf->kind != FrameKind::kSnapshot) {
      EXPECT_EQ(cf->tick % 3, 0u) << cf->tick;
    }
    c.apply(*cf);
    while (p.tick() < cf->tick) {
      auto pf = proto.next();
      ASSERT_TRUE(pf.has_value()) << proto.status();
      p.apply(*pf);
      by_tick[p.tick()] = p;
    }
    const auto same = by_tick.find(cf->tick);
    if (same == by_tick.end() || !c.has_snapshot()) continue;
    ASSERT_EQ(same->second.size(), c.size());
    for (const auto& [id, state] : same->second.objects()) {
      const ObjectState* mine = c.find(id);
      ASSERT_NE(mine, nullptr) << id;
      EXPECT_LE(math::angle_between(mine->orientation, state.orientation) * 180 / math::kPi,
                cf->max_error_deg + 1e-9)
          << id << " tick " << cf->tick;
    }
    ++compared;
  }
  EXPECT_GE(compared, 15);

  // Resume: a new PROTO stream from the last frame the old one applied
  // (its tick and server time), while the room goes on turning.
  auto f = proto.next();
  ASSERT_TRUE(f.has_value()) << proto.status();
  p.apply(*f);
  SubscribeOptions resume;
  resume.resume_from_tick = f->tick;
  resume.resume_tick_time = f->server_time;
  Subscription resumed = client_->subscribe(room_, resume);
  StreamWatchdog dog_r(resumed, seconds(10));
  auto first = resumed.next();
  ASSERT_TRUE(first.has_value()) << resumed.status();
  EXPECT_EQ(first->kind, FrameKind::kCoalesced);
  RoomState r = p;
  r.apply(*first);
  EXPECT_EQ(r.size(), 20u);
  // A resume with a time the room never had starts over with a snapshot.
  resume.resume_tick_time += std::chrono::nanoseconds(1);
  Subscription stranger = client_->subscribe(room_, resume);
  StreamWatchdog dog_s(stranger, seconds(10));
  auto snap = stranger.next();
  ASSERT_TRUE(snap.has_value()) << stranger.status();
  EXPECT_EQ(snap->kind, FrameKind::kSnapshot);
  EXPECT_EQ(snap->objects.size(), 20u);
  // COMPACT: a resume needs the old stream's index table, checked before
  // any call ...
  SubscribeOptions tableless = compact_options;
  tableless.resume_from_tick = f->tick;
  tableless.resume_tick_time = f->server_time;
  Subscription refused = client_->subscribe(room_, tableless);
  EXPECT_FALSE(refused.next().has_value());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(refused.status().message().find("resume_compact_table"), std::string::npos);
  // ... and with it, the old COMPACT stream's state continues: take its
  // last frame, delete one object and create one (which takes the freed
  // index), then resume.
  auto last = compact.next();
  ASSERT_TRUE(last.has_value()) << compact.status();
  c.apply(*last);
  const CompactIndexTable table = compact.compact_table();
  compact.cancel();
  ASSERT_TRUE(client_->delete_object(room_, "o3").ok());
  make_object("fresh", 0);
  wait_ticks(4);
  SubscribeOptions resume_compact = compact_options;
  resume_compact.resume_from_tick = last->tick;
  resume_compact.resume_tick_time = last->server_time;
  resume_compact.resume_compact_table = table;
  Subscription again = client_->subscribe(room_, resume_compact);
  StreamWatchdog dog_a(again, seconds(10));
  auto catch_up = again.next();
  ASSERT_TRUE(catch_up.has_value()) << again.status();
  EXPECT_EQ(catch_up->kind, FrameKind::kCoalesced);
  c.apply(*catch_up);
  EXPECT_EQ(c.find("o3"), nullptr);
  EXPECT_NE(c.find("fresh"), nullptr);
  EXPECT_EQ(c.size(), 20u);
  // The same objects as a fresh snapshot.
  Subscription fresh = client_->subscribe(room_);
  auto snapshot = fresh.next();
  ASSERT_TRUE(snapshot.has_value()) << fresh.status();
  RoomState truth;
  truth.apply(*snapshot);
  ASSERT_EQ(truth.size(), c.size());
  for (const auto& [id, state] : truth.objects()) ASSERT_NE(c.find(id), nullptr) << id;
}

TEST_F(ClientTest, SubscribeFiltersAndEuler) {
  make_room();
  make_object("a");
  make_object("b");
  ASSERT_TRUE(client_
                  ->set_target(room_, "a",
                               Target::euler("YXZ", Vec3(90, 0, 0),
                                             AngleUnit::kDegrees)
                                   .snap())
                  .ok());
  Subscription sub =
      client_->subscribe(room_, only({"a"}, "YXZ"));
  StreamWatchdog dog(sub, seconds(10));
  auto f = next_where(sub, [](const Frame& fr) {
    const ObjectState* a = find(fr, "a");
    return a && a->euler && std::abs(a->euler->angles_deg.x - 90) < 1e-3;
  });
  ASSERT_TRUE(f.has_value()) << sub.status();
  EXPECT_EQ(find(*f, "b"), nullptr);
  const ObjectState* a = find(*f, "a");
  ASSERT_NE(a, nullptr);
  ASSERT_TRUE(a->euler.has_value());
  const EulerReading& e = *a->euler;
  EXPECT_EQ(e.sequence, "YXZ");
  EXPECT_NEAR(e.angles_deg.y, 0, 1e-3);
  EXPECT_NEAR(e.angles_deg.z, 0, 1e-3);
  EXPECT_FALSE(e.gimbal_lock);
}

TEST_F(ClientTest, SubscribeErrors) {
  Subscription unknown = client_->subscribe("no-such-room");
  EXPECT_FALSE(unknown.next().has_value());
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kNotFound);

  make_room();
  Subscription bad = client_->subscribe(room_, euler("QQQ"));
  EXPECT_FALSE(next_where(bad, [](const Frame&) { return false; }).has_value());
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(bad.status().message(), HasSubstr("euler_sequence"));
}

TEST_F(ClientTest, DeletingTheRoomEndsSubscriptionsWithNotFound) {
  make_room();
  make_object("a");
  Subscription sub = client_->subscribe(room_);
  StreamWatchdog dog(sub, seconds(10));
  ASSERT_TRUE(sub.next().has_value()) << sub.status();
  ASSERT_TRUE(client_->delete_room(room_).ok());
  EXPECT_FALSE(next_where(sub, [](const Frame&) { return false; }).has_value());
  EXPECT_EQ(sub.status().code(), absl::StatusCode::kNotFound) << sub.status();
  EXPECT_FALSE(dog.fired());
}

TEST_F(ClientTest, CallbackSubscriptionRunsOnItsOwnThread) {
  make_room();
  make_object("a");
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<Frame> frames;
  std::optional<absl::Status> done;
  std::thread::id callback_thread;
  const std::thread::id test_thread = std::this_thread::get_id();
  auto sub = client_->subscribe(
      room_, {},
      [&](Frame f) {
        std::lock_guard lock(mutex);
        callback_thread = std::this_thread::get_id();
        frames.push_back(std::move(f));
        cv.notify_all();
      },
      [&](absl::Status s) {
        std::lock_guard lock(mutex);
        done = s;
        cv.notify_all();
      });
  {
    std::unique_lock lock(mutex);
    ASSERT_TRUE(cv.wait_for(lock, seconds(10), [&] { return !frames.empty() || done; }));
    ASSERT_FALSE(frames.empty()) << (done ? done->ToString() : "");
    EXPECT_EQ(frames[0].kind, FrameKind::kSnapshot);
    EXPECT_NE(callback_thread, test_thread);
  }
  EXPECT_FALSE(sub->done());
  sub->cancel();
  sub->wait();
  EXPECT_TRUE(sub->done());
  std::lock_guard lock(mutex);
  ASSERT_TRUE(done.has_value());
  EXPECT_EQ(done->code(), absl::StatusCode::kCancelled);
}

TEST_F(ClientTest, CallbackSubscriptionDestructorCancelsAndJoins) {
  make_room();
  std::atomic<int> done_calls{0};
  {
    auto sub = client_->subscribe(room_, {}, [](Frame) {},
                                  [&](absl::Status) { ++done_calls; });
  }
  EXPECT_EQ(done_calls.load(), 1);
}

TEST_F(ClientTest, CallbackSubscriptionMayBeDestroyedFromItsCallback) {
  make_room();
  std::mutex mutex;
  std::condition_variable cv;
  bool done = false;
  std::unique_ptr<CallbackSubscription> sub;
  std::unique_lock lock(mutex);
  sub = client_->subscribe(
      room_, {},
      [&](Frame) {
        std::lock_guard l(mutex);
        sub.reset();  // cancels; the thread finishes on its own
      },
      [&](absl::Status) {
        std::lock_guard l(mutex);
        done = true;
        cv.notify_all();
      });
  EXPECT_TRUE(cv.wait_for(lock, seconds(10), [&] { return done; }));
}

TEST_F(ClientTest, SyncPushesAndReads) {
  make_room();
  make_object("a");
  make_object("b");
  SyncStream stream = client_->sync(room_, euler("xyz"));
  StreamWatchdog dog(stream, seconds(10));
  auto first = stream.next();
  ASSERT_TRUE(first.has_value()) << stream.status();
  EXPECT_EQ(first->kind, FrameKind::kSnapshot);
  EXPECT_EQ(first->objects.size(), 2u);

  const Quat x90 = math::quat_xyzw(kS, 0, 0, kS);
  ASSERT_TRUE(stream.push({{"a", Target::quaternion(x90).snap()}}));
  auto f = next_where(stream, [&](const Frame& fr) {
    const ObjectState* a = find(fr, "a");
    return a && Near(a->orientation, x90);
  });
  ASSERT_TRUE(f.has_value()) << stream.status();
  const ObjectState* a = find(*f, "a");
  ASSERT_NE(a, nullptr);
  ASSERT_TRUE(a->euler.has_value());
  EXPECT_NEAR(a->euler->angles_deg.x, 90, 1e-3);

  // A push from another thread while this one reads.
  std::thread pusher([&] {
    stream.push({{"b", Target::axis_angle(Vec3(0, 0, 1), 90, AngleUnit::kDegrees)
                           .snap()}});
  });
  auto g = next_where(stream, [](const Frame& fr) { return find(fr, "b"); });
  pusher.join();
  ASSERT_TRUE(g.has_value()) << stream.status();
  const ObjectState* b = find(*g, "b");
  ASSERT_NE(b, nullptr);
  EXPECT_TRUE(Near(b->orientation, math::quat_xyzw(0, 0, kS, kS)));

  stream.close();
  EXPECT_FALSE(stream.push({{"a", Target::quaternion(math::identity())}}));
  stream.cancel();
  EXPECT_FALSE(next_where(stream, [](const Frame&) { return false; }).has_value());
  EXPECT_EQ(stream.status().code(), absl::StatusCode::kCancelled);
}

TEST_F(ClientTest, SyncEndsOnABadTarget) {
  make_room();
  make_object("a");
  SyncStream stream = client_->sync(room_);
  StreamWatchdog dog(stream, seconds(10));
  ASSERT_TRUE(stream.next().has_value()) << stream.status();
  stream.push({{"a", Target::axis_angle(Vec3(0, 0, 0), 1, AngleUnit::kRadians)}});
  EXPECT_FALSE(next_where(stream, [](const Frame&) { return false; }).has_value());
  EXPECT_EQ(stream.status().code(), absl::StatusCode::kInvalidArgument)
      << stream.status();
  EXPECT_THAT(stream.status().message(), HasSubstr("axis"));
  EXPECT_FALSE(dog.fired());
}

TEST_F(ClientTest, SyncToAnUnknownRoomIsNotFound) {
  SyncStream stream = client_->sync("no-such-room");
  EXPECT_FALSE(stream.next().has_value());
  EXPECT_EQ(stream.status().code(), absl::StatusCode::kNotFound);
}

TEST_F(ClientTest, ClientCopiesShareTheChannelAcrossThreads) {
  make_room();
  std::vector<std::thread> threads;
  std::atomic<int> ok{0};
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t, copy = *client_] {
      for (int i = 0; i < 10; ++i) {
        if (copy.create_object(
                room_, Spec(std::to_string(t) + "-" + std::to_string(i)))
                .ok()) {
          ++ok;
        }
      }
    });
  }
  for (std::thread& th : threads) th.join();
  EXPECT_EQ(ok.load(), 40);
  auto all = client_->list_objects(room_, 7);
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->size(), 40u);
}

// --- shutdown -------------------------------------------------------------------

TEST(Shutdown, SigtermEndsStreamsWithUnavailableAndExitsCleanly) {
  auto server = testing_support::start();
  ASSERT_TRUE(server.ok()) << server.status();
  auto c = Client::connect((*server)->address());
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(c->create_room("r", 30).ok());
  Subscription sub = c->subscribe("r");
  StreamWatchdog dog(sub, seconds(15));
  ASSERT_TRUE(sub.next().has_value()) << sub.status();
  // A subscriber reads all the time (one that does not was seen to hold
  // the server's shutdown for its whole grace period).
  std::chrono::steady_clock::time_point ended;
  std::thread reader([&] {
    while (sub.next()) {
    }
    ended = std::chrono::steady_clock::now();
  });
  const auto start = std::chrono::steady_clock::now();
  const rotsync::testing::ExitStatus status = (*server)->terminate();
  const auto took = std::chrono::steady_clock::now() - start;
  reader.join();
  // The stream itself must end at once, whatever the process does after.
  EXPECT_LT(ended - start, seconds(2)) << "the stream outlived the shutdown";
  EXPECT_TRUE(status.clean()) << status.to_string() << "\n"
                              << (*server)->stderr_text();
  // Not asserted: rotsyncd sometimes waits for its whole grace period
  // (5 s) here although the stream has ended; kept visible in the XML.
  ::testing::Test::RecordProperty(
      "terminate_ms",
      static_cast<int>(
          std::chrono::duration_cast<milliseconds>(took).count()));
  EXPECT_EQ(sub.status().code(), absl::StatusCode::kUnavailable) << sub.status();
  EXPECT_FALSE(dog.fired());
  EXPECT_EQ(c->get_room("r").status().code(), absl::StatusCode::kUnavailable);
}

}  // namespace
}  // namespace rotsync::client
