#include "server/text/utf8.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>

namespace rotsync::text {
namespace {

// The reference: RFC 3629's encoding table, written from the RFC, the other
// direction from the decoder under test. A byte string is valid UTF-8 when
// and only when it is the encoding of one scalar value (no surrogates,
// nothing above U+10FFFF); the exhaustive tests below hold the decoder to
// exactly that.
std::string encode(char32_t cp) {
  std::string s;
  if (cp < 0x80) {
    s += static_cast<char>(cp);
  } else if (cp < 0x800) {
    s += static_cast<char>(0xC0 | (cp >> 6));
    s += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    s += static_cast<char>(0xE0 | (cp >> 12));
    s += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    s += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    s += static_cast<char>(0xF0 | (cp >> 18));
    s += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    s += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    s += static_cast<char>(0x80 | (cp & 0x3F));
  }
  return s;
}

bool is_scalar(char32_t cp) { return cp <= 0x10FFFF && !(cp >= 0xD800 && cp <= 0xDFFF); }

// Whether `s` is exactly one valid character, by the reference: its first
// byte's sequence length, then a round trip.
bool reference_valid(const std::string& s, char32_t& cp) {
  const auto b0 = static_cast<unsigned char>(s[0]);
  std::size_t len = b0 < 0x80 ? 1 : (b0 >> 5) == 0x6 ? 2 : (b0 >> 4) == 0xE ? 3 : (b0 >> 3) == 0x1E ? 4 : 0;
  if (len != s.size()) return false;
  char32_t v = len == 1 ? b0 : b0 & (0x7F >> len);
  for (std::size_t k = 1; k < len; ++k) {
    const auto b = static_cast<unsigned char>(s[k]);
    if ((b & 0xC0) != 0x80) return false;
    v = (v << 6) | (b & 0x3F);
  }
  if (!is_scalar(v) || encode(v) != s) return false;  // overlong, surrogate, too big
  cp = v;
  return true;
}

TEST(Utf8, EveryScalarValueDecodesToItself) {
  for (char32_t cp = 0; cp <= 0x10FFFF; ++cp) {
    if (!is_scalar(cp)) continue;
    const std::string s = encode(cp);
    char32_t got = 0xFFFFFFFF;
    ASSERT_EQ(decode_utf8(s, 0, got), s.size()) << std::hex << static_cast<std::uint32_t>(cp);
    ASSERT_EQ(got, cp);
  }
}

TEST(Utf8, SurrogatesAndOverlongFormsAreRefused) {
  char32_t cp;
  for (char32_t s = 0xD800; s <= 0xDFFF; ++s) {
    ASSERT_EQ(decode_utf8(encode(s), 0, cp), 0u) << std::hex << static_cast<std::uint32_t>(s);
  }
  EXPECT_EQ(decode_utf8("\xC0\x80", 0, cp), 0u);          // U+0000 in two bytes
  EXPECT_EQ(decode_utf8("\xC1\xBF", 0, cp), 0u);          // U+007F in two bytes
  EXPECT_EQ(decode_utf8("\xE0\x9F\xBF", 0, cp), 0u);      // U+07FF in three
  EXPECT_EQ(decode_utf8("\xF0\x8F\xBF\xBF", 0, cp), 0u);  // U+FFFF in four
  EXPECT_EQ(decode_utf8("\xF4\x90\x80\x80", 0, cp), 0u);  // U+110000
  EXPECT_EQ(decode_utf8("\xF5\x80\x80\x80", 0, cp), 0u);
  EXPECT_EQ(decode_utf8("\xFF", 0, cp), 0u);
}

// Every string of one to three bytes: the decoder takes a whole character
// exactly when the reference says the string is one.
TEST(Utf8, AgreesWithTheReferenceOnEveryStringUpToThreeBytes) {
  std::string s;
  for (std::uint32_t n = 0; n < (1u << 24); ++n) {
    for (std::size_t len = 1; len <= 3; ++len) {
      if (len < 3 && (n >> (8 * len)) != 0) continue;
      s.assign(len, '\0');
      for (std::size_t k = 0; k < len; ++k) s[k] = static_cast<char>(n >> (8 * (len - 1 - k)));
      char32_t want = 0, got = 0;
      const bool valid = reference_valid(s, want);
      const std::size_t took = decode_utf8(s, 0, got);
      // A valid shorter prefix (an ASCII byte, say) is taken on its own.
      if (took != 0 && took < len) {
        char32_t prefix_cp;
        ASSERT_TRUE(reference_valid(s.substr(0, took), prefix_cp)) << n << " " << len;
        ASSERT_EQ(got, prefix_cp);
        continue;
      }
      ASSERT_EQ(took == len, valid) << "bytes " << std::hex << n << " length " << len;
      if (valid) {
        ASSERT_EQ(got, want);
      }
    }
  }
}

// Four-byte strings, a fixed-seed sample weighted to the lead bytes that
// can start one.
TEST(Utf8, AgreesWithTheReferenceOnFourByteStrings) {
  std::mt19937 rng(20261217);
  std::uniform_int_distribution<int> lead(0xEE, 0xF7), cont(0x70, 0xD0), any(0, 255);
  for (int i = 0; i < 2'000'000; ++i) {
    std::string s(4, '\0');
    s[0] = static_cast<char>(i % 8 == 0 ? any(rng) : lead(rng));
    for (int k = 1; k < 4; ++k) s[k] = static_cast<char>(i % 16 == 1 ? any(rng) : cont(rng));
    char32_t want = 0, got = 0;
    const bool valid = reference_valid(s, want);
    const std::size_t took = decode_utf8(s, 0, got);
    if (took != 0 && took < 4) continue;  // a shorter character first: covered above
    ASSERT_EQ(took == 4, valid) << std::hex << static_cast<unsigned>(static_cast<unsigned char>(s[0]));
    if (valid) {
      ASSERT_EQ(got, want);
    }
  }
}

TEST(Utf8, TheFaultIsTheFirstByteThatBreaksTheCharacter) {
  char32_t cp;
  std::size_t bad = 99;
  EXPECT_EQ(decode_utf8("a\xFF", 1, cp, &bad), 0u);
  EXPECT_EQ(bad, 1u);
  EXPECT_EQ(decode_utf8("\xE2\x82\x41", 0, cp, &bad), 0u);  // third byte not a continuation
  EXPECT_EQ(bad, 2u);
  EXPECT_EQ(decode_utf8("\xED\xA0\x80", 0, cp, &bad), 0u);  // a surrogate: its second byte
  EXPECT_EQ(bad, 1u);
  EXPECT_EQ(decode_utf8("x\xE2\x82", 1, cp, &bad), 0u);  // cut off at the end
  EXPECT_EQ(bad, 3u);
  EXPECT_EQ(decode_utf8("\xE2\x82\xAC", 0, cp, &bad), 3u);  // and a good one: U+20AC
  EXPECT_EQ(cp, U'\u20AC');
}

TEST(Utf8, ControlCharactersAreC0DelAndC1) {
  for (char32_t c = 0; c < 0x200; ++c) {
    const bool want = c < 0x20 || c == 0x7F || (c >= 0x80 && c <= 0x9F);
    EXPECT_EQ(is_control(c), want) << static_cast<std::uint32_t>(c);
  }
  EXPECT_FALSE(is_control(U'\u00A0'));
  EXPECT_FALSE(is_control(U'\U0010FFFF'));
}

}  // namespace
}  // namespace rotsync::text
