// rotsyncd: the rotsync server. main() only wires the parts together:
// settings (flags.h) -> logging -> rooms, tick thread, metrics -> gRPC
// server -> wait for SIGTERM/SIGINT -> orderly shutdown.
//
// Ready contract (for scripts and tests): once serving, rotsyncd prints one
// JSON line on stdout, {"event":"ready","listen":"127.0.0.1:50051",
// "metrics_listen":"127.0.0.1:9464","pid":1234}, with the ports actually
// bound (so port 0 works). Logs go to stderr.
//
// Shutdown: on SIGTERM or SIGINT health turns NOT_SERVING, new calls get
// UNAVAILABLE, every open stream ends with UNAVAILABLE, and what is in
// flight gets up to --shutdown-grace-ms to finish before calls are
// cancelled. The gRPC server is then shut down at once: its Shutdown()
// would otherwise also wait, up to its deadline, for clients to close
// their connections (seen: a Python client holding it for the whole grace). Exit status 0 then; 1 when the server could not start; 2 for a
// bad setting.
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <absl/synchronization/mutex.h>
#include <google/protobuf/stubs/logging.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include "server/auth/authenticator.h"
#include "server/config/host_port.h"
#include "server/grpc/server_options.h"
#include "server/grpc/service.h"
#include "server/metrics/metrics.h"
#include "server/rotsyncd/demo_room.h"
#include "server/rotsyncd/flags.h"
#include "server/rotsyncd/key_reloader.h"
#include "server/rotsyncd/logging.h"
#include "server/rotsyncd/tls_setup.h"
#include "server/runtime/room_registry.h"
#include "server/runtime/steady_clock.h"
#include "server/runtime/tick_driver.h"

namespace {

using rotsync::rotsyncd::kExitFailure;
using rotsync::rotsyncd::kExitOk;

constexpr const char* kServiceName = "rotsync.v1.RotsyncService";

// host:port with the port replaced by the one actually bound.
std::string with_port(const std::string& address, int port) {
  return address.substr(0, address.rfind(':')) + ":" + std::to_string(port);
}

rotsync::codec::WallClock wall_clock(const rotsync::core::Clock& steady) {
  const auto unix_now = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::system_clock::now().time_since_epoch());
  return {unix_now.count() - steady.now().count()};
}

// Protobuf logs its own complaint about each request it refuses (bad UTF-8
// in a string field, to stderr). The client already gets the reason in its
// status; the log gets it at debug, through the server's logger.
void protobuf_log(google::protobuf::LogLevel level, const char* file, int line,
                  const std::string& message) {
  if (level >= google::protobuf::LOGLEVEL_FATAL) {
    spdlog::critical("protobuf {}:{}: {}", file, line, message);
  } else {
    spdlog::debug("protobuf: {}", message);
  }
}

rotsync::metrics::StateTotals totals(const rotsync::runtime::RoomRegistry& rooms) {
  rotsync::metrics::StateTotals t;
  for (const auto& hub : rooms.all()) {
    std::lock_guard lock(hub->mu);
    ++t.rooms;
    t.objects += hub->room.object_count();
    t.moving += hub->room.moving_count();
  }
  return t;
}

// Repeats a warning every minute while the server runs open by choice
// (--insecure beyond loopback), so that it is not missed in a log.
class OpenServerWarning {
 public:
  explicit OpenServerWarning(std::string listen) : listen_(std::move(listen)) {
    thread_ = std::thread([this] {
      std::unique_lock lock(mu_);
      do {
        spdlog::warn("--insecure: serving {} with no authentication; anyone who can reach it "
                     "may do anything (configure --auth-keys or client certificates)",
                     listen_);
      } while (!cv_.wait_for(lock, std::chrono::minutes(1), [this] { return stopping_; }));
    });
  }
  ~OpenServerWarning() {
    {
      std::lock_guard lock(mu_);
      stopping_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }

 private:
  const std::string listen_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stopping_ = false;
  std::thread thread_;
};

rotsync::auth::AuthenticatorOptions authenticator_options(const rotsync::config::ServerConfig& c) {
  rotsync::auth::AuthenticatorOptions o;
  o.verify.audience = c.auth_audience;
  o.verify.issuers = c.auth_issuers;
  o.verify.leeway_s = c.auth_leeway.count();
  o.verify.max_ttl_s = c.auth_max_ttl.count();
  o.cache_capacity = c.auth_cache_size;
  return o;
}

int serve(const rotsync::config::ServerConfig& config, const sigset_t& signals) {
  rotsync::runtime::SteadyClock clock;
  rotsync::runtime::RoomRegistry rooms(config.max_rooms);
  rotsync::metrics::Metrics metrics;
  metrics.set_state_source([&rooms] { return totals(rooms); });

  // Tokens: the keys, loaded now (a bad file stops the start) and kept in
  // step with the file (SIGHUP, and every --auth-reload-interval).
  std::unique_ptr<rotsync::auth::Authenticator> tokens;
  std::unique_ptr<rotsync::rotsyncd::KeyReloader> key_reloader;
  if (!config.auth_keys.empty()) {
    tokens = std::make_unique<rotsync::auth::Authenticator>(authenticator_options(config));
    auto started = rotsync::rotsyncd::KeyReloader::start(config.auth_keys,
                                                         config.auth_reload_interval, *tokens,
                                                         &metrics);
    if (!started.ok()) {
      spdlog::critical("cannot load the token keys (--auth-keys): {}",
                       std::string(started.status().message()));
      return kExitFailure;
    }
    key_reloader = std::move(*started);
  }
  // TLS: the operator's files, checked and copied where gRPC reads them
  // (a bad file stops the start; later, it keeps the certificate in use).
  std::unique_ptr<rotsync::rotsyncd::TlsFiles> tls_files;
  if (!config.tls_cert.empty()) {
    auto started = rotsync::rotsyncd::TlsFiles::start(config, &metrics);
    if (!started.ok()) {
      spdlog::critical("cannot serve TLS: {}", std::string(started.status().message()));
      return kExitFailure;
    }
    tls_files = std::move(*started);
  }
  const auto credentials = rotsync::rotsyncd::server_credentials(config, tls_files.get());

  // Rooms are spread over the tick threads by a hash of their ids.
  const unsigned shards =
      config.tick_threads > 0 ? config.tick_threads : std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::unique_ptr<rotsync::runtime::TickDriver>> drivers;
  for (unsigned i = 0; i < shards; ++i) {
    drivers.push_back(std::make_unique<rotsync::runtime::TickDriver>(
        rooms, clock, &metrics, rotsync::runtime::TickShard{i, shards}));
  }
  auto wake_drivers = [&drivers] {
    for (auto& d : drivers) d->wake();
  };
  rotsync::grpc_service::Service service(
      {config, rooms, clock, wall_clock(clock), &metrics, wake_drivers, tokens.get()});

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(config.listen, credentials, &port);
  builder.RegisterService(service.grpc_service());
  rotsync::grpc_service::apply_server_options(config, builder);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    spdlog::critical("cannot listen on {} (--listen): address in use or not local",
                     config.listen);
    return kExitFailure;
  }

  std::unique_ptr<rotsync::metrics::MetricsServer> metrics_server;
  std::string metrics_address;
  if (!config.metrics_listen.empty()) {
    auto started = rotsync::metrics::MetricsServer::start(config.metrics_listen, metrics);
    if (!started.ok()) {
      spdlog::critical("cannot serve metrics on {} (--metrics-listen): {}",
                       config.metrics_listen, std::string(started.status().message()));
      server->Shutdown();
      return kExitFailure;
    }
    metrics_server = std::move(*started);
    metrics_address = with_port(config.metrics_listen, metrics_server->port());
  }

  for (auto& d : drivers) d->start();
  std::unique_ptr<rotsync::rotsyncd::DemoRoom> demo;
  if (!config.demo_room.empty()) {
    auto created = rotsync::rotsyncd::DemoRoom::start(config, service);
    if (!created.ok()) {
      spdlog::critical("cannot create the demo room (--demo-room): {}",
                       std::string(created.status().message()));
      for (auto& d : drivers) d->stop();
      server->Shutdown();
      return kExitFailure;
    }
    demo = std::move(*created);
  }
  auto* health = server->GetHealthCheckService();
  health->SetServingStatus(kServiceName, true);

  const std::string listen_address = with_port(config.listen, port);
  const bool loopback = rotsync::config::is_loopback_host(config.listen);
  const bool authenticated = tokens || config.tls_client_auth != rotsync::config::TlsClientAuth::kNone;
  std::unique_ptr<OpenServerWarning> open_warning;
  if (!loopback && !authenticated) open_warning = std::make_unique<OpenServerWarning>(listen_address);
  if (!loopback && tokens && config.tls_cert.empty()) {
    spdlog::warn("bearer tokens reach {} over plaintext: put TLS in front of it, or give "
                 "--tls-cert and --tls-key", listen_address);
  }
  spdlog::info("serving rotsync.v1 on {} ({}, {}; tick {} Hz default), metrics on {}",
               listen_address, config.tls_cert.empty() ? "plaintext" : "TLS",
               tokens ? "tokens required"
               : authenticated ? "client certificates required"
                               : "no authentication",
               config.tick_hz, metrics_address.empty() ? "off" : metrics_address);
  nlohmann::json ready = {{"event", "ready"},
                          {"listen", listen_address},
                          {"metrics_listen", metrics_address},
                          {"tls", !config.tls_cert.empty()},
                          {"pid", static_cast<long>(getpid())}};
  std::cout << ready.dump() << std::endl;  // flushed: scripts wait for it

  int signal_number = 0;
  for (;;) {
    sigwait(&signals, &signal_number);
    if (signal_number != SIGHUP) break;
    if (key_reloader) {
      key_reloader->reload_now();
    } else {
      spdlog::info("SIGHUP received: no --auth-keys to reload");
    }
  }
  spdlog::info("{} received: shutting down (grace {} ms, {} open streams)",
               signal_number == SIGINT ? "SIGINT" : "SIGTERM", config.shutdown_grace.count(),
               service.open_streams());

  health->SetServingStatus(false);
  demo.reset();
  service.begin_shutdown();
  if (!service.wait_idle(std::chrono::system_clock::now() + config.shutdown_grace)) {
    spdlog::warn("{} streams still open after the grace: cancelled", service.open_streams());
  }
  server->Shutdown(std::chrono::system_clock::now());
  for (auto& d : drivers) d->stop();
  metrics_server.reset();
  spdlog::info("stopped");
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  // Debian's Abseil is built without NDEBUG, so absl::Mutex (which gRPC
  // uses for all its locks) records every lock order in a deadlock
  // graph: 2-7% of rotsyncd's CPU samples in the load runs (docs/BENCHMARKS.md).
  // Off before any thread starts.
  absl::SetMutexDeadlockDetectionMode(absl::OnDeadlockCycle::kIgnore);
  // Before any thread starts (gRPC's, the tick thread), so that every thread
  // inherits the mask and the signals reach only sigwait() in serve().
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGHUP);  // reload the token keys
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  auto parsed = rotsync::rotsyncd::parse_flags(argc, argv, std::cout, std::cerr);
  if (!parsed.config) return parsed.exit_code;
  const rotsync::config::ServerConfig& config = *parsed.config;

  spdlog::set_default_logger(rotsync::rotsyncd::make_logger(config));
  google::protobuf::SetLogHandler(&protobuf_log);
  if (!parsed.config_file.empty()) spdlog::info("settings read from {}", parsed.config_file);
  return serve(config, stop_signals);
}
