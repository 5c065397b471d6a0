#include "server/rotsyncd/key_reloader.h"

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>

#include "server/auth/key_set.h"
#include "server/metrics/metrics.h"

namespace rotsync::rotsyncd {
namespace {

std::string kid_list(const auth::KeySet& keys) {
  std::string out;
  for (const std::string& kid : keys.kids()) {
    if (!out.empty()) out += ", ";
    out += kid;
  }
  return out;
}

}  // namespace

absl::StatusOr<std::unique_ptr<KeyReloader>> KeyReloader::start(
    std::string path, std::chrono::milliseconds interval, auth::Authenticator& authenticator,
    metrics::Metrics* metrics) {
  const FileFingerprint before = FileFingerprint::of(path);
  auto keys = auth::KeySet::load(path);
  if (!keys.ok()) return keys.status();
  spdlog::info("token keys loaded from {}: {} key(s), kid {}", path, (*keys)->size(),
               kid_list(**keys));
  authenticator.set_keys(std::move(*keys));
  std::unique_ptr<KeyReloader> r(new KeyReloader(std::move(path), interval, authenticator, metrics));
  r->seen_ = before;
  r->thread_ = std::thread([p = r.get()] { p->run(); });
  return r;
}

KeyReloader::KeyReloader(std::string path, std::chrono::milliseconds interval,
                         auth::Authenticator& authenticator, metrics::Metrics* metrics)
    : path_(std::move(path)), interval_(interval), authenticator_(authenticator), metrics_(metrics) {}

KeyReloader::~KeyReloader() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void KeyReloader::reload_now() {
  {
    std::lock_guard lock(mu_);
    poked_ = true;
  }
  cv_.notify_all();
}

std::uint64_t KeyReloader::reloads() const {
  std::lock_guard lock(mu_);
  return reloads_;
}

std::uint64_t KeyReloader::failures() const {
  std::lock_guard lock(mu_);
  return failures_;
}

void KeyReloader::run() {
  for (;;) {
    bool poked = false;
    {
      std::unique_lock lock(mu_);
      const auto woken = [&] { return stopping_ || poked_; };
      if (interval_.count() > 0) {
        cv_.wait_for(lock, interval_, woken);
      } else {
        cv_.wait(lock, woken);
      }
      if (stopping_) return;
      poked = std::exchange(poked_, false);
    }
    if (poked) {
      reload("SIGHUP");
      continue;
    }
    if (FileFingerprint::of(path_) != seen_) reload("the file changed");
  }
}

void KeyReloader::reload(const char* why) {
  // Remember what was read before reading it: a change while loading is
  // seen by the next check.
  seen_ = FileFingerprint::of(path_);
  auto keys = auth::KeySet::load(path_);
  if (!keys.ok()) {
    spdlog::error("token keys not reloaded from {} ({}): {}; the keys in use stay", path_, why,
                  std::string(keys.status().message()));
    if (metrics_) metrics_->auth_keys_reloaded(false);
    std::lock_guard lock(mu_);
    ++failures_;
    return;
  }
  spdlog::info("token keys reloaded from {} ({}): {} key(s), kid {}", path_, why,
               (*keys)->size(), kid_list(**keys));
  authenticator_.set_keys(std::move(*keys));
  if (metrics_) metrics_->auth_keys_reloaded(true);
  std::lock_guard lock(mu_);
  ++reloads_;
}

}  // namespace rotsync::rotsyncd
