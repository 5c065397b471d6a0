// The seeds of the fuzz corpora, made from real messages: tokens minted by
// rotsync::auth, requests built as clients build them and serialised by
// protobuf, config files written from the settings table, frames encoded by
// the server's own FrameEncoder from a ticking room. Each file is the
// input of its target (its first byte the target's control byte; see each
// *_fuzzer.cc).
//
//   rotsync_fuzz_seeds OUT_DIR      writes OUT_DIR/{token,request,settings,frame}/seed-*
//
// scripts/fuzz --seeds merges them into tests/fuzz/corpus (libFuzzer's
// -merge=1 keeps those that add coverage); ctest runs each target on a
// fresh set (fuzz.seeds.*), so that the seeds keep up with the API.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rotsync/math/euler.h"
#include "rotsync/v1/rotsync.pb.h"
#include "server/auth/base64url.h"
#include "server/auth/signer.h"
#include "rotsync/wire/segments.h"
#include "server/codec/compact_frame_encoder.h"
#include "server/codec/segments_frame_encoder.h"
#include "server/codec/frame_encoder.h"
#include "server/codec/model_codec.h"
#include "server/config/settings_table.h"
#include "server/core/room.h"
#include "server/rotsyncd/settings.h"
#include "tests/fuzz/request_types.h"
#include "tests/fuzz/token_keys.h"

namespace {

using namespace rotsync;
namespace fs = std::filesystem;

class Writer {
 public:
  Writer(fs::path dir) : dir_(std::move(dir)) { fs::create_directories(dir_); }
  void put(const std::string& name, std::uint8_t control, std::string_view body) {
    std::ofstream out(dir_ / ("seed-" + name), std::ios::binary | std::ios::trunc);
    out.put(static_cast<char>(control));
    out.write(body.data(), static_cast<std::streamsize>(body.size()));
    if (!out) {
      std::fprintf(stderr, "cannot write %s\n", (dir_ / name).c_str());
      std::exit(1);
    }
    ++count_;
  }
  std::size_t count() const { return count_; }

 private:
  fs::path dir_;
  std::size_t count_ = 0;
};

// --- tokens ---

std::string mint(const auth::SigningKey& key, auth::Role role, std::vector<std::string> rooms,
                 std::vector<std::string> own, std::string issuer = "rotsync-fuzz",
                 std::int64_t iat = fuzz::kNow - 60, std::int64_t ttl = 3600,
                 std::optional<std::int64_t> nbf = std::nullopt) {
  auth::MintRequest r;
  r.issuer = std::move(issuer);
  r.subject = role == auth::Role::kBackend ? "match-server" : "alice";
  r.role = role;
  r.rooms = std::move(rooms);
  r.own = std::move(own);
  r.now_unix_s = iat;
  r.ttl_s = ttl;
  r.not_before = nbf;
  return auth::mint(key, r).value();
}

std::string compact(const auth::SigningKey& key, std::string_view header, std::string_view claims) {
  return auth::sign_compact(key, header, claims).value();
}

void token_seeds(Writer& w) {
  const fuzz::TokenKeys& k = fuzz::token_keys();
  using auth::Role;
  // Mode 0: tokens as clients send them.
  w.put("hs-backend", 0, mint(k.hs, Role::kBackend, {}, {}));
  w.put("ed-backend", 8, mint(k.ed, Role::kBackend, {}, {}));
  w.put("hs-player", 0, mint(k.hs, Role::kPlayer, {"room-1", "room-2"}, {"team-red"}));
  w.put("ed-player-all-rooms", 8, mint(k.ed, Role::kPlayer, {"*"}, {"a", "b"}));
  w.put("hs-spectator-nbf", 0,
        mint(k.hs, Role::kSpectator, {"room-1"}, {}, "rotsync-fuzz", fuzz::kNow - 60, 3600,
             fuzz::kNow - 30));
  w.put("hs-expired", 0, mint(k.hs, Role::kPlayer, {}, {}, "x", fuzz::kNow - 10'000, 3600));
  w.put("hs-future", 0, mint(k.hs, Role::kPlayer, {}, {}, "x", fuzz::kNow + 10'000, 3600));
  w.put("hs-wrong-issuer", 8, mint(k.hs, Role::kPlayer, {}, {}, "someone-else"));
  const std::string none = auth::base64url_encode(R"({"alg":"none","typ":"JWT"})") + "." +
                           auth::base64url_encode(R"({"sub":"a"})") + ".";
  w.put("alg-none", 0, none);
  w.put("jwe", 0, "eyJhbGciOiJSU0EtT0FFUCJ9.a.b.c.d");
  w.put("not-base64", 0, "ey+J.ab/c.de=f");
  w.put("empty", 0, "");
  // HS256 header "signed" with the Ed25519 public key (an algorithm confusion).
  w.put("confusion", 1,
        auth::base64url_encode(R"({"alg":"HS256","kid":"ed"})") + "." +
            auth::base64url_encode(R"({"iss":"x","sub":"a","aud":"rotsync","iat":1,"exp":2})") +
            ".AAAA");
  // Mode 1: the signature is fixed up.
  w.put("fixup", 1,
        auth::base64url_encode(R"({"alg":"HS256","kid":"hs","typ":"JWT"})") + "." +
            auth::base64url_encode(
                R"({"iss":"rotsync-fuzz","sub":"bob","aud":["rotsync","other"],"iat":1699999940,"exp":1700003540,"role":"player","rooms":["r1"],"own":["o1"]})") +
            ".x");
  // Mode 2: header and claims in JSON.
  const std::string claims =
      R"({"iss":"rotsync-fuzz","sub":"carol","aud":"rotsync","iat":1699999940,"exp":1700003540,"nbf":1699999900.5,"role":"backend","rooms":"*"})";
  w.put("ed-no-typ", 0, compact(k.ed, R"({"alg":"EdDSA","kid":"ed"})", claims));
  w.put("hs-kid-ed", 0, compact(k.hs, R"({"alg":"HS256","kid":"ed"})", claims));
  w.put("json-pair", 2, std::string(R"({"alg":"HS256","kid":"hs","typ":"JWT"})") + '\0' + claims);
  w.put("json-pair-crit", 2,
        std::string(R"({"alg":"HS256","kid":"hs","crit":["exp"]})") + '\0' + claims);
  w.put("json-pair-dup", 2,
        std::string(R"({"alg":"HS256","kid":"hs","kid":"ed"})") + '\0' + claims);
  // Mode 3: claims alone, HS256 and EdDSA.
  w.put("claims-hs", 3, claims);
  w.put("claims-ed", 7, claims);
  w.put("claims-issuers", 11, claims);
  w.put("claims-bad-types", 3,
        R"({"iss":1,"sub":["x"],"aud":{"a":1},"iat":"now","exp":-1,"role":"admin"})");
  w.put("claims-lifetime", 3,
        R"({"iss":"i","sub":"s","aud":"rotsync","iat":1699999940,"exp":1800000000})");
  w.put("claims-deep", 3, std::string(200, '[') + std::string(200, ']'));
  w.put("claims-ids", 3,
        R"({"iss":"i","sub":"s\u0000","aud":"rotsync","iat":1699999940,"exp":1700003540,"rooms":["","\u0085",1]})");
}

// --- requests ---

void put_request(Writer& w, const std::string& name, fuzz::RequestType type,
                 const google::protobuf::Message& m) {
  w.put(name, static_cast<std::uint8_t>(type), m.SerializeAsString());
}

v1::Quaternion quat(float x, float y, float z, float wv) {
  v1::Quaternion q;
  q.set_x(x), q.set_y(y), q.set_z(z), q.set_w(wv);
  return q;
}
v1::Vector3 vec(double x, double y, double z) {
  v1::Vector3 v;
  v.set_x(x), v.set_y(y), v.set_z(z);
  return v;
}

// One target of every form.
std::vector<std::pair<std::string, v1::Target>> targets() {
  std::vector<std::pair<std::string, v1::Target>> out;
  v1::Target t;
  *t.mutable_quaternion() = quat(0, 0.7071068f, 0, 0.7071068f);
  out.emplace_back("quaternion", t);
  t.Clear();
  auto* e = t.mutable_euler();
  e->set_sequence("YXZ"), e->set_first(90), e->set_second(30), e->set_unit(v1::ANGLE_UNIT_DEGREES);
  out.emplace_back("euler", t);
  t.Clear();
  e = t.mutable_euler();
  e->set_sequence("zyz"), e->set_first(1), e->set_second(0), e->set_third(-1);
  e->set_unit(v1::ANGLE_UNIT_RADIANS);
  t.set_snap(true);
  out.emplace_back("euler-snap", t);
  t.Clear();
  auto* a = t.mutable_axis_angle();
  *a->mutable_axis() = vec(0, 0, 2), a->set_angle(3.14159), a->set_unit(v1::ANGLE_UNIT_RADIANS);
  out.emplace_back("axis-angle", t);
  t.Clear();
  auto* r = t.mutable_relative();
  *r->mutable_quaternion() = quat(0, 0, 0.3826834f, 0.9238795f);
  r->set_frame(v1::RELATIVE_FRAME_LOCAL);
  out.emplace_back("relative-quat", t);
  t.Clear();
  r = t.mutable_relative();
  r->mutable_euler()->set_sequence("xyz"), r->mutable_euler()->set_first(45);
  r->mutable_euler()->set_unit(v1::ANGLE_UNIT_DEGREES), r->set_frame(v1::RELATIVE_FRAME_WORLD);
  out.emplace_back("relative-euler", t);
  t.Clear();
  r = t.mutable_relative();
  *r->mutable_axis_angle()->mutable_axis() = vec(1, 0, 0);
  r->mutable_axis_angle()->set_angle(-90), r->mutable_axis_angle()->set_unit(v1::ANGLE_UNIT_DEGREES);
  out.emplace_back("relative-axis-angle", t);
  t.Clear();
  auto* d = t.mutable_look_at_direction();
  *d->mutable_direction() = vec(1, 0, -1), *d->mutable_up() = vec(0, 1, 0);
  d->set_forward(v1::FORWARD_AXIS_MINUS_Z);
  out.emplace_back("look-at-direction", t);
  t.Clear();
  auto* p = t.mutable_look_at_point();
  *p->mutable_point() = vec(10, 2, -5), p->set_forward(v1::FORWARD_AXIS_PLUS_Z);
  out.emplace_back("look-at-point", t);
  t.Clear();
  *t.mutable_quaternion() = quat(1, 2, 3, 4);  // not unit: refused
  out.emplace_back("not-unit", t);
  return out;
}

void request_seeds(Writer& w) {
  using fuzz::RequestType;
  {
    v1::CreateRoomRequest r;
    r.set_room_id("match-1");
    put_request(w, "create-room-default", fuzz::kCreateRoom, r);
    r.set_tick_hz(120);
    put_request(w, "create-room-120", fuzz::kCreateRoom, r);
    r.set_tick_hz(1e9);
    put_request(w, "create-room-too-fast", fuzz::kCreateRoom, r);
  }
  {
    v1::GetRoomRequest r;
    r.set_room_id("match-1");
    put_request(w, "get-room", fuzz::kGetRoom, r);
    r.set_room_id("caf\xc3\xa9");
    put_request(w, "get-room-utf8", fuzz::kGetRoom, r);
    r.set_room_id(std::string(129, 'r'));
    put_request(w, "get-room-long", fuzz::kGetRoom, r);
  }
  {
    v1::ListRoomsRequest r;
    put_request(w, "list-rooms", fuzz::kListRooms, r);
    r.set_page_size(10);
    r.set_page_token(codec::make_page_token("match-1"));
    put_request(w, "list-rooms-page", fuzz::kListRooms, r);
    r.set_page_size(5000);
    r.set_page_token("r1.bWF0Y2gtMQ==");
    put_request(w, "list-rooms-bad", fuzz::kListRooms, r);
  }
  {
    v1::DeleteRoomRequest r;
    r.set_room_id("match-1");
    put_request(w, "delete-room", fuzz::kDeleteRoom, r);
  }
  {
    v1::CreateObjectRequest r;
    r.set_room_id("match-1");
    r.set_object_id("turret-1");
    put_request(w, "create-object", fuzz::kCreateObject, r);
    *r.mutable_orientation() = quat(0, 0, 0, 1);
    r.set_max_speed_rad_per_s(1.5);
    r.set_owner("alice");
    *r.mutable_position() = vec(0, 1, 2);
    put_request(w, "create-object-full", fuzz::kCreateObject, r);
    r.set_max_speed_rad_per_s(1e300);
    put_request(w, "create-object-fast", fuzz::kCreateObject, r);
  }
  {
    v1::GetObjectRequest r;
    r.set_room_id("match-1");
    r.set_object_id("turret-1");
    put_request(w, "get-object", fuzz::kGetObject, r);
  }
  {
    v1::ListObjectsRequest r;
    r.set_room_id("match-1");
    r.set_page_size(2);
    r.set_page_token(codec::make_page_token("turret-1"));
    put_request(w, "list-objects", fuzz::kListObjects, r);
  }
  {
    v1::DeleteObjectRequest r;
    r.set_room_id("match-1");
    r.set_object_id("turret-1");
    put_request(w, "delete-object", fuzz::kDeleteObject, r);
  }
  {
    v1::SetObjectSpeedRequest r;
    r.set_room_id("match-1");
    r.set_object_id("turret-1");
    r.set_max_speed_rad_per_s(3.0);
    put_request(w, "set-speed", fuzz::kSetObjectSpeed, r);
    r.set_max_speed_rad_per_s(-0.0);
    put_request(w, "set-speed-minus-zero", fuzz::kSetObjectSpeed, r);
  }
  v1::BatchSetTargetsRequest batch;
  v1::PushTargetsRequest push;
  v1::SyncRequest sync_targets;
  batch.set_room_id("match-1");
  push.set_room_id("match-1");
  int i = 0;
  for (const auto& [name, target] : targets()) {
    v1::SetTargetRequest r;
    r.set_room_id("match-1");
    r.set_object_id("turret-1");
    *r.mutable_target() = target;
    put_request(w, "set-target-" + name, fuzz::kSetTarget, r);
    if (name == "not-unit") continue;
    const std::string id = "o" + std::to_string(i++ % 3);
    for (auto* list : {batch.mutable_targets(), push.mutable_targets(),
                       sync_targets.mutable_targets()->mutable_targets()}) {
      v1::ObjectTarget* t = list->Add();
      t->set_object_id(id);
      *t->mutable_target() = target;
    }
  }
  put_request(w, "batch-set-targets", fuzz::kBatchSetTargets, batch);
  put_request(w, "push-targets", fuzz::kPushTargets, push);
  put_request(w, "sync-targets", fuzz::kSync, sync_targets);
  {
    v1::SetTargetRequest r;
    r.set_room_id("match-1");
    r.set_object_id("turret-1");
    put_request(w, "set-target-none", fuzz::kSetTarget, r);
  }
  {
    v1::SubscribeRequest r;
    r.set_room_id("match-1");
    put_request(w, "subscribe", fuzz::kSubscribe, r);
    r.add_object_ids("turret-2");
    r.add_object_ids("turret-1");
    r.add_object_ids("turret-2");
    r.set_euler_sequence("YXZ");
    put_request(w, "subscribe-some", fuzz::kSubscribe, r);
    r.set_euler_sequence("XXZ");
    put_request(w, "subscribe-bad-euler", fuzz::kSubscribe, r);
    v1::SyncRequest s;
    *s.mutable_subscribe() = r;
    s.mutable_subscribe()->set_euler_sequence("zxz");
    put_request(w, "sync-subscribe", fuzz::kSync, s);
    s.set_bearer_token(mint(fuzz::token_keys().hs, auth::Role::kPlayer, {"match-1"}, {}));
    put_request(w, "sync-token", fuzz::kSync, s);
  }
  // Malformed bytes of each kind protobuf refuses.
  w.put("bad-utf8", fuzz::kGetRoom, std::string("\x0a\x02\x61\xff", 4));
  w.put("bad-length", fuzz::kBatchSetTargets, std::string("\x12\x7f\x0a\x01", 4));
  w.put("bad-wire-type", fuzz::kSetTarget, std::string("\x0f\x01", 2));
  w.put("end-group", fuzz::kSubscribe, std::string("\x0c", 1));
  w.put("group", fuzz::kSubscribe, std::string("\x5b\x08\x01\x5c", 4));
  // Unknown groups (field 15) nested past protobuf's recursion limit, and within it.
  w.put("deep-groups", fuzz::kSetTarget, std::string(120, '\x7b') + std::string(120, '\x7c'));
  w.put("groups", fuzz::kSetTarget, std::string(20, '\x7b') + std::string(20, '\x7c'));
}

// --- settings ---

void settings_seeds(Writer& w) {
  // Mode 0: a config file with every setting's example, and one per group
  // of errors.
  std::string all;
  for (const config::Setting& s : config::settings()) {
    all += "# " + s.group + "\n" + rotsyncd::config_file_line(s, s.example) + "\n";
  }
  w.put("config-every-example", 0, all);
  w.put("config-small", 0,
        "listen = \"127.0.0.1:50051\"\ntick-hz = 120\nmax-rooms = 1_000\ninsecure = false\n"
        "auth-leeway = \"30s\"\nauth-issuers = [\"https://a.example\", \"b\"]\n");
  w.put("config-errors-types", 0, "tick-hz = \"120\"\nauth-leeway = 30\nlisten = 50051\n");
  w.put("config-table", 0, "[server]\nlisten = \"x\"\n");
  w.put("config-dotted", 0, "a.b.c = 1\n");
  w.put("config-inline", 0, "listen = { host = \"a\" }\n");
  w.put("config-unknown", 0, "tick_hz = 60\n");
  w.put("config-twice", 0, "tick-hz = 60\ntick-hz = 61\n");
  w.put("config-strings", 0,
        "demo-room = '''\nmulti\n'''\nlog-level = \"\"\"info\"\"\"\n# caf\xc3\xa9\n"
        "listen = \"\\u0031\\U00000032.0.0.1:1\"\n");
  w.put("config-bom-crlf", 0, "\xEF\xBB\xBFtick-hz = 30\r\nmax-rooms = 0x10\r\n");
  w.put("config-dates", 0, "listen = 1979-05-27T07:32:00Z\ntick-hz = inf\nmax-rooms = nan\n");
  // Mode 1: each reader.
  const char* readers[][2] = {{"\x00", "1000"}, {"\x00", "99999999999999999999999"},
                              {"\x01", "59.94"}, {"\x01", "1.2e2"}, {"\x01", "-nan"},
                              {"\x02", "true"},  {"\x02", "0"},     {"\x03", "1500ms"},
                              {"\x03", "24h"},   {"\x04", "0"},     {"\x04", "7d"},
                              {"\x05", "a,b"},   {"\x05", "a,,b"}};
  int n = 0;
  for (const auto& [which, text] : readers) {
    w.put("reader-" + std::to_string(n++), 1, std::string(which, 1) + text);
  }
  // Mode 2: every setting's example through its flag's reader.
  std::size_t index = 0;
  for (const config::Setting& s : config::settings()) {
    w.put("setting-" + s.name, 2, std::string(1, static_cast<char>(index++)) + s.example);
  }
  // Mode 3: addresses and names.
  for (const char* a : {"127.0.0.1:50051", "[::1]:0", "localhost:80", "0.0.0.0:50051",
                        "[::ffff:127.0.0.1]:1", "host.example:65536", "tick_hz", "--max-rooms"}) {
    w.put("address-" + std::to_string(n++), 3, a);
  }
}

// --- frames ---

void frame_seeds(Writer& w) {
  core::Room room("match-1", 60, core::Nanos(0));
  for (const char* id : {"turret-1", "turret-2", "ship"}) {
    core::ObjectSpec spec;
    spec.id = id;
    spec.max_speed_rad_per_s = 1.0;
    if (!room.create_object(spec).ok()) std::exit(1);
  }
  codec::FrameEncoder all("match-1", {}, std::nullopt, codec::WallClock{1'700'000'000'000'000'000});
  codec::FrameEncoder some("match-1", {"ship"}, math::EulerSequence::parse("YXZ").value(),
                           codec::WallClock{});
  const auto put_frame = [&w](const std::string& name, codec::FrameEncoder& e) {
    w.put(name, 0x07, e.bytes());
    w.put(name + "-split", 0x40, e.bytes());
  };
  all.set_kind(v1::FRAME_KIND_DELTA);
  room.run_tick(1, core::Nanos(16'666'667), 0, all);
  put_frame("delta-created", all);
  all.set_kind(v1::FRAME_KIND_SNAPSHOT);
  room.snapshot(all);
  put_frame("snapshot", all);
  if (!room.enqueue({"ship", core::AbsoluteTarget{math::quat_xyzw(0, 0.7071068, 0, 0.7071068)}})
           .ok() ||
      !room.delete_object("turret-2").ok()) {
    std::exit(1);
  }
  all.set_kind(v1::FRAME_KIND_DELTA);
  room.run_tick(2, core::Nanos(33'333'333), 0, all);
  put_frame("delta-turn-removed", all);
  some.set_kind(v1::FRAME_KIND_COALESCED);
  room.run_tick(3, core::Nanos(50'000'000), 0, some);
  put_frame("coalesced-euler", some);
  all.set_kind(v1::FRAME_KIND_DELTA);
  room.run_tick(1000, core::Nanos(1'000'000'000'000), 7, all);
  put_frame("heartbeat", all);
  // COMPACT: a snapshot (every index entered), a turn, a deletion.
  codec::CompactFrameEncoder compact("match-1", {}, 10, codec::WallClock{});
  const auto put_compact = [&w](const std::string& name, codec::CompactFrameEncoder& e) {
    w.put(name, 0x07, e.bytes());
    w.put(name + "-split", 0x42, e.bytes());
  };
  compact.set_kind(v1::FRAME_KIND_SNAPSHOT);
  room.snapshot(compact);
  put_compact("compact-snapshot", compact);
  if (!room.enqueue({"ship", core::AbsoluteTarget{math::quat_xyzw(0, 0, 0.7071068, 0.7071068)}})
           .ok() ||
      !room.delete_object("turret-1").ok()) {
    std::exit(1);
  }
  compact.set_kind(v1::FRAME_KIND_DELTA);
  room.run_tick(1001, core::Nanos(1'000'016'666'667), 0, compact);
  put_compact("compact-delta", compact);
  // SEGMENTS: a snapshot (rests and a turn), a new turn with a keyframe
  // batch, floats.
  for (const int bits : {11, wire::kFloatComponentBits}) {
    codec::SegmentsFrameEncoder segments("match-1", {}, bits, codec::WallClock{},
                                         /*keyframe_ticks=*/16, 1);
    const std::string name = "segments-" + std::to_string(bits);
    segments.set_kind(v1::FRAME_KIND_SNAPSHOT);
    segments.write_snapshot(room);
    w.put(name + "-snapshot", 0x07, segments.bytes());
    if (!room.enqueue({"ship", core::AbsoluteTarget{math::quat_xyzw(0, 0.7071068, 0, 0.7071068)}})
             .ok()) {
      std::exit(1);
    }
    room.run_tick(room.last_tick() + 1, core::Nanos(1'000'033'333'333), 0, compact);
    segments.set_kind(v1::FRAME_KIND_DELTA);
    if (!segments.write_since(room, room.last_tick() - 1, /*regular=*/true)) std::exit(1);
    w.put(name + "-turn", 0x07, segments.bytes());
    w.put(name + "-turn-split", 0x42, segments.bytes());
  }
  // The same frame as protobuf writes a SyncResponse, with unknown fields.
  v1::SyncResponse sync;
  v1::Frame* f = sync.mutable_frame();
  f->set_room_id("r"), f->set_tick(42), f->set_kind(v1::FRAME_KIND_SNAPSHOT);
  f->mutable_server_time()->set_seconds(-5), f->mutable_server_time()->set_nanos(999'999'999);
  v1::ObjectState* o = f->add_objects();
  o->set_object_id("a");
  *o->mutable_orientation() = quat(0.5f, 0.5f, 0.5f, 0.5f);
  o->mutable_euler()->set_sequence("xyz");
  f->add_removed_object_ids("b");
  std::string bytes = sync.SerializeAsString();
  w.put("sync-protobuf", 0x00, bytes);
  bytes += std::string("\x98\x06\x01\xa5\x06\x00\x00\x80\x3f", 9);  // fields 99 (varint), 100 (fixed32)
  w.put("sync-unknown-fields", 0x03, bytes);
  w.put("truncated", 0x01, bytes.substr(0, bytes.size() / 2));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  const fs::path out(argv[1]);
  Writer token(out / "token"), request(out / "request"), settings(out / "settings"),
      frame(out / "frame");
  token_seeds(token);
  request_seeds(request);
  settings_seeds(settings);
  frame_seeds(frame);
  std::printf("seeds: token %zu, request %zu, settings %zu, frame %zu in %s\n", token.count(),
              request.count(), settings.count(), frame.count(), out.c_str());
  return 0;
}
