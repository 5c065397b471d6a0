// ServerConfig: every setting of rotsyncd, with its default.
//
// main() fills it from flags, environment and a config file (flags override
// environment override file: server/rotsyncd/flags.h) and calls validate()
// before anything starts; a bad setting stops the start with a message that
// names it. Nothing below main() reads flags, environment or files.
//
// Each field has one row in the settings table (settings_table.h): its
// name, help, bounds and text form. The bounds live there, once; validate()
// walks the table and then checks what involves several settings.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace rotsync::config {

struct Setting;  // settings_table.h

enum class LogFormat { kHuman, kJson };

// Why a configuration is not valid.
struct ConfigError {
  // The settings at fault, the one the message starts with first; never
  // empty. The message names each by its flag.
  std::vector<const Setting*> settings;
  // One line: "--tick-hz is 500; it must be from 1 to 240 (hertz)".
  std::string message;
};

struct ServerConfig {
  // gRPC listen address, host:port. 127.0.0.1 by default: rotsyncd only
  // listens beyond the machine when told to (0.0.0.0:50051 in a container).
  std::string listen = "127.0.0.1:50051";
  // Default tick rate of new rooms, hertz.
  double tick_hz = 60;
  // Limits.
  std::uint32_t max_rooms = 1000;
  std::uint32_t max_objects_per_room = 100'000;
  std::uint32_t max_streams = 20'000;       // Subscribe + Sync + PushTargets
  std::uint32_t max_message_bytes = 4 << 20;  // largest request accepted
  std::uint32_t max_id_bytes = 128;           // room and object ids, owners
  std::uint32_t max_batch_targets = 100'000;  // per BatchSetTargets / message
  // Frames a slow subscriber may have queued (behind the one being written)
  // before it is sent a coalesced frame instead: 8 is 133 ms at 60 Hz, slack
  // for a client's scheduling jitter. Frames are shared between streams, so
  // a deeper queue costs a reference per frame, not a copy.
  std::uint32_t max_queued_frames = 8;
  // An idle stream (its room's ticks change nothing it watches) is sent an
  // empty frame only when it has been sent nothing for this long: a
  // heartbeat, not 60 empty writes a second per stream. Milliseconds,
  // rounded up to whole ticks of the room; 0: an empty frame every tick.
  std::uint32_t idle_frame_interval_ms = 1000;
  // Logging.
  std::string log_level = "info";  // trace debug info warn error critical off
  LogFormat log_format = LogFormat::kHuman;
  // Prometheus metrics listen address, host:port; empty disables.
  std::string metrics_listen = "127.0.0.1:9464";
  // On SIGTERM/SIGINT: how long open streams get to end before exit.
  std::chrono::milliseconds shutdown_grace{5000};
  // Tick threads (rooms are spread over them); 0 = one per core.
  std::uint32_t tick_threads = 1;
  // A room of turning objects created at start (./scripts/run); empty: none.
  std::string demo_room;

  // nullopt when valid; otherwise the first problem: each setting's own
  // bound in table order, then the checks between settings.
  std::optional<ConfigError> validate() const;
};

// Bounds of tick_hz, shared by its row and the codec (CreateRoom's rate).
inline constexpr double kMinTickHz = 1;
inline constexpr double kMaxTickHz = 240;

}  // namespace rotsync::config
