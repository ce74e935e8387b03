#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <thread>

#include "database_bytes.h"
#include "mocapdb/baker/bake.h"
#include "mocapdb/importers/bvh.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/import.h"
#include "mocapdb/runtime/database.h"
#include "mocapdb/runtime/database_format.h"
#include "mocapdb/runtime/feature_bounds.h"
#include "mocapdb/runtime/motion_index.h"
#include "mocapdb/runtime/search.h"
#include "test_data.h"

namespace mocapdb::baker {
namespace {

using runtime::Database;
using testing::Bytes;
using testing::Overwrite;
using testing::Temp;

class AssetsDatabase : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    path_ = Temp("assets.mocapdb");
    BakeStats stats;
    const runtime::Status s = Bake({testing::Assets("")}, path_, {}, &stats);
    ASSERT_TRUE(s.ok()) << s.message();
  }
  std::unique_ptr<Database> Open(size_t cache = size_t{64} << 20) {
    std::unique_ptr<Database> db;
    const runtime::Status s = Database::Open(path_, {cache}, &db);
    EXPECT_TRUE(s.ok()) << s.message();
    return db;
  }
  static inline std::string path_;
};

TEST_F(AssetsDatabase, HoldsEveryClipWithLabelsGroupsAndIndexes) {
  const auto db = Open();
  ASSERT_EQ(db->clips().size(), 24u);
  EXPECT_EQ(db->skeletons().size(), 2u);  // the BVH humanoid and its quaternion glTF twin
  ASSERT_GE(db->groups().size(), 1u);
  size_t members = 0;
  for (size_t g = 0; g < db->groups().size(); ++g) {
    for (uint32_t m : db->groups()[g].members) {
      EXPECT_EQ(db->clips()[m].group, g);
      ++members;
    }
  }
  EXPECT_EQ(members, 24u);
  for (size_t i = 0; i < 24; ++i) {
    const runtime::DatabaseClip& c = db->clips()[i];
    EXPECT_EQ(c.name, std::filesystem::path(c.source_path).stem().string());
    ASSERT_FALSE(c.labels.empty());
    EXPECT_EQ(c.labels[0].key, "content");
    EXPECT_GE(db->clip_indexes()[i].length(), 1);
    EXPECT_EQ(db->FindClip(c.name), int(i));
  }
  EXPECT_TRUE(db->VerifySections().ok());
}

TEST_F(AssetsDatabase, DecodesToTheImportedValuesAndReExportsBvhByteExact) {
  const auto db = Open();
  for (uint32_t i = 0; i < db->clips().size(); ++i) {
    const runtime::DatabaseClip& c = db->clips()[i];
    std::vector<importers::ImportedClip> imported;
    ASSERT_TRUE(importers::ImportFile(c.source_path, {}, &imported).ok());
    std::shared_ptr<const std::vector<float>> values;
    ASSERT_TRUE(db->DecodedClip(i, &values).ok());
    ASSERT_EQ(values->size(), imported[0].clip.values.size());
    EXPECT_TRUE(runtime::SameBits(*values, imported[0].clip.values));
    if (c.source_format != 0) continue;
    std::string text;
    importers::BvhFormat format;
    std::vector<float> with_format;  // the values handed out beside the format are the same
    ASSERT_TRUE(ReadBvhFormat(*db, i, &format, &with_format).ok());
    EXPECT_TRUE(runtime::SameBits(with_format, *values)) << c.name;
    runtime::Clip clip = imported[0].clip;
    clip.values = *values;
    ASSERT_TRUE(importers::WriteBvh(clip, format, &text).ok());
    EXPECT_EQ(text, Bytes(c.source_path)) << c.name;
  }
}

// A search decodes only the channels the features read (the baker codes them first in each
// block): the same features as from the whole clip, the channels left out 0, and a whole decode
// already in the cache serves instead.
TEST_F(AssetsDatabase, FeatureChannelsGiveTheFeaturesOfTheWholeClip) {
  const auto db = Open();
  size_t left_out = 0;
  for (uint32_t i = 0; i < db->clips().size(); ++i) {
    const runtime::DatabaseClip& clip = db->clips()[i];
    const runtime::Skeleton& sk = db->skeletons()[clip.skeleton];
    const runtime::FeatureJoints& joints = db->feature_joints()[clip.skeleton];
    std::shared_ptr<const std::vector<float>> part, whole, again;
    ASSERT_TRUE(db->DecodedFeatureChannels(i, &part).ok());
    ASSERT_TRUE(db->DecodedClip(i, &whole).ok());
    ASSERT_NE(part.get(), whole.get());
    ASSERT_EQ(part->size(), whole->size());
    const std::vector<uint8_t> read = runtime::FeatureChannels(sk, joints);
    for (size_t v = 0; v < whole->size(); ++v) {
      if (std::memcmp(&(*part)[v], &(*whole)[v], 4) == 0) continue;
      ASSERT_FALSE(read[v % sk.channel_count()]) << clip.name << " value " << v;
      ASSERT_EQ((*part)[v], 0.0f) << clip.name << " value " << v;
      ++left_out;
    }
    std::vector<float> from_part(size_t(clip.frame_count) * runtime::kFeatureDims);
    std::vector<float> from_whole(from_part.size());
    std::vector<runtime::FeatureLanes> scratch(sk.joint_count());
    ASSERT_TRUE((runtime::FeatureJob{&sk, &joints, *part, from_part, scratch, {}}).Run().ok());
    ASSERT_TRUE((runtime::FeatureJob{&sk, &joints, *whole, from_whole, scratch, {}}).Run().ok());
    EXPECT_TRUE(runtime::SameBits(from_part, from_whole)) << clip.name;
    ASSERT_TRUE(db->DecodedFeatureChannels(i, &again).ok());
    EXPECT_EQ(again.get(), whole.get());
  }
  EXPECT_GT(left_out, 0u);  // the bake split the channels
}

// The feature store (motion matching) decodes only the feature channels too: its curves are
// those of the whole clips, bit for bit.
TEST_F(AssetsDatabase, FeatureStoreHoldsTheCurvesOfTheWholeClips) {
  const auto db = Open();
  runtime::FeatureStore store;
  ASSERT_TRUE(runtime::FeatureStore::Build(*db, &store).ok());
  ASSERT_EQ(store.clip_count(), db->clips().size());
  for (uint32_t i = 0; i < db->clips().size(); ++i) {
    const runtime::DatabaseClip& clip = db->clips()[i];
    const runtime::Skeleton& sk = db->skeletons()[clip.skeleton];
    std::shared_ptr<const std::vector<float>> whole;
    ASSERT_TRUE(db->DecodedClip(i, &whole).ok());
    std::vector<runtime::FeatureLanes> scratch(sk.joint_count());
    std::vector<float> curve;
    ASSERT_TRUE(runtime::SampledFeatures(sk, db->feature_joints()[clip.skeleton], *whole,
                                         clip.frame_time, store.period(), scratch, &curve)
                    .ok());
    EXPECT_TRUE(runtime::SameBits(curve, store.curve(i))) << clip.name;
  }
}

TEST_F(AssetsDatabase, CacheStaysWithinItsBudget) {
  const size_t budget = 200 * 1024;
  const auto db = Open(budget);
  for (uint32_t i = 0; i < db->clips().size(); ++i) {
    std::shared_ptr<const std::vector<float>> values;
    ASSERT_TRUE(db->DecodedClip(i, &values).ok());
    EXPECT_LE(db->cache_bytes_in_use(), budget);
  }
  EXPECT_GT(db->cache_bytes_in_use(), 0u);
}

TEST_F(AssetsDatabase, ManyThreadsShareOneDatabase) {
  const auto db = Open(150 * 1024);  // small: evictions happen while others read
  std::vector<std::vector<float>> reference(db->clips().size());
  for (uint32_t i = 0; i < reference.size(); ++i) {
    std::shared_ptr<const std::vector<float>> v;
    ASSERT_TRUE(db->DecodedClip(i, &v).ok());
    reference[i] = *v;
  }
  std::atomic<int> mismatches{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int k = 0; k < 150; ++k) {
        const uint32_t i = static_cast<uint32_t>((k * 7 + t * 5) % reference.size());
        std::shared_ptr<const std::vector<float>> v;
        if (!db->DecodedClip(i, &v).ok() || !runtime::SameBits(*v, reference[i])) ++mismatches;
      }
    });
  }
  for (std::thread& th : threads) th.join();
  EXPECT_EQ(mismatches.load(), 0);
  EXPECT_LE(db->cache_bytes_in_use(), 150u * 1024);
}

TEST(Database, BakeIsDeterministicWhateverTheThreads) {
  BakeStats stats;
  BakeOptions one, two;
  one.threads = 1;
  two.threads = 2;
  ASSERT_TRUE(Bake({testing::Assets("")}, Temp("one.mocapdb"), one, &stats).ok());
  ASSERT_TRUE(Bake({testing::Assets("")}, Temp("two.mocapdb"), two, &stats).ok());
  EXPECT_TRUE(Bytes(Temp("one.mocapdb")) == Bytes(Temp("two.mocapdb")));
}

// A small database: every byte of it flipped in turn must be caught by Open or VerifySections.
TEST(Database, EveryFlippedByteIsDetected) {
  BakeStats stats;
  const std::string path = Temp("small.mocapdb");
  ASSERT_TRUE(Bake({testing::Assets("bvh/walk_001.bvh"), testing::Assets("bvh/wave_002.bvh")}, path,
                   {}, &stats)
                  .ok());
  const std::string good = Bytes(path);
  const std::string bad_path = Temp("flipped.mocapdb");
  size_t undetected = 0;
  for (size_t pos = 0; pos < good.size(); ++pos) {
    std::string bad = good;
    bad[pos] = static_cast<char>(bad[pos] ^ 0x10);
    Overwrite(bad_path, bad);
    std::unique_ptr<Database> db;
    if (Database::Open(bad_path, {}, &db).ok() && db->VerifySections().ok()) ++undetected;
  }
  EXPECT_EQ(undetected, 0u) << "of " << good.size() << " bytes";
}

TEST(Database, TruncatedWrongVersionAndForeignFiles) {
  BakeStats stats;
  const std::string path = Temp("t.mocapdb");
  ASSERT_TRUE(Bake({testing::Assets("bvh/kick_001.bvh")}, path, {}, &stats).ok());
  const std::string good = Bytes(path);
  const std::string other = Temp("bad.mocapdb");
  std::unique_ptr<Database> db;
  for (size_t len :
       {size_t{0}, size_t{10}, size_t{31}, size_t{100}, good.size() / 2, good.size() - 1}) {
    ASSERT_TRUE(importers::WriteFileAtomic(other, good.substr(0, len)).ok());
    EXPECT_FALSE(Database::Open(other, {}, &db).ok()) << len;
  }
  std::string newer = good;
  newer[4] = 9;  // version 9
  ASSERT_TRUE(importers::WriteFileAtomic(other, newer).ok());
  EXPECT_NE(Database::Open(other, {}, &db).message().find("format version 9"), std::string::npos);
  EXPECT_NE(
      Database::Open(testing::Assets("bvh/kick_001.bvh"), {}, &db).message().find("not a mocapdb"),
      std::string::npos);
  EXPECT_NE(Database::Open("/nonexistent.mocapdb", {}, &db).message().find("cannot open"),
            std::string::npos);
  // A FIFO with no writer is refused at once, not waited on.
  const std::string fifo = Temp("fifo_db.mocapdb");
  std::filesystem::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  EXPECT_EQ(Database::Open(fifo, {}, &db).message(), fifo + ": not a regular file");
}

// A bake replaces an earlier database or an empty file, never a source: `mocapdb bake walk.bvh
// more/` (the output left out) used to replace walk.bvh with the database.
TEST(Database, BakeReplacesOnlyADatabaseOrAnEmptyFile) {
  const std::string dir = Temp("replace_rules");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string source = Bytes(testing::Assets("bvh/walk_001.bvh"));
  const std::string bvh = dir + "/walk.bvh";
  Overwrite(bvh, source);
  BakeStats stats;
  const runtime::Status s = Bake({testing::Assets("bvh/wave_002.bvh")}, bvh, {}, &stats);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), bvh +
                             ": the output exists and is not a mocapdb database; not replaced "
                             "(remove it, or give another output path)");
  EXPECT_TRUE(Bytes(bvh) == source);
  const std::string fifo = dir + "/fifo.mocapdb";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  EXPECT_EQ(Bake({testing::Assets("bvh/wave_002.bvh")}, fifo, {}, &stats).message(),
            fifo + ": the output is not a regular file");
  EXPECT_TRUE(std::filesystem::is_fifo(fifo));
  // An empty file (what mktemp makes), then the database baked there.
  const std::string db = dir + "/out.mocapdb";
  Overwrite(db, "");
  ASSERT_TRUE(Bake({testing::Assets("bvh/wave_002.bvh")}, db, {}, &stats).ok());
  const std::string first = Bytes(db);
  ASSERT_TRUE(Bake({bvh}, db, {}, &stats).ok());
  EXPECT_EQ(stats.clips, 1u);
  EXPECT_FALSE(Bytes(db) == first);
}

// --skip-failed: the files that fail are reported and left out, the others baked as without them.
TEST(Database, SkipFailedLeavesOutWhatFailsAndSaysWhy) {
  const std::string dir = Temp("mixed");
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(importers::WriteFileAtomic(
                  dir + "/stick.bvh",
                  "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 1 Xposition\n}\nMOTION\n"
                  "Frames: 2\nFrame Time: 0.1\n1\n2\n")
                  .ok());
  ASSERT_TRUE(importers::WriteFileAtomic(dir + "/cut.bvh", "HIERARCHY\nROOT a\n{\n OFFSET 0").ok());
  const std::string cut_only = Temp("cut_only");
  std::filesystem::create_directories(cut_only);
  ASSERT_TRUE(importers::WriteFileAtomic(cut_only + "/cut.bvh", "HIERARCHY\nROOT").ok());
  const std::vector<std::string> inputs = {testing::Assets("bvh/walk_001.bvh"), dir,
                                           testing::Assets("bvh/wave_002.bvh")};
  std::filesystem::remove(Temp("mixed.mocapdb"));  // from an earlier run
  std::filesystem::remove(Temp("none.mocapdb"));
  BakeStats stats;
  EXPECT_FALSE(Bake(inputs, Temp("mixed.mocapdb"), {}, &stats).ok());
  EXPECT_FALSE(std::filesystem::exists(Temp("mixed.mocapdb")));

  BakeOptions skip;
  skip.skip_failed = true;
  ASSERT_TRUE(Bake(inputs, Temp("mixed.mocapdb"), skip, &stats).ok());
  ASSERT_EQ(stats.skipped.size(), 1u);
  EXPECT_NE(stats.skipped[0].find("cut.bvh"), std::string::npos) << stats.skipped[0];
  // The stick has no hands: stored unindexed (unindexed_test.cc), not skipped.
  ASSERT_EQ(stats.unindexed.size(), 1u);
  EXPECT_NE(stats.unindexed[0].find("stick.bvh"), std::string::npos) << stats.unindexed[0];
  EXPECT_EQ(stats.clips, 3u);
  // The database is the one the good files alone give.
  ASSERT_TRUE(
      Bake({inputs[0], dir + "/stick.bvh", inputs[2]}, Temp("good.mocapdb"), {}, &stats).ok());
  EXPECT_TRUE(stats.skipped.empty());
  EXPECT_TRUE(Bytes(Temp("mixed.mocapdb")) == Bytes(Temp("good.mocapdb")));

  // Nothing left to bake is still an error.
  EXPECT_NE(
      Bake({cut_only}, Temp("none.mocapdb"), skip, &stats).message().find("every file failed"),
      std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(Temp("none.mocapdb")));
}

// A clip whose frames are too far apart for the searches' reference rate (10 s, 300 periods of
// the other clips' 1/30 s) could never be searched: the bake refuses it naming the file, or with
// --skip-failed leaves it out and says why, and the database searches as without it.
// A clip that no search could compare, beside two bundled clips: the bake is refused naming its
// file and why (`reason`), and with skip_failed the clip is left out of a database whose search
// returns both others.
void ExpectRefusedOrLeftOut(const std::string& dir, const std::string& file,
                            const std::string& reason) {
  const std::vector<std::string> inputs = {testing::Assets("bvh/walk_001.bvh"),
                                           testing::Assets("bvh/wave_002.bvh"), dir};
  const std::string path = dir + ".mocapdb";
  std::filesystem::remove(path);
  BakeStats stats;
  const runtime::Status refused = Bake(inputs, path, {}, &stats);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find(file), std::string::npos) << refused.message();
  EXPECT_NE(refused.message().find(reason), std::string::npos) << refused.message();
  EXPECT_FALSE(std::filesystem::exists(path));
  BakeOptions skip;
  skip.skip_failed = true;
  ASSERT_TRUE(Bake(inputs, path, skip, &stats).ok());
  ASSERT_EQ(stats.skipped.size(), 1u);
  EXPECT_NE(stats.skipped[0].find(file), std::string::npos) << stats.skipped[0];
  EXPECT_EQ(stats.clips, 2u);
  std::unique_ptr<Database> db;
  ASSERT_TRUE(Database::Open(path, {}, &db).ok());
  runtime::Query q;
  ASSERT_TRUE(runtime::PrepareQuery(*db, 0, {}, &q).ok());
  runtime::Searcher searcher(*db);
  runtime::SearchOptions o;
  o.method = runtime::SearchMethod::kNoFilter;
  std::vector<runtime::SearchHit> hits;
  runtime::SearchStats st;
  const runtime::Status searched = searcher.Search(q, o, &hits, &st);
  EXPECT_TRUE(searched.ok()) << searched.message();
  EXPECT_EQ(hits.size(), 2u);
}

// Frames 10 s apart: over 64 samples a frame at the database's reference rate.
TEST(Database, AClipTooSlowToSearchIsRefusedOrLeftOut) {
  const std::string dir = Temp("slow_clip");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::string walk;
  ASSERT_TRUE(importers::ReadFile(testing::Assets("bvh/walk_001.bvh"), 1u << 26, &walk).ok());
  const size_t at = walk.find("Frame Time:");
  ASSERT_NE(at, std::string::npos);
  const std::string slow =
      walk.substr(0, at) + "Frame Time: 10\n" + walk.substr(walk.find('\n', at) + 1);
  ASSERT_TRUE(importers::WriteFileAtomic(dir + "/slow.bvh", slow).ok());
  ExpectRefusedOrLeftOut(dir, "slow.bvh", "64 samples a frame");
}

// A NaN in the pelvis's translation at frame 10 (a glTF file can hold any float): its windows
// through that frame would cost NaN and its index would spoil its group's. The same NaN in a
// channel the features never read is baked, and comes back bit for bit.
TEST(Database, AClipWhoseFeaturesAreNotFiniteIsRefusedOrLeftOut) {
  const std::string dir = Temp("nan_clip");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::vector<importers::ImportedClip> imported;
  ASSERT_TRUE(importers::ImportFile(testing::Assets("gltf/walk_004.gltf"), {}, &imported).ok());
  runtime::Clip clip = imported[0].clip;
  const size_t channels = clip.channel_count();
  clip.values[10 * channels] = std::numeric_limits<float>::quiet_NaN();  // the root's first
  ASSERT_TRUE(importers::WriteGltfFile({clip}, dir + "/nan.gltf").ok());
  ExpectRefusedOrLeftOut(dir, "nan.gltf", "not finite at frame 10");

  // In a channel the features never read: baked, and decoded bit for bit.
  runtime::FeatureJoints joints;
  ASSERT_TRUE(runtime::FindFeatureJoints(clip.skeleton, {}, &joints).ok());
  const std::vector<uint8_t> read = runtime::FeatureChannels(clip.skeleton, joints);
  ASSERT_EQ(read.size(), channels);
  const auto unread = std::find(read.begin(), read.end(), 0);
  ASSERT_NE(unread, read.end());
  const size_t at = 10 * channels + size_t(unread - read.begin());
  clip = imported[0].clip;
  clip.values[at] = std::numeric_limits<float>::quiet_NaN();
  std::filesystem::remove(dir + "/nan.gltf");
  ASSERT_TRUE(importers::WriteGltfFile({clip}, dir + "/unread.gltf").ok());
  BakeStats stats;
  ASSERT_TRUE(Bake({dir}, dir + ".mocapdb", {}, &stats).ok());
  std::unique_ptr<Database> db;
  ASSERT_TRUE(Database::Open(dir + ".mocapdb", {}, &db).ok());
  std::vector<float> values;
  ASSERT_TRUE(db->DecodeUncached(0, &values).ok());
  ASSERT_EQ(values.size(), clip.values.size());
  EXPECT_EQ(std::memcmp(values.data(), clip.values.data(), values.size() * sizeof(float)), 0);
  EXPECT_TRUE(std::isnan(values[at]));
}

TEST(Database, EndEffectorOverridesReachTheIndex) {
  BakeOptions options;
  // Swapped hands: a valid, if odd, choice the heuristic would never make.
  options.end_effectors = {"RightHand", "LeftHand", "", "", ""};
  BakeStats stats;
  const std::string path = Temp("swapped.mocapdb");
  ASSERT_TRUE(Bake({testing::Assets("bvh/wave_001.bvh")}, path, options, &stats).ok());
  ASSERT_TRUE(Bake({testing::Assets("bvh/wave_001.bvh")}, Temp("plain.mocapdb"), {}, &stats).ok());
  std::unique_ptr<Database> swapped, plain;
  ASSERT_TRUE(Database::Open(path, {}, &swapped).ok());
  ASSERT_TRUE(Database::Open(Temp("plain.mocapdb"), {}, &plain).ok());
  EXPECT_NE(swapped->clip_indexes()[0].eigenvectors, plain->clip_indexes()[0].eigenvectors);
}

// BVH written from doubles, "%.6f" of values with more digits than float32 keeps (as Blender's
// exporter writes it): most tokens are exceptions to the number format. The bake carries their
// digits in the compressed clip, so the record stays small, and the file comes back byte for
// byte.
TEST(DoublePrintedBvh, BakesSmallAndComesBackByteForByte) {
  // The bundled walk, printed so (most of its values are small: scaled by 7.3 more are large).
  const std::string text =
      testing::DoublePrinted(Bytes(testing::Assets("bvh/walk_001.bvh")), 7.3000001);
  std::filesystem::create_directories(Temp("double_printed"));
  const std::string file = Temp("double_printed/walk.bvh");
  Overwrite(file, text);
  runtime::Clip clip;
  importers::BvhFormat format;
  ASSERT_TRUE(importers::ReadBvh(text, file, &clip, &format).ok());
  ASSERT_GT(format.exceptions.size(), clip.values.size() / 8);

  const std::string path = Temp("double_printed.mocapdb");
  BakeStats stats;
  ASSERT_TRUE(Bake({Temp("double_printed")}, path, {}, &stats).ok());
  std::unique_ptr<Database> db;
  ASSERT_TRUE(Database::Open(path, {size_t{16} << 20}, &db).ok());
  ASSERT_EQ(db->clips().size(), 1u);
  // As text the exceptions take about 10 bytes each; the record keeps only the few whose
  // decimal is the float's own shortest one (a format that prints floats' binary values, as
  // this one does, misses those too), less than a byte per exception in all.
  EXPECT_LT(db->FindSection(runtime::dbformat::kFormatRecords)->size, format.exceptions.size());
  importers::BvhFormat stored;
  const runtime::Status s = ReadBvhFormat(*db, 0, &stored);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(stored, format);
  std::shared_ptr<const std::vector<float>> values;
  ASSERT_TRUE(db->DecodedClip(0, &values).ok());
  clip.values = *values;
  std::string back;
  ASSERT_TRUE(importers::WriteBvh(clip, stored, &back).ok());
  EXPECT_EQ(back, text);

  // What extract does: the values from the same decode as the carried digits.
  importers::BvhFormat with_values;
  std::vector<float> decoded;
  ASSERT_TRUE(ReadBvhFormat(*db, 0, &with_values, &decoded).ok());
  EXPECT_EQ(with_values, format);
  ASSERT_EQ(decoded.size(), values->size());
  EXPECT_EQ(0, std::memcmp(decoded.data(), values->data(), decoded.size() * sizeof(float)));
}

}  // namespace
}  // namespace mocapdb::baker
