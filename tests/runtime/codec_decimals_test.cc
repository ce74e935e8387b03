// The codec carrying the decimals of text that has more digits than its floats ("%.6f" of
// doubles): EncodeClipValues' `decimals`, DecodeClipDecimals.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <random>

#include "mocapdb/runtime/clip_codec.h"

namespace mocapdb::runtime {
namespace {

ChannelLinks Unlinked(int channels) {
  ChannelLinks links;
  links.parent.assign(channels, -1);
  links.sibling.assign(channels, -1);
  return links;
}

// What a correctly rounding parser reads "digits e exp" as.
float Parse(int64_t digits, int exp, bool negative) {
  char text[48];
  const int n = std::snprintf(text, sizeof(text), "%s%llde%d", negative ? "-" : "",
                              static_cast<long long>(digits), exp);
  float v = 0;
  std::from_chars(text, text + n, v);
  return v;
}

// Frames x channels of "%.6f" text of doubles: decimals in millionths, most above 16 in
// magnitude, where a float keeps fewer digits. Returns the floats; `decimals` gets the ones whose
// text the float's own shortest decimal does not give back (found by printing the float).
std::vector<float> DoubleText(uint32_t frames, int channels, std::vector<ValueDecimal>* decimals) {
  std::mt19937 rng(11);
  std::vector<float> values;
  decimals->clear();
  for (uint32_t f = 0; f < frames; ++f) {
    for (int c = 0; c < channels; ++c) {
      const double x =
          (20.0 + 40.0 * c) * std::sin(0.05 * f + c) + 1e-3 * static_cast<int>(rng() % 1000);
      const int64_t micro = std::llround(std::fabs(x) * 1e6);
      const bool negative = x < 0;
      const float v = Parse(micro, -6, negative);
      values.push_back(v);
      char shortest[32];
      const auto r = std::to_chars(shortest, shortest + sizeof(shortest), v);
      double back = 0;
      std::from_chars(shortest, r.ptr, back);
      if (std::llround(std::fabs(back) * 1e6) != micro) {
        decimals->push_back({values.size() - 1, micro, -6, negative});
      }
    }
  }
  return values;
}

// The digits travel in the blob: DecodeClipDecimals gives back exactly the decimals the encoder
// said it carried (all of them here), the floats stay bit-exact, and the blob is hardly larger
// than without them (its steps are as fine either way).
TEST(CodecDecimals, TextDigitsComeBackFromTheBlob) {
  const uint32_t frames = 240;
  const int channels = 6;
  std::vector<ValueDecimal> decimals;
  const std::vector<float> values = DoubleText(frames, channels, &decimals);
  ASSERT_GT(decimals.size(), values.size() / 4);  // the case that used to go verbatim
  std::vector<uint8_t> plain, blob;
  std::vector<uint64_t> carried;
  ASSERT_TRUE(EncodeClipValues(values, frames, Unlinked(channels), {}, &plain).ok());
  const Status s =
      EncodeClipValues(values, frames, Unlinked(channels), {}, &blob, nullptr, decimals, &carried);
  ASSERT_TRUE(s.ok()) << s.message();
  ASSERT_EQ(carried.size(), decimals.size());
  for (size_t i = 0; i < decimals.size(); ++i) EXPECT_EQ(carried[i], decimals[i].value);

  std::vector<float> back;
  std::vector<ValueDecimal> decoded;
  ASSERT_TRUE(DecodeClipDecimals(blob, &back, &decoded).ok());
  ASSERT_EQ(back.size(), values.size());
  EXPECT_EQ(std::memcmp(back.data(), values.data(), values.size() * 4), 0);
  ASSERT_EQ(decoded.size(), decimals.size());
  for (size_t i = 0; i < decimals.size(); ++i) {
    // The same number, without trailing zeros.
    ValueDecimal want = decimals[i];
    while (want.digits != 0 && want.digits % 10 == 0) want.digits /= 10, ++want.exp;
    EXPECT_EQ(decoded[i], want) << i;
  }
  EXPECT_LT(blob.size() * 100, plain.size() * 115) << plain.size();

  // A blob without carried decimals gives none back.
  ASSERT_TRUE(DecodeClipDecimals(plain, &back, &decoded).ok());
  EXPECT_TRUE(decoded.empty());
}

// A channel carries the digits where a decimal system can code them: a constant one too (coded
// as varying, a residual of 0 per frame), not one whose text has 18 digits, which is coded as
// without them. A constant whose decimals are its float's shortest stays a constant.
TEST(CodecDecimals, WhichChannelsCarryThem) {
  const uint32_t frames = 30;
  const int channels = 4;
  std::vector<float> values;
  std::vector<ValueDecimal> decimals;
  for (uint32_t f = 0; f < frames; ++f) {
    // Channel 0: constant 90.1234567 (the float keeps 90.12346).
    values.push_back(Parse(901234567, -7, false));
    decimals.push_back({values.size() - 1, 901234567, -7, false});
    // Channel 1 varies, with decimals of 18 digits.
    const int64_t long_digits = 123456789012345678 + int64_t{f} * 1000000000000;
    values.push_back(Parse(long_digits, -16, false));
    decimals.push_back({values.size() - 1, long_digits, -16, false});
    // Channel 2 varies, with 8-digit decimals.
    const int64_t micro = 50000000 + int64_t{f} * 1234567;
    values.push_back(Parse(micro, -6, true));
    decimals.push_back({values.size() - 1, micro, -6, true});
    // Channel 3: constant 2.5, "given" as 2.500000.
    values.push_back(2.5f);
    decimals.push_back({values.size() - 1, 2500000, -6, false});
  }
  std::vector<uint8_t> blob;
  std::vector<uint64_t> carried;
  CodecStats stats;
  ASSERT_TRUE(
      EncodeClipValues(values, frames, Unlinked(channels), {}, &blob, &stats, decimals, &carried)
          .ok());
  EXPECT_EQ(stats.constant_channels, 1u);
  size_t per_channel[channels] = {};
  for (const uint64_t v : carried) ++per_channel[v % channels];
  EXPECT_EQ(per_channel[0], frames);
  EXPECT_EQ(per_channel[1], 0u);
  EXPECT_GT(per_channel[2], frames / 2);  // those whose text is not the shortest decimal
  EXPECT_EQ(per_channel[3], 0u);
  std::vector<float> back;
  std::vector<ValueDecimal> decoded;
  ASSERT_TRUE(DecodeClipDecimals(blob, &back, &decoded).ok());
  EXPECT_EQ(std::memcmp(back.data(), values.data(), values.size() * 4), 0);
  ASSERT_EQ(decoded.size(), carried.size());
  for (size_t i = 0; i < carried.size(); ++i) EXPECT_EQ(decoded[i].value, carried[i]);
  // The constant coded as varying costs a few bytes, not its 30 decimals.
  std::vector<uint8_t> plain;
  ASSERT_TRUE(EncodeClipValues(values, frames, Unlinked(channels), {}, &plain).ok());
  EXPECT_LT(blob.size(), plain.size() + 60) << plain.size();
}

TEST(CodecDecimals, DecimalsThatAreNotTheValuesAreRefused) {
  const std::vector<float> values = {25.5f, 26.5f, 27.5f};
  std::vector<uint8_t> blob;
  // 25.6 is not the float 25.5.
  Status s = EncodeClipValues(values, 3, Unlinked(1), {}, &blob, nullptr, {{{0, 256, -1, false}}});
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("value 0"), std::string::npos) << s.message();
  // Out of order, repeated, past the end, or a sign the value lacks.
  const std::vector<ValueDecimal> unordered = {{1, 265, -1, false}, {0, 255, -1, false}};
  EXPECT_FALSE(EncodeClipValues(values, 3, Unlinked(1), {}, &blob, nullptr, unordered).ok());
  const std::vector<ValueDecimal> twice = {{1, 265, -1, false}, {1, 265, -1, false}};
  EXPECT_FALSE(EncodeClipValues(values, 3, Unlinked(1), {}, &blob, nullptr, twice).ok());
  EXPECT_FALSE(
      EncodeClipValues(values, 3, Unlinked(1), {}, &blob, nullptr, {{{3, 275, -1, false}}}).ok());
  EXPECT_FALSE(
      EncodeClipValues(values, 3, Unlinked(1), {}, &blob, nullptr, {{{0, 255, -1, true}}}).ok());
  // The right ones are taken.
  EXPECT_TRUE(EncodeClipValues(values, 3, Unlinked(1), {}, &blob, nullptr,
                               {{{0, 2550, -2, false}, {2, 275, -1, false}}})
                  .ok());
}

}  // namespace
}  // namespace mocapdb::runtime
