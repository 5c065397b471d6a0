#include "server/config/server_config.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "server/config/settings_table.h"

namespace rotsync::config {
namespace {

// The message, or "" when valid.
std::string rejected(const ServerConfig& c) {
  const std::optional<ConfigError> e = c.validate();
  if (!e) return "";
  EXPECT_FALSE(e->settings.empty()) << e->message;
  return e->message;
}

// The names of the settings the error is about, or {} when valid.
std::vector<std::string> named(const ServerConfig& c) {
  const std::optional<ConfigError> e = c.validate();
  std::vector<std::string> names;
  if (e) {
    for (const Setting* s : e->settings) names.push_back(s->name);
  }
  return names;
}

using Names = std::vector<std::string>;

TEST(ServerConfig, DefaultsAreValid) { EXPECT_EQ(rejected(ServerConfig{}), ""); }

TEST(ServerConfig, TickRateBounds) {
  ServerConfig c;
  for (double ok : {1.0, 60.0, 240.0}) {
    c.tick_hz = ok;
    EXPECT_EQ(rejected(c), "") << ok;
  }
  for (double bad : {0.0, 0.5, 240.5, -60.0, std::nan(""), double{INFINITY}}) {
    c.tick_hz = bad;
    const std::string m = rejected(c);
    EXPECT_NE(m.find("--tick-hz"), std::string::npos) << bad << ": " << m;
    EXPECT_NE(m.find("240"), std::string::npos) << m;
  }
  c.tick_hz = 500;
  EXPECT_EQ(rejected(c), "--tick-hz is 500; it must be from 1 to 240 (hertz)");
}

TEST(ServerConfig, ReportsTheSettingAtFault) {
  ServerConfig c;
  c.max_queued_frames = 0;
  const std::optional<ConfigError> e = c.validate();
  ASSERT_TRUE(e.has_value());
  ASSERT_EQ(e->settings.size(), 1u);
  EXPECT_EQ(e->settings.front(), find_setting("max-queued-frames"));
  EXPECT_EQ(e->message, "--max-queued-frames is 0; it must be from 1 to 64");
}

TEST(ServerConfig, ListenAddresses) {
  ServerConfig c;
  c.insecure = true;  // the form alone, not whether it reaches beyond loopback
  for (const char* ok : {"127.0.0.1:50051", "0.0.0.0:0", "[::1]:50051", "localhost:1"}) {
    c.listen = ok;
    EXPECT_EQ(rejected(c), "") << ok;
  }
  for (const char* bad : {"", "127.0.0.1", ":50051", "127.0.0.1:70000", "::1:50051",
                          "host:port", "127.0.0.1:-1"}) {
    c.listen = bad;
    EXPECT_EQ(named(c), Names{"listen"}) << bad << ": " << rejected(c);
  }
  c = ServerConfig{};
  c.metrics_listen = "";
  EXPECT_EQ(rejected(c), "");  // metrics off
  c.metrics_listen = "nope";
  EXPECT_NE(rejected(c).find("--metrics-listen"), std::string::npos);
}

TEST(ServerConfig, LimitsAndLogging) {
  ServerConfig c;
  c.max_rooms = 0;
  EXPECT_NE(rejected(c).find("--max-rooms"), std::string::npos);
  c = ServerConfig{};
  c.max_message_bytes = 10;
  EXPECT_NE(rejected(c).find("--max-message-bytes"), std::string::npos);
  c = ServerConfig{};
  c.log_level = "verbose";
  const std::string m = rejected(c);
  EXPECT_NE(m.find("--log-level"), std::string::npos);
  EXPECT_NE(m.find("'verbose'"), std::string::npos);
  c = ServerConfig{};
  c.shutdown_grace = std::chrono::milliseconds(-1);
  EXPECT_NE(rejected(c).find("--shutdown-grace-ms"), std::string::npos);
  c = ServerConfig{};
  c.auth_issuers = {"a", ""};
  EXPECT_EQ(rejected(c), "--auth-issuers has an empty entry");
}

TEST(ServerConfig, NewDefaults) {
  const ServerConfig c;
  EXPECT_EQ(c.auth_keys, "");
  EXPECT_EQ(c.auth_audience, "rotsync");
  EXPECT_TRUE(c.auth_issuers.empty());
  EXPECT_EQ(c.auth_leeway, std::chrono::seconds(30));
  EXPECT_EQ(c.auth_max_ttl, std::chrono::hours(24));
  EXPECT_EQ(c.auth_cache_size, 10'000u);
  EXPECT_EQ(c.auth_reload_interval, std::chrono::seconds(2));
  EXPECT_TRUE(c.auth_backend_principals.empty());
  EXPECT_EQ(c.tls_cert, "");
  EXPECT_EQ(c.tls_key, "");
  EXPECT_EQ(c.tls_client_ca, "");
  EXPECT_EQ(c.tls_client_auth, TlsClientAuth::kNone);
  EXPECT_EQ(c.tls_reload_interval, std::chrono::seconds(10));
  EXPECT_FALSE(c.insecure);
  EXPECT_EQ(c.limit_rpcs_per_s, 1000);
  EXPECT_EQ(c.limit_rpc_burst, 2000u);
  EXPECT_EQ(c.limit_targets_per_s, 200'000);
  EXPECT_EQ(c.limit_target_burst, 200'000u);
  EXPECT_EQ(c.limit_updates_per_s, 1'000'000);
  EXPECT_EQ(c.limit_update_burst, 1'000'000u);
  EXPECT_EQ(c.limit_streams, 100u);
  EXPECT_EQ(c.limit_rooms, 100u);
  EXPECT_EQ(c.limit_stream_throttle, std::chrono::seconds(5));
  EXPECT_EQ(c.max_pending_commands, 1'000'000u);
  EXPECT_EQ(c.max_pending_commands_per_principal, 250'000u);
  EXPECT_EQ(c.max_concurrent_streams, 1000u);
  EXPECT_EQ(c.keepalive_time, std::chrono::seconds(60));
  EXPECT_EQ(c.keepalive_timeout, std::chrono::seconds(20));
  EXPECT_EQ(c.min_ping_interval, std::chrono::seconds(10));
  EXPECT_EQ(c.max_ping_strikes, 2u);
  EXPECT_EQ(c.max_connection_idle.count(), 0);
  EXPECT_EQ(c.max_connection_age.count(), 0);
  EXPECT_EQ(c.max_connection_age_grace.count(), 0);
  EXPECT_EQ(c.max_header_bytes, 16384u);
  EXPECT_EQ(c.handshake_timeout, std::chrono::seconds(10));
  EXPECT_EQ(c.memory_quota_mb, 2048u);
}

// --- checks between settings ----------------------------------------------------

TEST(CrossChecks, DemoRoomFitsTheIdLimit) {
  ServerConfig c;
  c.demo_room = "abcde";
  c.max_id_bytes = 4;
  EXPECT_EQ(rejected(c), "--demo-room is 'abcde'; it must be at most --max-id-bytes (4) bytes");
  EXPECT_EQ(named(c), (Names{"demo-room", "max-id-bytes"}));
  c.max_id_bytes = 5;
  EXPECT_EQ(rejected(c), "");
}

TEST(CrossChecks, PendingCommandsPerPrincipalAtMostTheRoomsLimit) {
  ServerConfig c;
  c.max_pending_commands = 100;
  c.max_pending_commands_per_principal = 101;
  EXPECT_EQ(rejected(c),
            "--max-pending-commands-per-principal is 101; it must be at most "
            "--max-pending-commands (100)");
  EXPECT_EQ(named(c), (Names{"max-pending-commands-per-principal", "max-pending-commands"}));
  c.max_pending_commands_per_principal = 100;
  EXPECT_EQ(rejected(c), "");
}

// A configuration serving TLS with client certificates required.
ServerConfig mutual_tls() {
  ServerConfig c;
  c.tls_cert = "server.pem";
  c.tls_key = "server.key";
  c.tls_client_ca = "clients.pem";
  c.tls_client_auth = TlsClientAuth::kRequire;
  return c;
}

TEST(CrossChecks, TlsCertificateAndKeyGoTogether) {
  EXPECT_EQ(rejected(mutual_tls()), "");
  ServerConfig c;
  c.tls_cert = "server.pem";
  EXPECT_EQ(rejected(c), "--tls-cert needs --tls-key (the certificate's private key)");
  EXPECT_EQ(named(c), (Names{"tls-cert", "tls-key"}));
  c = ServerConfig{};
  c.tls_key = "server.key";
  EXPECT_EQ(rejected(c), "--tls-key needs --tls-cert (the certificate chain of the key)");
  EXPECT_EQ(named(c), (Names{"tls-key", "tls-cert"}));
  c.tls_cert = "server.pem";
  EXPECT_EQ(rejected(c), "");  // TLS without client certificates
}

TEST(CrossChecks, ClientCertificatesNeedTlsAndTheirCas) {
  ServerConfig c = mutual_tls();
  c.tls_cert = c.tls_key = "";
  EXPECT_EQ(rejected(c),
            "--tls-client-ca needs --tls-cert and --tls-key: client certificates are only "
            "asked for over TLS");
  EXPECT_EQ(named(c), (Names{"tls-client-ca", "tls-cert", "tls-key"}));

  for (const auto& [mode, word] : {std::pair{TlsClientAuth::kRequest, "request"},
                                  std::pair{TlsClientAuth::kRequire, "require"}}) {
    c = mutual_tls();
    c.tls_client_auth = mode;
    EXPECT_EQ(rejected(c), "");
    c.tls_client_ca = "";
    EXPECT_EQ(rejected(c), std::string("--tls-client-auth ") + word +
                               " needs --tls-client-ca (the CAs that sign client certificates)");
    EXPECT_EQ(named(c), (Names{"tls-client-auth", "tls-client-ca"}));
  }

  c = mutual_tls();
  c.tls_client_auth = TlsClientAuth::kNone;
  EXPECT_EQ(rejected(c),
            "--tls-client-ca does nothing without --tls-client-auth request or require");
  EXPECT_EQ(named(c), (Names{"tls-client-ca", "tls-client-auth"}));
}

TEST(CrossChecks, BackendPrincipalsNeedClientCertificates) {
  ServerConfig c;
  c.auth_backend_principals = {"matchmaker"};
  EXPECT_EQ(rejected(c),
            "--auth-backend-principals needs --tls-client-auth request or require: backends "
            "are known by their client certificates");
  EXPECT_EQ(named(c), (Names{"auth-backend-principals", "tls-client-auth"}));
  c.auth_keys = "keys.jwks";  // tokens are no substitute
  EXPECT_EQ(named(c), (Names{"auth-backend-principals", "tls-client-auth"}));
  ServerConfig m = mutual_tls();
  m.auth_backend_principals = {"matchmaker"};
  EXPECT_EQ(rejected(m), "");
  m.tls_client_auth = TlsClientAuth::kRequest;
  EXPECT_EQ(rejected(m), "");
}

// --- safe by default ----------------------------------------------------------

TEST(SafeByDefault, BeyondLoopbackOnlyWithAuthenticationOrInsecure) {
  const std::string expected =
      "--listen 0.0.0.0:50051 reaches beyond this machine, but no authentication is "
      "configured: give --auth-keys FILE (tokens) or --tls-client-auth require with "
      "--tls-client-ca (client certificates), or pass --insecure to serve anyone who can "
      "reach the port";
  ServerConfig c;
  c.listen = "0.0.0.0:50051";
  EXPECT_EQ(rejected(c), expected);
  EXPECT_EQ(named(c), (Names{"listen", "insecure", "auth-keys", "tls-client-auth"}));

  for (const char* beyond : {"[::]:50051", "10.0.0.1:50051", "example.com:50051",
                             "127.0.0.1.example.com:1", "[::ffff:127.0.0.1]:50051"}) {
    c.listen = beyond;
    EXPECT_EQ(named(c).front(), "listen") << beyond;
  }
  for (const char* loopback : {"127.0.0.1:0", "127.5.6.7:50051", "[::1]:50051",
                               "localhost:50051", "LOCALHOST:1"}) {
    c.listen = loopback;
    EXPECT_EQ(rejected(c), "") << loopback;
  }

  c.listen = "0.0.0.0:50051";
  c.insecure = true;
  EXPECT_EQ(rejected(c), "");

  c = ServerConfig{};
  c.listen = "0.0.0.0:50051";
  c.auth_keys = "keys.jwks";
  EXPECT_EQ(rejected(c), "");

  ServerConfig m = mutual_tls();
  m.listen = "[::]:50051";
  EXPECT_EQ(rejected(m), "");
  m.tls_client_auth = TlsClientAuth::kRequest;  // counts as configured
  EXPECT_EQ(rejected(m), "");
}

}  // namespace
}  // namespace rotsync::config
