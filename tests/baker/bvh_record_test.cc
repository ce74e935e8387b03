// BVH records that keep text (numbers with more digits than the codec carries, layouts that
// vary) are packed against their clip's values: they round trip, refuse damage and other values,
// and bake + ReadBvhFormat gives such files back byte for byte.
#include "mocapdb/baker/bvh_record.h"

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "bvh_text.h"
#include "database_bytes.h"
#include "mocapdb/baker/bake.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/runtime/database.h"
#include "test_data.h"

namespace mocapdb::baker {
namespace {

using runtime::Database;
using testing::Temp;

using testing::DoublePrintedBvh;

struct Read {
  runtime::Clip clip;
  importers::BvhFormat format;
  std::vector<uint8_t> record;
  std::string header_template;
};

Read ReadText(const std::string& text) {
  Read r;
  EXPECT_TRUE(importers::ReadBvh(text, "doubles.bvh", &r.clip, &r.format).ok());
  importers::SerializedBvhFormat s = importers::SerializeBvhFormat(r.format);
  r.record = std::move(s.record);
  r.header_template = std::move(s.header_template);
  return r;
}

// Every truncation, and every byte flipped: an error (or the record as it was), never other text,
// a crash or an allocation beyond the size that the values allow.
void ExpectDamageRefused(const Read& r, const std::vector<uint8_t>& stored) {
  const uint32_t channels = uint32_t(r.clip.channel_count());
  importers::BvhFormat back;
  for (size_t n = 0; n < stored.size(); ++n) {
    EXPECT_FALSE(UnpackBvhRecord(std::span(stored).first(n), r.header_template, r.clip.values,
                                 channels, &back)
                     .ok())
        << n;
  }
  // (A flip that zstd's decoder never reads, say in a table entry no symbol uses, changes
  // nothing: the record then comes back as it was, never otherwise.)
  for (size_t i = 0; i < stored.size(); ++i) {
    std::vector<uint8_t> damaged = stored;
    damaged[i] ^= 0x21;
    back = {};
    if (UnpackBvhRecord(damaged, r.header_template, r.clip.values, channels, &back).ok()) {
      EXPECT_EQ(back, r.format) << i;
    }
  }
}

TEST(BvhRecord, TextOfDoublesIsCodedAndComesBack) {
  for (const char* spec : {"%.18e", "%.17g", "%.16g", "%+.15E"}) {
    SCOPED_TRACE(spec);
    const Read r = ReadText(DoublePrintedBvh(200, spec));
    ASSERT_FALSE(r.format.motion_verbatim);
    const uint32_t channels = uint32_t(r.clip.channel_count());
    std::vector<uint8_t> stored;
    ASSERT_TRUE(PackBvhRecord(r.format, r.clip.values, channels, &stored).ok());
    EXPECT_EQ(stored[0], 0x81);  // codes (docs/database.md)
    // The digits beyond the floats are codes of about 29 bits (fewer for "%.16g"), where the
    // text took 17 to 25 characters per value.
    EXPECT_LT(stored.size(), r.clip.values.size() * 4 + 200) << stored.size();
    importers::BvhFormat back;
    ASSERT_TRUE(UnpackBvhRecord(stored, r.header_template, r.clip.values, channels, &back).ok());
    EXPECT_EQ(back, r.format);
    // Other values, one with a code and one without (the first, 0: a token of the format): the
    // record's hash covers the values.
    ASSERT_NE(r.format.exceptions[0].index, 0u);
    for (const size_t i : {r.clip.values.size() / 2, size_t{0}}) {
      std::vector<float> other = r.clip.values;
      other[i] += 1.0f;
      EXPECT_FALSE(UnpackBvhRecord(stored, r.header_template, other, channels, &back).ok()) << i;
    }
    ExpectDamageRefused(r, stored);
  }
}

// Exceptions that no code gives back (a layout printf never writes) stay text, beside the codes.
TEST(BvhRecord, TextBesideCodesIsPackedAndComesBack) {
  std::string text = DoublePrintedBvh(100, "%.17g");
  const size_t at = text.find('\n', text.find("Frame Time:")) + 1;
  text.insert(at, "+");  // "+120..." where no other token has the '+'
  const Read r = ReadText(text);
  ASSERT_FALSE(r.format.motion_verbatim);
  const uint32_t channels = uint32_t(r.clip.channel_count());
  std::vector<uint8_t> stored;
  ASSERT_TRUE(PackBvhRecord(r.format, r.clip.values, channels, &stored).ok());
  importers::BvhFormat back;
  ASSERT_TRUE(UnpackBvhRecord(stored, r.header_template, r.clip.values, channels, &back).ok());
  EXPECT_EQ(back, r.format);
  ExpectDamageRefused(r, stored);
}

TEST(BvhRecord, VerbatimTextIsPackedAgainstTheValuesAndComesBack) {
  // Blank lines between the frames: a layout that varies, kept verbatim.
  std::string text = DoublePrintedBvh(200, "%.6f");
  for (size_t at = text.find("Frame Time:"); (at = text.find('\n', at + 2)) != std::string::npos;)
    text.insert(at, "\n");
  const Read r = ReadText(text);
  ASSERT_TRUE(r.format.motion_verbatim);
  const uint32_t channels = uint32_t(r.clip.channel_count());
  std::vector<uint8_t> stored;
  ASSERT_TRUE(PackBvhRecord(r.format, r.clip.values, channels, &stored).ok());
  EXPECT_TRUE(IsPackedBvhRecord(stored));
  EXPECT_LT(stored.size() * 2, r.record.size()) << stored.size() << " of " << r.record.size();
  importers::BvhFormat back;
  ASSERT_TRUE(UnpackBvhRecord(stored, r.header_template, r.clip.values, channels, &back).ok());
  EXPECT_EQ(back, r.format);
  std::vector<float> other = r.clip.values;
  other[other.size() / 2] += 1.0f;
  EXPECT_FALSE(UnpackBvhRecord(stored, r.header_template, other, channels, &back).ok());
  ExpectDamageRefused(r, stored);
}

TEST(BvhRecord, ShortRecordsStayAsTheyAre) {
  const Read r = ReadText(DoublePrintedBvh(50, "%.4f"));
  ASSERT_LT(r.record.size(), 64u);
  std::vector<uint8_t> stored;
  ASSERT_TRUE(
      PackBvhRecord(r.format, r.clip.values, uint32_t(r.clip.channel_count()), &stored).ok());
  EXPECT_EQ(stored, r.record);
  EXPECT_FALSE(IsPackedBvhRecord(stored));
}

// A bundled take's motion printed from doubles (its values and a little more, so that every
// token has digits that no float32 keeps), as a script's "%.18e" or "%.17g" writes it, or
// Python's str() (spec nullptr: the shortest digits, positional from 1e-4 to below 1e16). With
// With `computed` the doubles are what a script computes from the text it read: the values'
// decimals converted to radians and back, a few ulps off where they are not the same double.
std::string TakeAsDoubles(const char* spec, bool computed = false) {
  runtime::Clip clip;
  importers::BvhFormat format;
  EXPECT_TRUE(importers::ReadBvhFile(testing::Assets("bvh/walk_001.bvh"), &clip, &format).ok());
  std::string text = format.header;
  for (size_t i = 0; i < clip.values.size(); ++i) {
    char token[64];
    double x = double(clip.values[i]) + 1e-9 * double(i % 97);
    if (computed) {
      const auto r = std::to_chars(token, token + sizeof(token), clip.values[i]);
      std::from_chars(token, r.ptr, x);
      x = x * (M_PI / 180) * (180 / M_PI);
    }
    if (spec != nullptr) {
      std::snprintf(token, sizeof(token), spec, x);
      text += token;
    } else {
      const bool positional = std::fabs(x) >= 1e-4 && std::fabs(x) < 1e16;
      const auto r =
          std::to_chars(token, token + sizeof(token), x,
                        positional ? std::chars_format::fixed : std::chars_format::scientific);
      text.append(token, r.ptr);
      if (positional && std::string_view(token, r.ptr).find('.') == std::string_view::npos)
        text += ".0";
    }
    text += (i + 1) % size_t(clip.channel_count()) == 0 ? "\n" : " ";
  }
  return text;
}

// Doubles computed from text that was read sit a few ulps from the double of their float's
// shortest decimal: their codes count from there and take a few bits, where codes counted from
// the float take 29.
TEST(BvhRecord, DoublesComputedFromReadTextTakeFewBits) {
  const Read r = ReadText(TakeAsDoubles("%.17g", true));
  ASSERT_FALSE(r.format.motion_verbatim);
  const uint32_t channels = uint32_t(r.clip.channel_count());
  std::vector<uint8_t> stored;
  ASSERT_TRUE(PackBvhRecord(r.format, r.clip.values, channels, &stored).ok());
  EXPECT_EQ(stored[0], 0x81);
  // 832 bytes for 4,025 such tokens as measured (1.7 bits each), where 29 bits would be 14.6 KB.
  EXPECT_LT(stored.size() * 8, r.format.exceptions.size() * 4);
  importers::BvhFormat back;
  ASSERT_TRUE(UnpackBvhRecord(stored, r.header_template, r.clip.values, channels, &back).ok());
  EXPECT_EQ(back, r.format);
  ExpectDamageRefused(r, stored);
}

// A take of no frames whose record is long (blank lines after the header) packs against no
// values, and comes back (found in the last read of the change: extract called it damaged).
TEST(BvhRecord, ATakeOfNoFramesPacksAndComesBack) {
  std::string text;
  ASSERT_TRUE(importers::ReadFile(testing::Assets("bvh/walk_001.bvh"), 1 << 24, &text).ok());
  text = text.substr(0, text.find("Frames:")) + "Frames: 0\nFrame Time: 0.0333333\n" +
         std::string(200, '\n');
  const Read r = ReadText(text);
  ASSERT_GT(r.record.size(), 64u);
  const uint32_t channels = uint32_t(r.clip.channel_count());
  std::vector<uint8_t> stored;
  ASSERT_TRUE(PackBvhRecord(r.format, r.clip.values, channels, &stored).ok());
  EXPECT_TRUE(IsPackedBvhRecord(stored));
  importers::BvhFormat back;
  ASSERT_TRUE(UnpackBvhRecord(stored, r.header_template, r.clip.values, channels, &back).ok());
  EXPECT_EQ(back, r.format);

  const std::string dir = Temp("bvh_record_no_frames");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir + "/in");
  ASSERT_TRUE(importers::WriteFileAtomic(dir + "/in/empty.bvh", text).ok());
  BakeStats stats;
  ASSERT_TRUE(Bake({dir + "/in"}, dir + "/empty.mocapdb", {}, &stats).ok());
  std::unique_ptr<Database> db;
  ASSERT_TRUE(Database::Open(dir + "/empty.mocapdb", {}, &db).ok());
  importers::BvhFormat format;
  runtime::Clip decoded;
  decoded.skeleton = db->skeletons()[db->clips()[0].skeleton];
  decoded.frame_time = db->clips()[0].frame_time;
  ASSERT_TRUE(ReadBvhFormat(*db, 0, &format, &decoded.values).ok());
  std::string out;
  ASSERT_TRUE(importers::WriteBvh(decoded, format, &out).ok());
  EXPECT_EQ(out, text);
}

TEST(BvhRecord, BakeGivesTextOfDoublesBackByteForByte) {
  const std::string dir = Temp("bvh_records");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir + "/in");
  const std::string texts[] = {TakeAsDoubles("%.18e"), TakeAsDoubles("%.17g"),
                               TakeAsDoubles(nullptr), TakeAsDoubles("%.4f")};
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(
        importers::WriteFileAtomic(dir + "/in/take_" + std::to_string(i) + ".bvh", texts[i]).ok());
  }
  BakeStats stats;
  ASSERT_TRUE(Bake({dir + "/in"}, dir + "/doubles.mocapdb", {}, &stats).ok());
  std::unique_ptr<Database> db;
  ASSERT_TRUE(Database::Open(dir + "/doubles.mocapdb", {}, &db).ok());
  ASSERT_EQ(db->clips().size(), 4u);
  for (uint32_t c = 0; c < 4; ++c) {
    const runtime::DatabaseClip& clip = db->clips()[c];
    const int i = clip.name.back() - '0';
    SCOPED_TRACE(clip.name);
    importers::BvhFormat format;
    runtime::Clip decoded;
    decoded.name = clip.name;
    decoded.skeleton = db->skeletons()[clip.skeleton];
    decoded.frame_count = int32_t(clip.frame_count);
    decoded.frame_time = clip.frame_time;
    ASSERT_TRUE(ReadBvhFormat(*db, c, &format, &decoded.values).ok());
    std::string out;
    ASSERT_TRUE(importers::WriteBvh(decoded, format, &out).ok());
    EXPECT_EQ(out, texts[i]);
    // The digits of doubles are codes: the clip and its record come to under 35% of the file
    // (25-32% as measured; unpacked, the record alone was the file's size).
    if (i < 3) {
      EXPECT_LT((clip.data_size + clip.record_size) * 100, texts[i].size() * 35);
    }
    // ReadBvhFormat without values unpacks as well.
    importers::BvhFormat again;
    ASSERT_TRUE(ReadBvhFormat(*db, c, &again, nullptr).ok());
    EXPECT_EQ(again, format);
  }
}

}  // namespace
}  // namespace mocapdb::baker
