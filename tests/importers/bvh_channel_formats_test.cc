// Channels printed in different styles (positions "%.4f" beside rotations "%.6f") each keep
// their own number format: no exceptions, byte-exact text, a version 4 record.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "bvh_text.h"
#include "mocapdb/importers/bvh.h"

namespace mocapdb::importers {
namespace {

using Kind = BvhNumberFormat::Kind;

// DoublePrintedBvh with its three positions printed one way, its three rotations another.
using testing::DoublePrintedBvh;

TEST(BvhChannelFormats, EachChannelKeepsItsStyle) {
  const std::string text = DoublePrintedBvh(120, "%.2f", "%.6f");
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(ReadBvh(text, "mixed.bvh", &clip, &format).ok());
  EXPECT_FALSE(format.motion_verbatim);
  // The positions have no exceptions; the rotations ("%.6f" of doubles: more digits than their
  // floats) have the ones a database's clip carries.
  for (const BvhTokenException& e : format.exceptions) EXPECT_GE(e.index % 6, 3u) << e.text;
  ASSERT_EQ(format.channel_numbers.size(), 6u);
  for (int c = 0; c < 6; ++c) {
    EXPECT_EQ(format.NumberOf(c), (BvhNumberFormat{Kind::kFixed, uint8_t(c < 3 ? 2 : 6)})) << c;
  }
  std::string out;
  ASSERT_TRUE(WriteBvh(clip, format, &out).ok());
  EXPECT_EQ(out, text);
  // An edited value is printed in its channel's style.
  clip.values[1] = 1.5f;
  clip.values[4] = 1.5f;
  ASSERT_TRUE(WriteBvh(clip, format, &out).ok());
  const size_t at = out.find("Frame Time: 0.033333\n") + 21;
  const std::string first = out.substr(at, out.find('\n', at) - at);
  EXPECT_NE(first.find(" 1.50 "), std::string::npos) << first;
  EXPECT_NE(first.find(" 1.500000 "), std::string::npos) << first;
}

TEST(BvhChannelFormats, AreARecordOfVersion4) {
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(ReadBvh(DoublePrintedBvh(30, "%.4f", "%.6f"), "mixed.bvh", &clip, &format).ok());
  ASSERT_FALSE(format.channel_numbers.empty());
  const SerializedBvhFormat s = SerializeBvhFormat(format);
  EXPECT_EQ(s.record[0], 4);
  BvhFormat back;
  ASSERT_TRUE(DeserializeBvhFormat(s.header_template, s.record, &back).ok());
  EXPECT_EQ(back, format);
  for (size_t len = 0; len < s.record.size(); ++len) {
    EXPECT_FALSE(
        DeserializeBvhFormat(s.header_template, std::span(s.record).first(len), &back).ok());
  }
  // The last byte is the last channel's index into the formats (two of them): 2 names none.
  std::vector<uint8_t> bad = s.record;
  bad.back() = 2;
  EXPECT_FALSE(DeserializeBvhFormat(s.header_template, bad, &back).ok());
  // One style for all: no channel formats, the record of before.
  ASSERT_TRUE(ReadBvh(DoublePrintedBvh(30, "%.6f", "%.6f"), "same.bvh", &clip, &format).ok());
  EXPECT_TRUE(format.channel_numbers.empty());
  EXPECT_EQ(SerializeBvhFormat(format).record[0], 1);
}

}  // namespace
}  // namespace mocapdb::importers
