#include "tests/server/rotsyncd/test_support.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <system_error>

namespace rotsync::rotsyncd::testing {

Outcome parse(const std::vector<std::string>& args, const Env& env) {
  std::vector<const char*> argv{"rotsyncd"};
  for (const std::string& a : args) argv.push_back(a.c_str());
  std::ostringstream out;
  std::ostringstream err;
  Outcome o;
  const EnvLookup lookup = [&env, &o](const std::string& name) -> std::optional<std::string> {
    o.env_asked.push_back(name);
    const auto it = env.find(name);
    if (it == env.end()) return std::nullopt;
    return it->second;
  };
  o.result = parse_flags(static_cast<int>(argv.size()), argv.data(), out, err, lookup);
  o.out = out.str();
  o.err = err.str();
  return o;
}

TempDir::TempDir() {
  static std::atomic<unsigned> counter{0};
  std::random_device random;
  const std::string name = "rotsyncd_config_test_" + std::to_string(::getpid()) + "_" +
                           std::to_string(counter++) + "_" + std::to_string(random());
  path_ = std::filesystem::temp_directory_path() / name;
  if (!std::filesystem::create_directory(path_)) {
    throw std::runtime_error("temporary directory exists: " + path_.string());
  }
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::string TempDir::write(const std::string& name, const std::string& content) const {
  const std::filesystem::path file = path_ / name;
  std::ofstream(file, std::ios::binary) << content;
  return file.string();
}

std::string toml_quoted(const std::string& text) {
  std::string q = "\"";
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      q += '\\';
      q += c;
    } else if (u < 0x20 || u == 0x7F) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(u));
      q += buf;
    } else {
      q += c;
    }
  }
  return q + "\"";
}

std::string toml_line(const Setting& setting, const std::string& value) {
  switch (setting.kind) {
    case ValueKind::kWhole:
    case ValueKind::kReal:
    case ValueKind::kBool:
      return setting.name + " = " + value;
    case ValueKind::kList: {
      std::string array = "[";
      std::size_t start = 0;
      while (!value.empty()) {
        const std::size_t comma = value.find(',', start);
        if (start > 0) array += ", ";
        array += toml_quoted(value.substr(start, comma - start));
        if (comma == std::string::npos) break;
        start = comma + 1;
      }
      return setting.name + " = " + array + "]";
    }
    case ValueKind::kText:
    case ValueKind::kChoice:
    case ValueKind::kDuration:
      break;
  }
  return setting.name + " = " + toml_quoted(value);
}

std::map<std::string, std::string> values_of(const config::ServerConfig& config) {
  std::map<std::string, std::string> v;
  for (const Setting& s : config::settings()) v[s.name] = s.get(config);
  return v;
}

config::ServerConfig example_config() {
  config::ServerConfig c;
  for (const Setting& s : config::settings()) {
    if (!s.set(c, s.example).empty()) throw std::logic_error("bad example for " + s.name);
  }
  return c;
}

}  // namespace rotsync::rotsyncd::testing
