// BVH text with more digits than its floats keep ("%.6f" of doubles, as Blender's exporter and
// many scripts write it): the exceptions a compressed clip carries instead of the format record.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "bvh_text.h"
#include "mocapdb/importers/bvh.h"
#include "mocapdb/runtime/clip_codec.h"

namespace mocapdb::importers {
namespace {

using testing::DoublePrintedBvh;

// Read, encode with the decimals, drop what the blob carries, store and read the record back,
// decode the decimals, restore: the format is the one read, and writes the text back.
void ExpectExceptionsTravelInTheCompressedClip(const char* spec) {
  const bool flags = spec[1] == '+';
  const std::string text = DoublePrintedBvh(90, spec);
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(ReadBvh(text, "blender.bvh", &clip, &format).ok());
  // Most tokens are exceptions, and still not verbatim: they are the format's own layout.
  EXPECT_FALSE(format.motion_verbatim);
  EXPECT_EQ(format.number,
            (BvhNumberFormat{BvhNumberFormat::Kind::kFixed, 6, false, flags, false}));
  EXPECT_EQ(format.field_width > 0, flags);
  EXPECT_GT(format.exceptions.size(), clip.values.size() / 2);
  std::string out;
  ASSERT_TRUE(WriteBvh(clip, format, &out).ok());
  EXPECT_EQ(out, text);

  const std::vector<runtime::ValueDecimal> decimals = BvhExceptionDecimals(format, clip);
  EXPECT_EQ(decimals.size(), format.exceptions.size());
  std::vector<uint8_t> blob;
  std::vector<uint64_t> carried;
  ASSERT_TRUE(runtime::EncodeClip(clip, {}, &blob, nullptr, {}, decimals, &carried).ok());
  EXPECT_EQ(carried.size(), decimals.size());
  BvhFormat stored = format;
  DropCarriedExceptions(carried, &stored);
  EXPECT_TRUE(stored.exceptions_in_clip);
  EXPECT_TRUE(stored.exceptions.empty());
  const SerializedBvhFormat record = SerializeBvhFormat(stored);
  const SerializedBvhFormat full = SerializeBvhFormat(format);
  EXPECT_LT(record.record.size() * 50, full.record.size()) << full.record.size();
  // Without its exceptions the format cannot be written: it would print other digits.
  EXPECT_FALSE(WriteBvh(clip, stored, &out).ok());

  BvhFormat back;
  ASSERT_TRUE(DeserializeBvhFormat(record.header_template, record.record, &back).ok());
  EXPECT_TRUE(back.exceptions_in_clip);
  std::vector<float> values;
  std::vector<runtime::ValueDecimal> decoded;
  ASSERT_TRUE(runtime::DecodeClipDecimals(blob, &values, &decoded).ok());
  ASSERT_TRUE(RestoreCarriedExceptions(decoded, &back).ok());
  EXPECT_EQ(back, format);
  clip.values = values;
  ASSERT_TRUE(WriteBvh(clip, back, &out).ok());
  EXPECT_EQ(out, text);
}

// Also with printf's '+' flag and a field width, which the carried decimals' tokens follow.
TEST(BvhDecimals, ExceptionsTravelInTheCompressedClip) {
  for (const char* spec : {"%.6f", "%+12.6f"}) {
    SCOPED_TRACE(spec);
    ExpectExceptionsTravelInTheCompressedClip(spec);
  }
}

// Only exceptions that are the format's layout of their own decimal are offered, and only for
// the value they were read as; others stay text in the record.
TEST(BvhDecimals, OnlyTokensOfTheFormatAreOffered) {
  const std::string text = DoublePrintedBvh(3);
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(ReadBvh(text, "blender.bvh", &clip, &format).ok());
  ASSERT_GE(format.exceptions.size(), 2u);
  format.exceptions[0].text = "+" + format.exceptions[0].text;  // not how %.6f writes it
  clip.values[format.exceptions[1].index] += 1;                 // edited since it was read
  const std::vector<runtime::ValueDecimal> decimals = BvhExceptionDecimals(format, clip);
  EXPECT_EQ(decimals.size(), format.exceptions.size() - 2);
  for (const runtime::ValueDecimal& d : decimals) {
    EXPECT_NE(d.value, format.exceptions[0].index);
    EXPECT_NE(d.value, format.exceptions[1].index);
  }
}

TEST(BvhDecimals, RestoreRefusesDecimalsThatDoNotFit) {
  const std::string text = DoublePrintedBvh(3);
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(ReadBvh(text, "blender.bvh", &clip, &format).ok());
  ASSERT_FALSE(format.exceptions.empty());
  const uint64_t taken = format.exceptions[0].index;
  // A value that has a text exception already.
  BvhFormat f = format;
  EXPECT_FALSE(RestoreCarriedExceptions({{{taken, 1234567, -6, false}}}, &f).ok());
  // More decimals than %.6f prints.
  f = format;
  f.exceptions.clear();
  const Status s = RestoreCarriedExceptions({{{0, 12345678, -7, false}}}, &f);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("value 0"), std::string::npos) << s.message();
  // Out of order.
  f.exceptions.clear();
  EXPECT_FALSE(
      RestoreCarriedExceptions({{{5, 1234567, -6, false}, {2, 1234567, -6, false}}}, &f).ok());
}

// The marker survives the record; damage to it is refused.
TEST(BvhDecimals, RecordKeepsTheMarker) {
  const std::string text = DoublePrintedBvh(3);
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(ReadBvh(text, "blender.bvh", &clip, &format).ok());
  format.exceptions_in_clip = true;
  SerializedBvhFormat record = SerializeBvhFormat(format);
  BvhFormat back;
  ASSERT_TRUE(DeserializeBvhFormat(record.header_template, record.record, &back).ok());
  EXPECT_EQ(back, format);
  EXPECT_EQ(record.record[0], 2);  // the version: readers before it refuse the record
  std::vector<uint8_t> bytes = record.record;
  bytes[0] = 1;  // version 1 has no such flag
  EXPECT_FALSE(DeserializeBvhFormat(record.header_template, bytes, &back).ok());
  bytes = record.record;
  bytes[1] |= 128;  // the flags byte: no such flag
  EXPECT_FALSE(DeserializeBvhFormat(record.header_template, bytes, &back).ok());
  format.exceptions_in_clip = false;
  EXPECT_EQ(SerializeBvhFormat(format).record[0], 1);
}

}  // namespace
}  // namespace mocapdb::importers
