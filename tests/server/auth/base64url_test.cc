#include "server/auth/base64url.h"

#include <optional>
#include <random>
#include <string>

#include <gtest/gtest.h>

namespace rotsync::auth {
namespace {

constexpr std::string_view kAlphabet =
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";

int value_of(char c) { return static_cast<int>(kAlphabet.find(c)); }

TEST(Base64url, Rfc4648Vectors) {
  // RFC 4648 section 10, without the padding.
  const std::pair<std::string, std::string> cases[] = {
      {"", ""},          {"f", "Zg"},        {"fo", "Zm8"},         {"foo", "Zm9v"},
      {"foob", "Zm9vYg"}, {"fooba", "Zm9vYmE"}, {"foobar", "Zm9vYmFy"}};
  for (const auto& [bytes, text] : cases) {
    EXPECT_EQ(base64url_encode(bytes), text);
    EXPECT_EQ(base64url_decode(text), std::optional<std::string>(bytes)) << text;
  }
}

TEST(Base64url, UsesTheUrlSafeAlphabet) {
  // 0xFB 0xFF is "+/8" in the standard alphabet.
  EXPECT_EQ(base64url_encode("\xFB\xFF"), "-_8");
  EXPECT_EQ(base64url_decode("-_8"), std::optional<std::string>("\xFB\xFF"));
  std::string all;
  for (int b = 0; b < 256; ++b) all += static_cast<char>(b);
  const std::string text = base64url_encode(all);
  EXPECT_EQ(text.find_first_not_of(kAlphabet), std::string::npos);
  EXPECT_EQ(base64url_decode(text), std::optional<std::string>(all));
}

TEST(Base64url, RoundTripsEveryLength) {
  std::mt19937 rng(20240601);
  for (std::size_t n = 0; n <= 100; ++n) {
    std::string bytes(n, '\0');
    for (char& c : bytes) c = static_cast<char>(rng() & 0xFF);
    const std::string text = base64url_encode(bytes);
    EXPECT_EQ(text.size(), (n * 4 + 2) / 3);
    EXPECT_EQ(base64url_decode(text), std::optional<std::string>(bytes)) << n;
  }
}

TEST(Base64url, RefusesPaddingAndOtherAlphabets) {
  for (const char* bad : {"Zg==", "Zg=", "Zm8=", "Zm9v====", "+/8", "Zm9v+A", "Zm9v/w",
                          "Zm9 v", " Zm9v", "Zm9v\n", "Zm9v\t", "Zm9v\r\n", "Zm.9",
                          "Zm9v\xC3\xA9"}) {
    EXPECT_EQ(base64url_decode(bad), std::nullopt) << bad;
  }
  EXPECT_EQ(base64url_decode(std::string_view("Zm\0v", 4)), std::nullopt);
  // Every byte outside the alphabet, in every position of a group.
  for (int b = 0; b < 256; ++b) {
    const char c = static_cast<char>(b);
    if (kAlphabet.find(c) != std::string_view::npos) continue;
    for (std::size_t pos = 0; pos < 4; ++pos) {
      std::string text = "AAAA";
      text[pos] = c;
      EXPECT_EQ(base64url_decode(text), std::nullopt) << b << " at " << pos;
    }
  }
}

TEST(Base64url, RefusesALoneFinalCharacter) {
  EXPECT_EQ(base64url_decode("Z"), std::nullopt);
  EXPECT_EQ(base64url_decode("Zm9vY"), std::nullopt);
  EXPECT_EQ(base64url_decode("Zm9vYmFyZ"), std::nullopt);
}

// Each byte string has exactly one accepted text: of the 64 possible last
// characters of a 2- or 3-character final group, only those whose unused
// bits are zero decode, and they encode back to themselves.
TEST(Base64url, AcceptsOnlyTheCanonicalLastCharacter) {
  for (const char first : kAlphabet) {
    for (const char last : kAlphabet) {
      const std::string two = {first, last};
      const bool canonical2 = (value_of(last) & 0x0F) == 0;
      const std::optional<std::string> d2 = base64url_decode(two);
      EXPECT_EQ(d2.has_value(), canonical2) << two;
      if (d2) {
        EXPECT_EQ(base64url_encode(*d2), two);
      }

      const std::string three = {'Q', first, last};
      const bool canonical3 = (value_of(last) & 0x03) == 0;
      const std::optional<std::string> d3 = base64url_decode(three);
      EXPECT_EQ(d3.has_value(), canonical3) << three;
      if (d3) {
        EXPECT_EQ(base64url_encode(*d3), three);
      }
    }
  }
  EXPECT_EQ(base64url_decode("Zh"), std::nullopt);   // "f" is "Zg"
  EXPECT_EQ(base64url_decode("Zm9"), std::nullopt);  // "fo" is "Zm8"
}

}  // namespace
}  // namespace rotsync::auth
