// build/bin/rotsync-load against a real rotsyncd (tests/support), briefly:
// 1 room x 50 objects, 2 subscribers, 20 pushes/s, 2 s, in each push mode.
// It checks that the report's counts are plausible and consistent, not
// how fast anything is (timings are not asserted; the tolerances only catch
// a harness that counts wrong).
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "rotsync/client/client.h"
#include "tests/support/rotsyncd_process.h"
#include "tests/support/test_credentials.h"

namespace {

using rotsync::testing::RotsyncdOptions;
using rotsync::testing::RotsyncdProcess;

std::string read_all(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// One run of build/bin/rotsync-load: its exit status (-1 when it did not
// exit), what it printed (stdout and stderr), and its JSON report (null
// when it wrote none).
struct LoadRun {
  int exit_status = -1;
  std::string output;
  nlohmann::json report;
};

// Runs `env rotsync-load --server ADDRESS ARGS --json FILE` through the
// shell (so ARGS may quote and substitute), its files named after `name` in
// `dir`.
LoadRun run_load(const std::string& address, const std::string& args, const std::string& name,
                 const std::string& env = "", const std::string& dir = ::testing::TempDir()) {
  const std::string json_path = dir + "rotsync_load_smoke_" + name + ".json";
  const std::string out_path = dir + "rotsync_load_smoke_" + name + ".out";
  std::remove(json_path.c_str());
  const std::string command = env + " " + ROTSYNC_LOAD_PATH + " --server " + address + " " +
                              args + " --json " + json_path + " > " + out_path + " 2>&1";
  const int status = std::system(command.c_str());
  LoadRun run;
  run.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.output = read_all(out_path);
  const std::string json_text = read_all(json_path);
  if (!json_text.empty()) run.report = nlohmann::json::parse(json_text);
  return run;
}

// --metrics ADDRESS, for the runs that read the server's counters.
std::string metrics_of(const RotsyncdProcess& server) {
  return "--metrics " + server.metrics_address();
}

class LoadSmoke : public ::testing::TestWithParam<const char*> {};

TEST_P(LoadSmoke, ReportIsPlausibleAndConsistent) {
  auto server = RotsyncdProcess::start();
  ASSERT_TRUE(server.ok()) << server.status();
  const std::string mode = GetParam();
  const std::string csv_path = ::testing::TempDir() + "rotsync_load_smoke_" + mode + ".csv";
  constexpr double kDuration = 2.0;
  constexpr double kTickHz = 60.0;
  constexpr double kPushRate = 20.0;
  const LoadRun run = run_load(
      (*server)->address(),
      metrics_of(**server) + " --server-pid " + std::to_string((*server)->pid()) +
          " --rooms 1 --objects 50 --turning 0.5 --subscribers 2"
          " --latency-subscribers 1 --connections 2 --push-rate 20 --push-mode " +
          mode + " --duration 2 --warmup 0.5 --tick-hz 60 --csv " + csv_path,
      mode);
  const std::string& output = run.output;
  ASSERT_EQ(run.exit_status, 0) << output;

  const nlohmann::json& j = run.report;
  SCOPED_TRACE(j.dump(2));
  EXPECT_TRUE(j["errors"].empty());
  EXPECT_EQ(j["config"]["push_mode"], mode);
  EXPECT_EQ(j["subscribers"].get<int>(), 2);
  EXPECT_EQ(j["objects"].get<int>(), 50);
  EXPECT_EQ(j["turning_objects"].get<int>(), 25);
  EXPECT_DOUBLE_EQ(j["tick_hz"].get<double>(), kTickHz);
  const double duration = j["duration_s"].get<double>();
  EXPECT_NEAR(duration, kDuration, 0.05);

  // Frames: about tick_hz per subscriber per second (loose: the machine is
  // shared; a harness that double-counts or drops streams is far off).
  const double mean_fps = j["frames_per_second_per_subscriber"]["mean"].get<double>();
  const double min_fps = j["frames_per_second_per_subscriber"]["min"].get<double>();
  EXPECT_GT(mean_fps, 0.75 * kTickHz);
  EXPECT_LT(mean_fps, 1.05 * kTickHz);
  EXPECT_GT(min_fps, 0.5 * kTickHz);
  EXPECT_LE(min_fps, mean_fps);
  const double frames = j["frames"].get<double>();
  EXPECT_NEAR(frames, mean_fps * 2 * duration, 1.0);
  // Every frame carries at most the 50 objects (50 only in a snapshot,
  // which the warm-up has swallowed), and some carry the turning ones.
  EXPECT_GT(j["object_updates"].get<double>(), 0);
  EXPECT_LE(j["object_updates"].get<double>(), frames * 50);
  EXPECT_GT(j["bytes"].get<double>(), j["object_updates"].get<double>() * 16);
  // One gap per frame after each stream's first; the median near a tick.
  EXPECT_GE(j["gap_ms"]["count"].get<double>(), frames - 2);
  EXPECT_GT(j["gap_ms"]["p50"].get<double>(), 0.5 * 1000 / kTickHz);
  EXPECT_LT(j["gap_ms"]["p50"].get<double>(), 1.5 * 1000 / kTickHz);
  EXPECT_EQ(j["staleness_ms"]["count"].get<double>(), frames);

  // Pushes: the open-loop schedule sends rate x duration of them (+-1 at
  // the window's edges); most are seen moving, each timed once by the one
  // subscriber that checks for pushes (--latency-subscribers 1).
  const double sent = j["pushes"]["sent"].get<double>();
  EXPECT_NEAR(sent, kPushRate * kDuration, 2);
  const double visible = j["pushes"]["visible"].get<double>();
  EXPECT_GE(visible, 0.8 * sent);
  EXPECT_LE(visible, sent);
  // Not saturated: what was sent during the window is what was due in it.
  EXPECT_NEAR(j["pushes"]["sent_in_window"].get<double>(), sent, 2);
  if (mode == "setTarget") {
    EXPECT_NEAR(j["pushes"]["set_targets_completed_in_window"].get<double>(), sent, 2);
  } else {
    EXPECT_EQ(j["pushes"]["set_targets_completed_in_window"].get<double>(), 0);
  }
  const double samples = j["push_to_visible_ms"]["count"].get<double>();
  EXPECT_EQ(samples, visible);
  EXPECT_GT(j["push_to_visible_ms"]["p50"].get<double>(), 0);
  // A push becomes visible at a tick boundary at the earliest; well within
  // a second on an idle room.
  EXPECT_LT(j["push_to_visible_ms"]["p50"].get<double>(), 1000);

  // The server was scraped: no missed ticks in an idle room is not
  // guaranteed on a shared machine, so only the shape is checked.
  EXPECT_EQ(j["server_error"], "");
  EXPECT_TRUE(j["missed_ticks"].is_number());
  EXPECT_GT(j["server"]["ticks"].get<double>(), 0);

  // CPU time of both processes over the measured time.
  EXPECT_GE(j["cpu"]["server_s"].get<double>(), 0);
  EXPECT_GE(j["cpu"]["client_s"].get<double>(), 0);
  // And the server's memory: something resident before, and more once it
  // holds the room and its streams.
  const double rss_before = j["server_memory"]["rss_before_bytes"].get<double>();
  const double rss = j["server_memory"]["rss_bytes"].get<double>();
  EXPECT_GT(rss_before, 0);
  EXPECT_GT(rss, 0);
  EXPECT_GE(j["server_memory"]["peak_rss_bytes"].get<double>(), std::max(rss, rss_before));

  // Series: one point per second, adding up to the totals.
  ASSERT_EQ(j["series"].size(), 2u);
  double series_frames = 0;
  for (const auto& p : j["series"]) series_frames += p["frames"].get<double>();
  EXPECT_EQ(series_frames, frames);
  const std::string csv = read_all(csv_path);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3);  // header + 2 rows

  // The summary was printed and the rooms it created are gone.
  EXPECT_NE(output.find("Summary:"), std::string::npos);
  auto client = rotsync::client::Client::connect((*server)->address());
  ASSERT_TRUE(client.ok());
  auto rooms = client->list_rooms();
  ASSERT_TRUE(rooms.ok()) << rooms.status();
  EXPECT_TRUE(rooms->empty());
}

INSTANTIATE_TEST_SUITE_P(PushModes, LoadSmoke, ::testing::Values("setTarget", "push", "sync"),
                         [](const ::testing::TestParamInfo<const char*>& param_info) {
                           return std::string(param_info.param);
                         });

TEST(LoadSmokeThroughput, ASaturatedPushLoopCountsWhatItSentDuringTheWindow) {
  // Far more SetTarget calls asked for than can be made, at most 20 at
  // once: the loop falls behind its schedule at once, so the pushes due in
  // the window are few (or none); what was sent and completed during it is
  // the throughput. (Limits raised: this measures the loop, not them.)
  RotsyncdOptions o;
  o.extra_args = {"--limit-rpcs-per-s", "1000000000", "--limit-rpc-burst", "1000000000"};
  auto server = RotsyncdProcess::start(o);
  ASSERT_TRUE(server.ok()) << server.status();
  const LoadRun run = run_load((*server)->address(),
                               "--metrics '' --objects 10 --subscribers 1 --push-rate 10000000"
                               " --max-in-flight 20 --duration 1 --warmup 0.5 --no-progress",
                               "saturated");
  ASSERT_EQ(run.exit_status, 0) << run.output;
  const nlohmann::json& j = run.report;
  SCOPED_TRACE(j["pushes"].dump());
  const double in_window = j["pushes"]["sent_in_window"].get<double>();
  const double completed = j["pushes"]["set_targets_completed_in_window"].get<double>();
  EXPECT_GT(completed, 100);  // a few thousand a second on any machine
  EXPECT_LE(completed, in_window + 20);  // at most max-in-flight from before it
  // Due in the window (10,000,000/s x 1 s) is far more than was sent.
  EXPECT_LT(j["pushes"]["sent"].get<double>(), 0.5 * 1e7);
  EXPECT_TRUE(j["errors"].empty());
}

TEST(LoadSmokeSetup, ExistingRoomWithoutUseExistingFailsAndLeavesIt) {
  auto server = RotsyncdProcess::start();
  ASSERT_TRUE(server.ok()) << server.status();
  auto client = rotsync::client::Client::connect((*server)->address());
  ASSERT_TRUE(client.ok());
  ASSERT_TRUE(client->create_room("taken-0", 30).ok());
  const LoadRun run = run_load((*server)->address(),
                               "--metrics '' --room-prefix taken- --duration 1 --warmup 0", "taken");
  const std::string& output = run.output;
  EXPECT_EQ(run.exit_status, 2) << output;
  EXPECT_NE(output.find("--use-existing"), std::string::npos) << output;
  auto room = client->get_room("taken-0");
  EXPECT_TRUE(room.ok()) << room.status();
}

TEST(LoadSmokeSweep, RaisesSubscribersUntilTheMaximum) {
  auto server = RotsyncdProcess::start();
  ASSERT_TRUE(server.ok()) << server.status();
  // A light room and a tolerant objective: every step should hold, so the
  // sweep ends at --sweep-max (1, 2, 4).
  const LoadRun run = run_load((*server)->address(),
                               metrics_of(**server) +
                                   " --objects 10 --subscribers 1 --push-rate 10 --duration 0.6"
                                   " --warmup 0.2 --sweep subscribers --sweep-max 4"
                                   " --objective-min-fps 0.3 --objective-max-gap 20 --no-progress",
                               "sweep");
  const std::string& output = run.output;
  ASSERT_EQ(run.exit_status, 0) << output;
  const nlohmann::json& j = run.report["sweep"];
  SCOPED_TRACE(j.dump(1));
  EXPECT_EQ(j["dimension"], "subscribers");
  ASSERT_EQ(j["steps"].size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& step = j["steps"][i];
    EXPECT_EQ(step["value"].get<int>(), 1 << i);
    EXPECT_EQ(step["report"]["subscribers"].get<int>(), 1 << i);
    EXPECT_TRUE(step["held"].get<bool>()) << step["why"];
  }
  EXPECT_EQ(j["last_held"].get<int>(), 4);
  EXPECT_NE(output.find("Last load that held: subscribers = 4"), std::string::npos) << output;
}

TEST(LoadSmokeSetup, StartTurningMovesEveryTurningObjectInEveryFrame) {
  auto server = RotsyncdProcess::start();
  ASSERT_TRUE(server.ok()) << server.status();
  // 0.01 rad/s: no object reaches its target during the run, and no pushes.
  const LoadRun run = run_load((*server)->address(),
                               metrics_of(**server) +
                                   " --objects 20 --turning 0.5 --subscribers 3 --push-rate 0"
                                   " --latency-subscribers 1 --speed 0.01 --start-turning"
                                   " --duration 1 --warmup 0.3 --no-progress",
                               "turning");
  ASSERT_EQ(run.exit_status, 0) << run.output;
  const nlohmann::json& j = run.report;
  EXPECT_EQ(j["pushes"]["sent"].get<int>(), 0);
  const double frames = j["frames"].get<double>();
  ASSERT_GT(frames, 0);
  // Every delta frame carries exactly the 10 turning objects, whether the
  // subscriber decodes them (1) or only counts them (2).
  EXPECT_EQ(j["object_updates"].get<double>(), 10 * frames);
}

// --reference: COMPACT and SEGMENTS subscribers decode within their
// frames' bound of a PROTO stream of the same room at every tick compared;
// the reference is not in the report's frames or bytes.
TEST(LoadSmokeSetup, DecodedErrorAgainstAProtoReferenceIsWithinTheBound) {
  auto server = RotsyncdProcess::start();
  ASSERT_TRUE(server.ok()) << server.status();
  for (const std::string encoding : {"compact", "segments"}) {
    const LoadRun run = run_load((*server)->address(),
                                 "--objects 50 --turning 1 --subscribers 2 --latency-subscribers 1"
                                 " --push-rate 50 --speed 2 --start-turning --duration 1.5"
                                 " --warmup 0.3 --no-progress --reference --encoding " +
                                     encoding,
                                 "reference_" + encoding);
    ASSERT_EQ(run.exit_status, 0) << run.output;
    const nlohmann::json& e = run.report["decoded_error_deg"];
    ASSERT_TRUE(e.is_object()) << run.output;
    // About 60 ticks a second x 50 objects compared.
    EXPECT_GT(e["samples"].get<double>(), 50 * 30) << encoding;
    EXPECT_GT(e["bound"].get<double>(), 0) << encoding;
    EXPECT_LE(e["max"].get<double>(), e["bound"].get<double>()) << encoding;
    EXPECT_GT(e["max"].get<double>(), 0) << encoding << ": nothing was quantised?";
    // Two subscribers' frames, not three.
    const auto& per = run.report["frames_per_second_per_subscriber"];
    EXPECT_NEAR(run.report["frames"].get<double>() / run.report["duration_s"].get<double>(),
                2 * per["mean"].get<double>(), 1.0);
  }
  const LoadRun refused = run_load((*server)->address(), "--reference --duration 1", "reference_proto");
  EXPECT_EQ(refused.exit_status, 2) << refused.output;
  EXPECT_NE(refused.output.find("--reference"), std::string::npos) << refused.output;
}

// --resume: every subscriber reconnects each second with resume_from_tick,
// is caught up (COALESCED) every time, and the run has no errors.
TEST(LoadSmokeSetup, ResumedStreamsAreCaughtUpAndKeepMeasuring) {
  auto server = RotsyncdProcess::start();
  ASSERT_TRUE(server.ok()) << server.status();
  for (const std::string encoding : {"proto", "segments"}) {
    const LoadRun run = run_load((*server)->address(),
                                 "--objects 50 --turning 1 --subscribers 3 --latency-subscribers 1"
                                 " --push-rate 50 --speed 2 --start-turning --duration 2.5"
                                 " --warmup 0.3 --no-progress --resume 1 --encoding " +
                                     encoding,
                                 "resume_" + encoding);
    ASSERT_EQ(run.exit_status, 0) << run.output;
    const nlohmann::json& r = run.report["resumes"];
    EXPECT_EQ(r["calls"].get<int>(), 3 * 2) << run.output;
    EXPECT_EQ(r["coalesced"].get<int>(), r["calls"].get<int>()) << run.output;
    EXPECT_EQ(r["snapshot"].get<int>(), 0) << run.output;
    EXPECT_EQ(run.report["errors"].size(), 0u) << run.output;
    EXPECT_GT(run.report["pushes"]["visible"].get<int>(), 0) << run.output;
  }
  const LoadRun refused =
      run_load((*server)->address(), "--resume 1 --push-mode sync --duration 1", "resume_sync");
  EXPECT_EQ(refused.exit_status, 2) << refused.output;
  EXPECT_NE(refused.output.find("--resume"), std::string::npos) << refused.output;
}

TEST(LoadSmokeSetup, UseExistingRunsOnTheRoomAndKeepsIt) {
  auto server = RotsyncdProcess::start();
  ASSERT_TRUE(server.ok()) << server.status();
  auto client = rotsync::client::Client::connect((*server)->address());
  ASSERT_TRUE(client.ok());
  ASSERT_TRUE(client->create_room("mine-0", 30).ok());
  for (int i = 0; i < 4; ++i) {
    rotsync::client::ObjectCreate spec;
    spec.object_id = "ship" + std::to_string(i);
    spec.max_speed_rad_per_s = 2;
    ASSERT_TRUE(client->create_object("mine-0", spec).ok());
  }
  const LoadRun run = run_load((*server)->address(),
                               metrics_of(**server) +
                                   " --use-existing --room-prefix mine- --subscribers 1"
                                   " --push-rate 8 --duration 1 --warmup 0.3",
                               "existing");
  ASSERT_EQ(run.exit_status, 0) << run.output;
  const nlohmann::json& j = run.report;
  EXPECT_EQ(j["objects"].get<int>(), 4);
  EXPECT_DOUBLE_EQ(j["tick_hz"].get<double>(), 30);
  EXPECT_GT(j["frames"].get<int>(), 15);
  auto objects = client->list_objects("mine-0");
  ASSERT_TRUE(objects.ok()) << objects.status();
  EXPECT_EQ(objects->size(), 4u);
}

// --- credentials -------------------------------------------------------------

// A rotsyncd that needs a token on every call, over TLS: every path of the
// harness (the client library's set-up calls, unary SetTarget on raw stubs,
// Subscribe, Sync and PushTargets reactors) must carry the token, or the
// run counts UNAUTHENTICATED errors.
class LoadSmokeCredentials : public ::testing::TestWithParam<const char*> {
 protected:
  void SetUp() override {
    auto dir = rotsync::testing::TempDir::make();
    ASSERT_TRUE(dir.ok()) << dir.status();
    dir_.emplace(*std::move(dir));
    auto keys = rotsync::testing::TestKeys::make(dir_->path(),
                                                 {{"k", rotsync::auth::Algorithm::kEdDSA}});
    ASSERT_TRUE(keys.ok()) << keys.status();
    auto token = keys->mint("k", rotsync::testing::backend("load"));
    ASSERT_TRUE(token.ok()) << token.status();
    token_ = *token;
    token_path_ = dir_->file("token");
    ASSERT_TRUE(rotsync::testing::write_file(token_path_, token_ + "\n", 0600).ok());
    auto ca = rotsync::testing::TestCa::make(dir_->path(), "ca");
    ASSERT_TRUE(ca.ok()) << ca.status();
    ca_path_ = ca->cert_path();
    auto cert = ca->issue("server", "localhost", "DNS:localhost,IP:127.0.0.1",
                          rotsync::testing::CertUse::kServer);
    ASSERT_TRUE(cert.ok()) << cert.status();
    RotsyncdOptions o;
    o.auth_keys = keys->jwks_path();
    o.tls_cert = cert->cert_path;
    o.tls_key = cert->key_path;
    auto server = RotsyncdProcess::start(o);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
  }

  // Runs the harness with `env` before it on the shell line.
  LoadRun run(const std::string& env, const std::string& args, const std::string& name) {
    return run_load(server_->address(), metrics_of(*server_) + " " + args, name, env,
                    dir_->path() + "/");
  }

  std::optional<rotsync::testing::TempDir> dir_;
  std::unique_ptr<RotsyncdProcess> server_;
  std::string token_;
  std::string token_path_;
  std::string ca_path_;
};

TEST_P(LoadSmokeCredentials, EveryCallCarriesTheTokenOverTlsAndTheReportSaysSo) {
  const std::string mode = GetParam();
  // Each mode takes the token another way.
  std::string env;
  std::string token_flag;
  if (mode == "setTarget") {
    env = "ROTSYNC_TOKEN=\"$(cat " + token_path_ + ")\"";
  } else if (mode == "push") {
    token_flag = "--token-file " + token_path_;
  } else {
    token_flag = "--token \"$(cat " + token_path_ + ")\"";
  }
  const LoadRun r = run(env,
                        token_flag + " --tls-ca " + ca_path_ +
                            " --objects 20 --turning 0.5 --subscribers 2 --latency-subscribers 1"
                            " --connections 2 --push-rate 20 --push-mode " +
                            mode + " --duration 1 --warmup 0.3 --no-progress",
                        mode);
  const std::string& output = r.output;
  ASSERT_EQ(r.exit_status, 0) << output;
  const nlohmann::json& j = r.report;
  const std::string json_text = j.dump();
  SCOPED_TRACE(j.dump(2));
  EXPECT_TRUE(j["errors"].empty());
  EXPECT_TRUE(j["config"]["tls"].get<bool>());
  EXPECT_TRUE(j["config"]["token"].get<bool>());
  EXPECT_FALSE(j["config"]["tls_client_certificate"].get<bool>());
  EXPECT_GT(j["frames"].get<double>(), 0);
  EXPECT_GT(j["pushes"]["visible"].get<double>(), 0);
  EXPECT_NE(output.find("Credentials:     TLS, a bearer token"), std::string::npos) << output;
  // The token is in neither the report nor the output.
  EXPECT_EQ(json_text.find(token_), std::string::npos);
  EXPECT_EQ(output.find(token_), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(PushModes, LoadSmokeCredentials,
                         ::testing::Values("setTarget", "push", "sync"),
                         [](const ::testing::TestParamInfo<const char*>& param_info) {
                           return std::string(param_info.param);
                         });

TEST_F(LoadSmokeCredentials, WithoutATokenTheSetupIsRefused) {
  const LoadRun r = run("", "--tls-ca " + ca_path_ + " --objects 2 --duration 0.5 --warmup 0", "none");
  EXPECT_EQ(r.exit_status, 2) << r.output;
  EXPECT_NE(r.output.find("UNAUTHENTICATED"), std::string::npos) << r.output;
}

TEST_F(LoadSmokeCredentials, WithoutTlsTheHandshakeFails) {
  const LoadRun r =
      run("", "--token-file " + token_path_ + " --objects 2 --duration 0.5 --warmup 0", "plain");
  EXPECT_EQ(r.exit_status, 2) << r.output;
  EXPECT_NE(r.output.find("UNAVAILABLE"), std::string::npos) << r.output;
}

TEST(LoadSmokeLimits, SetupCallsOverTheCallRateAreMadeAgain) {
  // 41 set-up calls (a room, 40 objects) against a burst of 10 and 40
  // calls a second: a third of a second of refusals, retried.
  RotsyncdOptions o;
  o.extra_args = {"--limit-rpcs-per-s", "40", "--limit-rpc-burst", "10"};
  auto server = RotsyncdProcess::start(o);
  ASSERT_TRUE(server.ok()) << server.status();
  const LoadRun run = run_load((*server)->address(),
                               metrics_of(**server) +
                                   " --objects 40 --subscribers 1 --push-rate 0 --duration 0.5"
                                   " --warmup 0",
                               "limits");
  const std::string& output = run.output;
  ASSERT_EQ(run.exit_status, 0) << output;
  const nlohmann::json& j = run.report;
  EXPECT_TRUE(j["errors"].empty()) << j["errors"];
  EXPECT_EQ(j["objects"].get<int>(), 40);
  EXPECT_GT(j["setup_retries"].get<int>(), 0);
  EXPECT_NE(output.find("[setup]"), std::string::npos) << output;
  auto client = rotsync::client::Client::connect((*server)->address());
  ASSERT_TRUE(client.ok());
  auto rooms = client->list_rooms();
  ASSERT_TRUE(rooms.ok()) << rooms.status();
  EXPECT_TRUE(rooms->empty());  // cleaned up, through the same limit
}

}  // namespace
