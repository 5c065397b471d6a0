// The health subcommand: the standard gRPC health check, for scripts and
// container health checks (docker/Dockerfile's HEALTHCHECK).
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "cli/output.h"
#include "cli/rpc_common.h"
#include "cli/rpc_subcommands.h"
#include "cli/run.h"
#include "rotsync/client/client.h"

namespace rotsync::cli::rpc_internal {

void add_health(CLI::App& app, const Env& env) {
  struct Options {
    Common common;
    std::string service;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("health", "Ask the server's gRPC health service");
  add_notes(cmd,
            "Prints SERVING, NOT_SERVING, SERVICE_UNKNOWN or UNKNOWN (--json: "
            "{\"service\": ..., \"status\": ...}) and exits 0 only for SERVING, 1 "
            "otherwise: a health check command. rotsyncd turns NOT_SERVING when it "
            "begins to shut down. Without --service, the server as a whole; "
            "rotsync.v1.RotsyncService for the service.");
  cmd->add_option("--service", o->service, "Service name (default: the whole server)")
      ->option_text("NAME");
  add_common(cmd, o->common);
  set_body(cmd, env, [o, env] {
    const client::HealthStatus s = or_fail(connect(o->common).health(o->service));
    const std::string name = client::health_status_name(s);
    print(env, o->common.json, Json{{"service", o->service}, {"status", name}}, name + "\n");
    if (s != client::HealthStatus::kServing) *env.exit_status = kExitFailure;
  });
}

}  // namespace rotsync::cli::rpc_internal
