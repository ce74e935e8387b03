// BVH records that keep text (numbers with more digits than the codec carries, layouts that
// vary) are packed against their clip's values: they round trip, refuse damage and other values,
// and bake + ReadBvhFormat gives such files back byte for byte.
#include "mocapdb/baker/bvh_record.h"

#include <gtest/gtest.h>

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
};

Read ReadText(const std::string& text) {
  Read r;
  EXPECT_TRUE(importers::ReadBvh(text, "doubles.bvh", &r.clip, &r.format).ok());
  r.record = importers::SerializeBvhFormat(r.format).record;
  return r;
}

TEST(BvhRecord, TextIsPackedAgainstTheValuesAndComesBack) {
  for (const char* spec : {"%.18e", "%.17g"}) {
    SCOPED_TRACE(spec);
    const Read r = ReadText(DoublePrintedBvh(200, spec));
    const uint32_t channels = uint32_t(r.clip.channel_count());
    std::vector<uint8_t> stored;
    ASSERT_TRUE(PackBvhRecord(r.record, r.format.number, r.clip.values, channels, &stored).ok());
    EXPECT_TRUE(IsPackedBvhRecord(stored));
    EXPECT_LT(stored.size() * 2, r.record.size()) << stored.size() << " of " << r.record.size();
    std::vector<uint8_t> back;
    ASSERT_TRUE(UnpackBvhRecord(stored, r.clip.values, channels, &back).ok());
    EXPECT_EQ(back, r.record);
    // Other values: the prefix differs and the frame's checksum says so.
    std::vector<float> other = r.clip.values;
    other[other.size() / 2] += 1.0f;
    EXPECT_FALSE(UnpackBvhRecord(stored, other, channels, &back).ok());
    // Every truncation, and every byte flipped: an error, never a crash or an allocation beyond
    // the size that the values allow.
    for (size_t n = 0; n < stored.size(); ++n) {
      EXPECT_FALSE(UnpackBvhRecord(std::span(stored).first(n), r.clip.values, channels, &back).ok())
          << n;
    }
    for (size_t i = 0; i < stored.size(); ++i) {
      std::vector<uint8_t> damaged = stored;
      damaged[i] ^= 0x21;
      EXPECT_FALSE(UnpackBvhRecord(damaged, r.clip.values, channels, &back).ok()) << i;
    }
  }
}

TEST(BvhRecord, ShortRecordsStayAsTheyAre) {
  const Read r = ReadText(DoublePrintedBvh(50, "%.4f"));
  ASSERT_LT(r.record.size(), 64u);
  std::vector<uint8_t> stored;
  ASSERT_TRUE(PackBvhRecord(r.record, r.format.number, r.clip.values,
                            uint32_t(r.clip.channel_count()), &stored)
                  .ok());
  EXPECT_EQ(stored, r.record);
  EXPECT_FALSE(IsPackedBvhRecord(stored));
}

// A bundled take's motion printed from doubles (its values and a little more, so that every
// token has digits that no float32 keeps), as a script's "%.18e" or "%.17g" writes it.
std::string TakeAsDoubles(const char* spec) {
  runtime::Clip clip;
  importers::BvhFormat format;
  EXPECT_TRUE(importers::ReadBvhFile(testing::Assets("bvh/walk_001.bvh"), &clip, &format).ok());
  std::string text = format.header;
  for (size_t i = 0; i < clip.values.size(); ++i) {
    char token[64];
    std::snprintf(token, sizeof(token), spec, double(clip.values[i]) + 1e-9 * double(i % 97));
    text += token;
    text += (i + 1) % size_t(clip.channel_count()) == 0 ? "\n" : " ";
  }
  return text;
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
  std::vector<uint8_t> stored, back;
  ASSERT_TRUE(PackBvhRecord(r.record, r.format.number, r.clip.values, channels, &stored).ok());
  EXPECT_TRUE(IsPackedBvhRecord(stored));
  ASSERT_TRUE(UnpackBvhRecord(stored, r.clip.values, channels, &back).ok());
  EXPECT_EQ(back, r.record);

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
                               TakeAsDoubles("%.4f")};
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(
        importers::WriteFileAtomic(dir + "/in/take_" + std::to_string(i) + ".bvh", texts[i]).ok());
  }
  BakeStats stats;
  ASSERT_TRUE(Bake({dir + "/in"}, dir + "/doubles.mocapdb", {}, &stats).ok());
  std::unique_ptr<Database> db;
  ASSERT_TRUE(Database::Open(dir + "/doubles.mocapdb", {}, &db).ok());
  ASSERT_EQ(db->clips().size(), 3u);
  for (uint32_t c = 0; c < 3; ++c) {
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
    // The text of doubles is kept, packed: the clip and its record come to under 60% of the
    // file (unpacked, the record alone was the file's size).
    if (i < 2) {
      EXPECT_LT((clip.data_size + clip.record_size) * 10, texts[i].size() * 6);
    }
    // ReadBvhFormat without values unpacks as well.
    importers::BvhFormat again;
    ASSERT_TRUE(ReadBvhFormat(*db, c, &again, nullptr).ok());
    EXPECT_EQ(again, format);
  }
}

}  // namespace
}  // namespace mocapdb::baker
