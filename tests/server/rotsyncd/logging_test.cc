// The "rotsyncd" logger's two line formats, and that a JSON line stays one
// parsable JSON object whatever the message holds.
#include "server/rotsyncd/logging.h"

#include <gtest/gtest.h>

#include <chrono>
#include <ctime>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>
#include <spdlog/sinks/ostream_sink.h>

namespace rotsync::rotsyncd {
namespace {

using namespace std::string_literals;

config::ServerConfig with(config::LogFormat format, const std::string& level = "trace") {
  config::ServerConfig c;
  c.log_format = format;
  c.log_level = level;
  return c;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  EXPECT_TRUE(text.empty() || text.back() == '\n');
  return lines;
}

// Seconds between a "2026-12-15T19:20:01..." UTC timestamp and now.
double seconds_from_now(const std::string& ts) {
  std::tm tm{};
  EXPECT_EQ(std::sscanf(ts.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d", &tm.tm_year, &tm.tm_mon,
                        &tm.tm_mday, &tm.tm_hour, &tm.tm_min, &tm.tm_sec),
            6)
      << ts;
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  const std::time_t t = timegm(&tm);
  const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  return std::difftime(now, t);
}

struct Hostile {
  std::string message;
  std::string expected;  // what msg reads as, once parsed
};

const std::vector<Hostile>& hostile() {
  static const std::vector<Hostile> cases = {
      {"plain", "plain"},
      {"say \"hi\"", "say \"hi\""},
      {"C:\\path\\", "C:\\path\\"},
      {"two\nlines\r\n", "two\nlines\r\n"},
      {"tab\tbell\a esc\x1b[31m del\x7f nul\0!"s, "tab\tbell\a esc\x1b[31m del\x7f nul\0!"s},
      {"\"}, {\"level\":\"critical\"", "\"}, {\"level\":\"critical\""},
      {"valid: \xC3\xA9 \xE2\x82\xAC \xF0\x9D\x84\x9E", "valid: \xC3\xA9 \xE2\x82\xAC \xF0\x9D\x84\x9E"},
      {"C1 csi \xC2\x9B" "31m", "C1 csi \xC2\x9B" "31m"},
      {"bad \xFF\xFE bytes", "bad \xEF\xBF\xBD\xEF\xBF\xBD bytes"},
      {"overlong \xC0\xAF", "overlong \xEF\xBF\xBD\xEF\xBF\xBD"},
      {"surrogate \xED\xA0\x80", "surrogate \xEF\xBF\xBD\xEF\xBF\xBD\xEF\xBF\xBD"},
      {"too big \xF4\x90\x80\x80", "too big \xEF\xBF\xBD\xEF\xBF\xBD\xEF\xBF\xBD\xEF\xBF\xBD"},
      {"cut \xE2\x82", "cut \xEF\xBF\xBD\xEF\xBF\xBD"},
      {"lone continuation \x80 end", "lone continuation \xEF\xBF\xBD end"},
      {"{} braces {:d}", "{} braces {:d}"},
      {"", ""},
  };
  return cases;
}

TEST(JsonLog, EveryLineIsOneJsonObject) {
  std::ostringstream out;
  const auto logger = make_logger(with(config::LogFormat::kJson), out);
  for (const Hostile& h : hostile()) logger->info(h.message);
  const std::vector<std::string> lines = lines_of(out.str());
  ASSERT_EQ(lines.size(), hostile().size()) << out.str();
  const std::regex ts(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{6}Z)");
  for (std::size_t i = 0; i < lines.size(); ++i) {
    SCOPED_TRACE(lines[i]);
    nlohmann::json j;
    ASSERT_NO_THROW(j = nlohmann::json::parse(lines[i]));  // strict: valid UTF-8 too
    ASSERT_TRUE(j.is_object());
    EXPECT_EQ(j.size(), 4u);
    EXPECT_EQ(j.at("level"), "info");
    EXPECT_EQ(j.at("logger"), "rotsyncd");
    EXPECT_EQ(j.at("msg").get<std::string>(), hostile()[i].expected);
    const std::string t = j.at("ts");
    EXPECT_TRUE(std::regex_match(t, ts)) << t;
    EXPECT_LT(std::abs(seconds_from_now(t)), 60.0) << "not UTC? " << t;
    // Nothing a terminal acts on reaches it raw.
    for (const char c : lines[i]) {
      EXPECT_FALSE(static_cast<unsigned char>(c) < 0x20 || c == 0x7F) << int{c};
    }
    EXPECT_EQ(lines[i].find("\xC2\x9B"), std::string::npos);
  }
  EXPECT_EQ(lines[0].rfind("{\"ts\":\"", 0), 0u);
  EXPECT_NE(lines[0].find("Z\",\"level\":\"info\",\"logger\":\"rotsyncd\",\"msg\":\"plain\"}"),
            std::string::npos)
      << lines[0];
}

TEST(JsonLog, LevelNamesAndFiltering) {
  std::ostringstream out;
  const auto logger = make_logger(with(config::LogFormat::kJson, "warn"), out);
  logger->trace("t");
  logger->debug("d");
  logger->info("i");
  logger->warn("w");
  logger->error("e");
  logger->critical("c");
  std::vector<std::string> levels;
  for (const std::string& line : lines_of(out.str())) {
    levels.push_back(nlohmann::json::parse(line).at("level"));
  }
  EXPECT_EQ(levels, (std::vector<std::string>{"warn", "error", "critical"}));

  std::ostringstream all;
  const auto verbose = make_logger(with(config::LogFormat::kJson, "trace"), all);
  verbose->trace("t");
  verbose->debug("d");
  EXPECT_EQ(lines_of(all.str()).size(), 2u);
  EXPECT_EQ(nlohmann::json::parse(lines_of(all.str())[0]).at("level"), "trace");

  std::ostringstream none;
  make_logger(with(config::LogFormat::kJson, "off"), none)->critical("c");
  EXPECT_EQ(none.str(), "");
}

TEST(JsonLog, SafeFromManyThreads) {
  std::ostringstream out;
  const auto logger = make_logger(with(config::LogFormat::kJson), out);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&logger, t] {
      for (int i = 0; i < 250; ++i) logger->info("thread {} line {} \"quoted\"\n", t, i);
    });
  }
  for (std::thread& t : threads) t.join();
  const std::vector<std::string> lines = lines_of(out.str());
  ASSERT_EQ(lines.size(), 1000u);
  for (const std::string& line : lines) {
    EXPECT_TRUE(nlohmann::json::accept(line)) << line;
  }
}

TEST(HumanLog, Shape) {
  std::ostringstream out;
  const auto logger = make_logger(with(config::LogFormat::kHuman, "trace"), out);
  logger->info("listening on {}", "127.0.0.1:50051");
  logger->warn("w");
  logger->critical("c");
  logger->debug("two\nlines\x1b[2J \xFF");
  const std::vector<std::string> lines = lines_of(out.str());
  ASSERT_EQ(lines.size(), 4u) << out.str();
  const std::string stamp = R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z )";
  EXPECT_TRUE(std::regex_match(lines[0], std::regex(stamp + "info  rotsyncd: listening on 127\\.0\\.0\\.1:50051")))
      << lines[0];
  EXPECT_TRUE(std::regex_match(lines[1], std::regex(stamp + "warn  rotsyncd: w"))) << lines[1];
  EXPECT_TRUE(std::regex_match(lines[2], std::regex(stamp + "critical rotsyncd: c"))) << lines[2];
  EXPECT_EQ(lines[3].substr(25), "debug rotsyncd: two\\nlines\\x1b[2J \xEF\xBF\xBD");
  EXPECT_LT(std::abs(seconds_from_now(lines[0])), 60.0) << "not UTC? " << lines[0];
}

TEST(Logger, NameLevelAndSinks) {
  config::ServerConfig c;
  c.log_level = "error";
  const auto logger = make_logger(c);
  EXPECT_EQ(logger->name(), "rotsyncd");
  EXPECT_EQ(logger->level(), spdlog::level::err);
  ASSERT_EQ(logger->sinks().size(), 1u);

  std::ostringstream out;
  const auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out);
  const auto mine = make_logger(with(config::LogFormat::kJson, "info"), sink);
  mine->info("via sink");
  mine->flush();
  EXPECT_EQ(nlohmann::json::parse(out.str()).at("msg"), "via sink");
}

TEST(Logger, LevelNames) {
  EXPECT_EQ(log_level("trace"), spdlog::level::trace);
  EXPECT_EQ(log_level("debug"), spdlog::level::debug);
  EXPECT_EQ(log_level("info"), spdlog::level::info);
  EXPECT_EQ(log_level("warn"), spdlog::level::warn);
  EXPECT_EQ(log_level("error"), spdlog::level::err);
  EXPECT_EQ(log_level("critical"), spdlog::level::critical);
  EXPECT_EQ(log_level("off"), spdlog::level::off);
  EXPECT_THROW(log_level("warning"), std::invalid_argument);
  EXPECT_THROW(log_level(""), std::invalid_argument);
}

}  // namespace
}  // namespace rotsync::rotsyncd
