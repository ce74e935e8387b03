#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <thread>

#include "mocapdb/baker/bake.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/import.h"
#include "mocapdb/runtime/database.h"
#include "mocapdb/runtime/database_format.h"
#include "mocapdb/runtime/feature_bounds.h"
#include "mocapdb/runtime/search.h"
#include "test_data.h"

namespace mocapdb::baker {
namespace {

using runtime::Database;

std::string Temp(const std::string& name) { return ::testing::TempDir() + "/" + name; }

// A plain overwrite (no fsync): the flip test writes thousands of variants.
void Overwrite(const std::string& path, const std::string& bytes) {
  FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  ASSERT_EQ(std::fwrite(bytes.data(), 1, bytes.size(), f), bytes.size());
  std::fclose(f);
}

std::string Bytes(const std::string& path) {
  std::string s;
  EXPECT_TRUE(importers::ReadFile(path, 1u << 30, &s).ok()) << path;
  return s;
}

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
    std::string tpl, text;
    std::vector<uint8_t> record;
    importers::BvhFormat format;
    ASSERT_TRUE(db->ReadFormatRecord(i, &tpl, &record).ok());
    ASSERT_TRUE(importers::DeserializeBvhFormat(tpl, record, &format).ok());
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
}

TEST(Database, BakeNamesTheFileWhoseJointsCannotBeFound) {
  const std::string dir = Temp("nohands");
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(
      importers::WriteFileAtomic(
          dir + "/stick.bvh",
          "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 1 Xposition\n}\nMOTION\nFrames: 2\n"
          "Frame Time: 0.1\n1\n2\n")
          .ok());
  BakeStats stats;
  const runtime::Status s = Bake({dir}, Temp("nohands.mocapdb"), {}, &stats);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("stick.bvh"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("cannot find the left hand"), std::string::npos) << s.message();
  EXPECT_FALSE(std::filesystem::exists(Temp("nohands.mocapdb")));

  // With every end effector named, the same file bakes.
  BakeOptions named;
  named.end_effectors = {"a", "a", "a", "a", "a"};
  // One joint cannot carry two leg chains: the error says so instead of baking nonsense.
  const runtime::Status one = Bake({dir}, Temp("nohands.mocapdb"), named, &stats);
  EXPECT_NE(one.message().find("two separate leg chains"), std::string::npos) << one.message();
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
  ASSERT_EQ(stats.skipped.size(), 2u);
  EXPECT_NE(stats.skipped[0].find("cut.bvh"), std::string::npos) << stats.skipped[0];
  EXPECT_NE(stats.skipped[1].find("stick.bvh"), std::string::npos) << stats.skipped[1];
  EXPECT_NE(stats.skipped[1].find("cannot find the left hand"), std::string::npos);
  EXPECT_EQ(stats.clips, 2u);
  // The database is the one the good files alone give.
  ASSERT_TRUE(Bake({inputs[0], inputs[2]}, Temp("good.mocapdb"), {}, &stats).ok());
  EXPECT_TRUE(stats.skipped.empty());
  EXPECT_TRUE(Bytes(Temp("mixed.mocapdb")) == Bytes(Temp("good.mocapdb")));

  // Nothing left to bake is still an error.
  EXPECT_NE(Bake({dir}, Temp("none.mocapdb"), skip, &stats).message().find("every file failed"),
            std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(Temp("none.mocapdb")));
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

// docs/limits.md: a string the reader would refuse (over kMaxStringBytes) is refused by the bake,
// naming the file, and nothing is written; one at the limit bakes and reads back.
TEST(DatabaseLimits, StringsAtAndPastTheLimit) {
  const std::string dir = Temp("long_label");
  std::filesystem::create_directories(dir);
  std::string bvh;
  ASSERT_TRUE(importers::ReadFile(testing::Assets("bvh/walk_001.bvh"), 1u << 30, &bvh).ok());
  ASSERT_TRUE(importers::WriteFileAtomic(dir + "/walk.bvh", bvh).ok());
  for (const size_t length : {size_t{runtime::dbformat::kMaxStringBytes},
                              size_t{runtime::dbformat::kMaxStringBytes} + 1}) {
    ASSERT_TRUE(importers::WriteFileAtomic(dir + "/labels.csv",
                                           "file,note\nwalk.bvh," + std::string(length, 'a') + "\n")
                    .ok());
    const std::string out = Temp("long_label.mocapdb");
    std::filesystem::remove(out);
    BakeStats stats;
    const runtime::Status s = Bake({dir}, out, {}, &stats);
    if (length <= runtime::dbformat::kMaxStringBytes) {
      ASSERT_TRUE(s.ok()) << s.message();
      std::unique_ptr<Database> db;
      ASSERT_TRUE(Database::Open(out, {}, &db).ok());
      const std::string* note = runtime::FindLabel(db->clips()[0].labels, "note");
      ASSERT_NE(note, nullptr);
      EXPECT_EQ(note->size(), length);
    } else {
      EXPECT_NE(s.message().find("walk.bvh: a label value is"), std::string::npos) << s.message();
      EXPECT_FALSE(std::filesystem::exists(out));
    }
  }
}

// A copy of a database with `extra` empty sections of unknown tags (a newer writer's, say)
// added to its table.
std::string WithExtraSections(const std::string& good, uint32_t extra) {
  namespace fmt = runtime::dbformat;
  uint32_t count;
  std::memcpy(&count, good.data() + 8, 4);
  const size_t shift = size_t(extra) * fmt::kSectionEntryBytes;
  const size_t body = fmt::kHeaderBytes + size_t(count) * fmt::kSectionEntryBytes;
  std::string table = good.substr(fmt::kHeaderBytes, body - fmt::kHeaderBytes);
  for (uint32_t i = 0; i < count; ++i) {  // the sections move down by the longer table
    uint64_t offset;
    std::memcpy(&offset, &table[i * fmt::kSectionEntryBytes + 8], 8);
    offset += shift;
    std::memcpy(&table[i * fmt::kSectionEntryBytes + 8], &offset, 8);
  }
  const uint64_t size = good.size() + shift;
  const uint64_t empty_hash = fmt::Hash64({});
  for (uint32_t i = 0; i < extra; ++i) {
    char entry[fmt::kSectionEntryBytes] = {};
    const uint32_t tag = fmt::Tag("XT00") + (i << 24);
    std::memcpy(entry, &tag, 4);
    std::memcpy(entry + 8, &size, 8);  // offset: the end of the file; size 0
    std::memcpy(entry + 24, &empty_hash, 8);
    table.append(entry, sizeof(entry));
  }
  std::string header = good.substr(0, 24);
  const uint32_t new_count = count + extra;
  std::memcpy(&header[8], &new_count, 4);
  std::memcpy(&header[16], &size, 8);
  const std::string covered = header + table;
  const uint64_t hash =
      fmt::Hash64({reinterpret_cast<const uint8_t*>(covered.data()), covered.size()});
  header.append(reinterpret_cast<const char*>(&hash), 8);
  return header + table + good.substr(body);
}

TEST(DatabaseLimits, SectionsAtAndPastTheLimit) {
  BakeStats stats;
  const std::string path = Temp("sections.mocapdb");
  ASSERT_TRUE(Bake({testing::Assets("bvh/kick_001.bvh")}, path, {}, &stats).ok());
  const std::string good = Bytes(path);
  uint32_t count;
  std::memcpy(&count, good.data() + 8, 4);
  const std::string other = Temp("sections_more.mocapdb");
  std::unique_ptr<Database> db;
  ASSERT_TRUE(importers::WriteFileAtomic(
                  other, WithExtraSections(good, runtime::dbformat::kMaxSections - count))
                  .ok());
  runtime::Status s = Database::Open(other, {}, &db);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(db->sections().size(), runtime::dbformat::kMaxSections);
  EXPECT_TRUE(db->VerifySections().ok());
  ASSERT_TRUE(importers::WriteFileAtomic(
                  other, WithExtraSections(good, runtime::dbformat::kMaxSections - count + 1))
                  .ok());
  s = Database::Open(other, {}, &db);
  EXPECT_NE(s.message().find("bad section count"), std::string::npos) << s.message();
}

TEST(DatabaseLimits, SkeletonJointsAtAndPastTheLimit) {
  namespace fmt = runtime::dbformat;
  for (const uint32_t joints : {fmt::kMaxSkeletonJoints, fmt::kMaxSkeletonJoints + 1}) {
    runtime::Skeleton sk;
    for (uint32_t j = 0; j < joints; ++j) {
      const runtime::ChannelType x = runtime::ChannelType::kRotationX;
      sk.AddJoint("j", int(j) - 1, Eigen::Vector3f::Zero(), {&x, 1});
    }
    fmt::ByteWriter w;
    fmt::WriteSkeleton(w, sk);
    fmt::ByteReader r(w.bytes());
    runtime::Skeleton back;
    EXPECT_EQ(fmt::ReadSkeleton(r, &back), joints <= fmt::kMaxSkeletonJoints) << joints;
    if (joints <= fmt::kMaxSkeletonJoints) {
      EXPECT_TRUE(back == sk);
    }
  }
}

// Parameters outside [0, 1] (NaN included) are refused by the bake, and by the reader as damage
// (found by fuzz_database: a NaN simplification ratio reached a float-to-int conversion).
TEST(DatabaseLimits, ParametersAreFractions) {
  for (const double bad : {-0.1, 1.5, std::nan("")}) {
    BakeOptions options;
    options.parameters.simplify_ratio = bad;
    BakeStats stats;
    const runtime::Status s =
        Bake({testing::Assets("bvh/kick_001.bvh")}, Temp("p.mocapdb"), options, &stats);
    EXPECT_NE(s.message().find("must be in [0, 1]"), std::string::npos) << s.message();
  }
}

// Rewrites the hash of the section at table entry `entry`, then the header's hash.
void FixHashes(std::string* db, uint32_t entry) {
  namespace fmt = runtime::dbformat;
  const size_t e = fmt::kHeaderBytes + size_t(entry) * fmt::kSectionEntryBytes;
  uint64_t offset, size;
  std::memcpy(&offset, &(*db)[e + 8], 8);
  std::memcpy(&size, &(*db)[e + 16], 8);
  const uint64_t h = fmt::Hash64({reinterpret_cast<const uint8_t*>(db->data()) + offset, size});
  std::memcpy(&(*db)[e + 24], &h, 8);
  uint32_t count;
  std::memcpy(&count, db->data() + 8, 4);
  const std::string covered =
      db->substr(0, 24) + db->substr(fmt::kHeaderBytes, count * fmt::kSectionEntryBytes);
  const uint64_t header =
      fmt::Hash64({reinterpret_cast<const uint8_t*>(covered.data()), covered.size()});
  std::memcpy(&(*db)[24], &header, 8);
}

// The section table entry of `tag` in a database's bytes, and where its offset and size are.
struct SectionEntry {
  uint32_t entry = 0;
  size_t at = 0;  // of the entry in the file
  uint64_t offset = 0, size = 0;
};
SectionEntry FindEntry(const std::string& db, uint32_t tag) {
  namespace fmt = runtime::dbformat;
  uint32_t count;
  std::memcpy(&count, db.data() + 8, 4);
  for (uint32_t i = 0; i < count; ++i) {
    SectionEntry s{i, fmt::kHeaderBytes + size_t(i) * fmt::kSectionEntryBytes};
    uint32_t t;
    std::memcpy(&t, &db[s.at], 4);
    if (t != tag) continue;
    std::memcpy(&s.offset, &db[s.at + 8], 8);
    std::memcpy(&s.size, &db[s.at + 16], 8);
    return s;
  }
  ADD_FAILURE() << "no section " << tag;
  return {};
}

TEST(Database, FeatureBoundsAreOptionalAndCheckedAgainstTheClips) {
  namespace fmt = runtime::dbformat;
  BakeOptions without;
  without.feature_bounds = false;
  BakeStats stats;
  const std::string plain = Temp("no_bounds.mocapdb"), bounded = Temp("bounds.mocapdb");
  ASSERT_TRUE(Bake({testing::Assets("bvh")}, plain, without, &stats).ok());
  EXPECT_EQ(stats.bound_bytes, 0u);
  ASSERT_TRUE(Bake({testing::Assets("bvh")}, bounded, {}, &stats).ok());
  EXPECT_GT(stats.bound_bytes, 0u);
  std::unique_ptr<Database> a, b;
  ASSERT_TRUE(Database::Open(plain, {}, &a).ok());
  ASSERT_TRUE(Database::Open(bounded, {}, &b).ok());
  EXPECT_EQ(a->FindSection(fmt::kFeatureBounds), nullptr);
  std::span<const uint8_t> bytes;
  uint32_t samples = 0;
  EXPECT_FALSE(a->FeatureBoundsOf(0, &bytes, &samples));
  ASSERT_TRUE(b->FeatureBoundsOf(0, &bytes, &samples));
  // The same search on both: the same hits; only the database with bounds skips candidates.
  runtime::Query q;
  ASSERT_TRUE(runtime::PrepareQuery(*a, 0, {}, &q).ok());
  runtime::SearchOptions o;
  o.top_k = 2;
  o.group_threshold = 0, o.clip_threshold = 0;  // every clip a candidate
  std::vector<runtime::SearchHit> hits_a, hits_b;
  runtime::SearchStats st_a, st_b;
  runtime::Searcher sa(*a), sb(*b);
  ASSERT_TRUE(sa.Search(q, o, &hits_a, &st_a).ok());
  ASSERT_TRUE(sb.Search(q, o, &hits_b, &st_b).ok());
  EXPECT_EQ(st_a.clips_bounded, 0u);
  EXPECT_GT(st_b.clips_bounded, 0u);
  ASSERT_EQ(hits_a.size(), hits_b.size());
  for (size_t i = 0; i < hits_a.size(); ++i) {
    EXPECT_EQ(hits_a[i].clip, hits_b[i].clip);
    EXPECT_EQ(hits_a[i].dtw, hits_b[i].dtw);
  }

  // A bound section whose sample count disagrees with its clip's frames (checksums fixed up, as
  // a buggy writer would leave it) is refused, saying which clip.
  std::string file = Bytes(bounded);
  const SectionEntry fbnd = FindEntry(file, fmt::kFeatureBounds);
  // Clip 0's sample count (after segment, period and clip count), one less: while the box count
  // stays, the section still parses and only the frame check can catch it.
  const size_t at = fbnd.offset + 4 + 8 + 4;
  uint32_t n;
  std::memcpy(&n, &file[at], 4);
  ASSERT_EQ(n, samples);
  const uint32_t fewer = n % runtime::kBoundSegment == 1 ? n + 1 : n - 1;
  std::memcpy(&file[at], &fewer, 4);
  FixHashes(&file, fbnd.entry);
  const std::string broken = Temp("bounds_broken.mocapdb");
  Overwrite(broken, file);
  std::unique_ptr<Database> c;
  const runtime::Status s = Database::Open(broken, {}, &c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("feature bounds of clip 0"), std::string::npos) << s.message();
}

// Version 2 had no up axis in SKEL: such a file still opens, its skeletons +Y (what its features
// were measured with).
// Older versions open with what their features were measured with: version 3 lacks the leg
// length (the skeleton's own units, 1), version 2 also the up axis (+Y). A query on another
// skeleton is then measured in its own units too.
TEST(Database, OlderVersionsOpenWithWhatTheirFeaturesAssumed) {
  namespace fmt = runtime::dbformat;
  BakeOptions z_up;
  z_up.up_axis = runtime::UpAxis::kPosZ;
  BakeStats stats;
  const std::string path = Temp("v4.mocapdb"), old = Temp("v_old.mocapdb");
  ASSERT_TRUE(Bake({testing::Assets("bvh/kick_001.bvh")}, path, z_up, &stats).ok());
  std::unique_ptr<Database> db;
  ASSERT_TRUE(Database::Open(path, {}, &db).ok());
  ASSERT_EQ(db->feature_joints().size(), 1u);
  EXPECT_EQ(db->feature_joints()[0].up, runtime::UpAxis::kPosZ);
  const float legs = db->feature_joints()[0].leg_length;
  EXPECT_NE(legs, 1.0f);
  EXPECT_TRUE(db->features_in_leg_lengths());
  // SKEL ends with the one skeleton's up axis and leg length; dropping them (they become padding)
  // gives the older versions' bytes.
  std::string file = Bytes(path);
  SectionEntry skel = FindEntry(file, fmt::kSkeletons);
  ASSERT_GT(skel.size, 5u);
  float stored = 0;
  std::memcpy(&stored, &file[skel.offset + skel.size - 4], 4);
  ASSERT_EQ(stored, legs);
  ASSERT_EQ(file[skel.offset + skel.size - 5], char(runtime::UpAxis::kPosZ));
  for (const float bad : {0.0f, -1.0f, INFINITY, NAN, 1e-40f}) {  // 1e-40: its inverse overflows
    std::string damaged = file;
    std::memcpy(&damaged[skel.offset + skel.size - 4], &bad, 4);
    FixHashes(&damaged, skel.entry);
    Overwrite(old, damaged);
    EXPECT_NE(Database::Open(old, {}, &db).message().find("bad skeleton 0"), std::string::npos)
        << bad;
  }
  const auto drop_tail = [&](uint64_t bytes, char version) {
    skel.size -= bytes;
    for (uint64_t k = 0; k < bytes; ++k) file[skel.offset + skel.size + k] = 0;
    std::memcpy(&file[skel.at + 16], &skel.size, 8);
    file[4] = version;
    FixHashes(&file, skel.entry);
    Overwrite(old, file);
  };

  drop_tail(4, 3);
  runtime::Status s = Database::Open(old, {}, &db);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(db->feature_joints()[0].up, runtime::UpAxis::kPosZ);
  EXPECT_EQ(db->feature_joints()[0].leg_length, 1.0f);
  EXPECT_FALSE(db->features_in_leg_lengths());
  std::vector<importers::ImportedClip> other;
  ASSERT_TRUE(importers::ImportFile(testing::Assets("gltf/wave_004.gltf"), {}, &other).ok());
  runtime::FeatureJoints joints;
  ASSERT_TRUE(runtime::QueryFeatureJoints(*db, other[0].clip, {}, std::nullopt, &joints).ok());
  EXPECT_EQ(joints.leg_length, 1.0f);

  drop_tail(1, 2);
  s = Database::Open(old, {}, &db);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(db->feature_joints()[0].up, runtime::UpAxis::kPosY);
  EXPECT_EQ(db->feature_joints()[0].leg_length, 1.0f);
  file[4] = 1;
  FixHashes(&file, 0);
  Overwrite(old, file);
  EXPECT_NE(Database::Open(old, {}, &db).message().find("format version 1, this build reads 2 to"),
            std::string::npos);
}

}  // namespace
}  // namespace mocapdb::baker
