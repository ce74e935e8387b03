// Clips whose skeleton has no hands, feet and head (a prop, a camera) are stored without a motion
// index: they decode and re-export byte for byte like any clip, but no search finds them, and a
// query or a matcher on them is a clear error.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "database_bytes.h"
#include "mocapdb/baker/bake.h"
#include "mocapdb/importers/bvh.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/runtime/database.h"
#include "mocapdb/runtime/matcher.h"
#include "mocapdb/runtime/search.h"
#include "test_data.h"

namespace mocapdb::baker {
namespace {

using runtime::Database;
using testing::Temp;

// A two-joint prop, 40 frames of a swinging lid: nothing a humanoid heuristic can read.
std::string PropBvh() {
  std::string text =
      "HIERARCHY\nROOT box\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition "
      "Zrotation Xrotation Yrotation\n JOINT lid\n {\n  OFFSET 0 10 0\n  CHANNELS 3 Zrotation "
      "Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 0 5\n  }\n }\n}\nMOTION\nFrames: 40\n"
      "Frame Time: 0.0333333\n";
  for (int f = 0; f < 40; ++f) {
    text += std::to_string(f) + ".5 0 -2.25 0 0 0 " + std::to_string(f % 7) + ".125 0 0\n";
  }
  return text;
}

// A fresh folder holding prop.bvh, one per process: ctest runs tests in parallel processes.
runtime::Status PropFolder(const std::string& name, std::string* dir) {
  *dir = Temp(name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(*dir);
  std::filesystem::create_directories(*dir);
  return importers::WriteFileAtomic(*dir + "/prop.bvh", PropBvh());
}

class UnindexedClips : public ::testing::Test {
 protected:
  // No ASSERT here: gtest skips a suite whose SetUpTestSuite fails fatally, and ctest counts
  // skipped tests as passed. The error is kept, and each test fails on it in SetUp.
  static void SetUpTestSuite() {
    runtime::Status s = PropFolder("unindexed", &dir_);
    if (s.ok()) {
      s = Bake({testing::Assets("bvh"), dir_ + "/prop.bvh"}, dir_ + "/db.mocapdb", {}, &stats_);
    }
    setup_error_ = s.ok() ? "" : s.message();
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }
  void SetUp() override { ASSERT_EQ(setup_error_, ""); }
  std::unique_ptr<Database> Open() {
    std::unique_ptr<Database> db;
    const runtime::Status s = Database::Open(dir_ + "/db.mocapdb", {}, &db);
    EXPECT_TRUE(s.ok()) << s.message();
    return db;
  }
  static inline std::string dir_;
  static inline BakeStats stats_;
  static inline std::string setup_error_;
};

TEST_F(UnindexedClips, AreStoredWithoutAnIndexAndReported) {
  ASSERT_EQ(stats_.unindexed.size(), 1u);
  EXPECT_NE(stats_.unindexed[0].find("prop.bvh: feature joints: cannot find the left hand"),
            std::string::npos)
      << stats_.unindexed[0];
  EXPECT_TRUE(stats_.skipped.empty());
  const auto db = Open();
  const int prop = db->FindClip("prop");
  ASSERT_GE(prop, 0);
  EXPECT_EQ(db->format_version(), 5);
  EXPECT_FALSE(db->indexed(uint32_t(prop)));
  EXPECT_EQ(db->clips()[prop].group, runtime::kNoGroup);
  EXPECT_EQ(db->clip_indexes()[prop].length(), 0);
  EXPECT_FALSE(db->feature_joints()[db->clips()[prop].skeleton].indexed());
  std::span<const uint8_t> boxes;
  uint32_t samples = 1;
  ASSERT_TRUE(db->FeatureBoundsOf(uint32_t(prop), &boxes, &samples));
  EXPECT_EQ(samples, 0u);
  for (const runtime::DatabaseGroup& g : db->groups()) {
    for (const uint32_t m : g.members) EXPECT_NE(m, uint32_t(prop));
  }
  // Every other clip is indexed and in a group, as without the prop.
  for (uint32_t c = 0; c < db->clips().size(); ++c) {
    if (int(c) == prop) continue;
    EXPECT_TRUE(db->indexed(c));
    EXPECT_LT(db->clips()[c].group, db->groups().size());
  }
}

TEST_F(UnindexedClips, DecodeAndReExportByteForByte) {
  const auto db = Open();
  ASSERT_TRUE(db->VerifySections().ok());
  const uint32_t prop = uint32_t(db->FindClip("prop"));
  const runtime::DatabaseClip& clip = db->clips()[prop];
  runtime::Clip decoded;
  decoded.name = clip.name;
  decoded.skeleton = db->skeletons()[clip.skeleton];
  decoded.frame_count = int32_t(clip.frame_count);
  decoded.frame_time = clip.frame_time;
  importers::BvhFormat format;
  ASSERT_TRUE(ReadBvhFormat(*db, prop, &format, &decoded.values).ok());
  std::string out;
  ASSERT_TRUE(importers::WriteBvh(decoded, format, &out).ok());
  EXPECT_EQ(out, PropBvh());
  // The search's partial decode serves it too (it decodes whole: nothing is read alone).
  std::shared_ptr<const std::vector<float>> lead;
  ASSERT_TRUE(db->DecodedFeatureChannels(prop, &lead).ok());
  EXPECT_EQ(*lead, decoded.values);
}

TEST_F(UnindexedClips, NoSearchFindsThemAndQueriesOnThemAreErrors) {
  const auto db = Open();
  const uint32_t prop = uint32_t(db->FindClip("prop"));
  runtime::Query query;
  const runtime::Status refused = runtime::PrepareQuery(*db, prop, {}, &query);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("clip 'prop' has no motion index"), std::string::npos)
      << refused.message();

  runtime::DecodedStore store;
  ASSERT_TRUE(runtime::DecodedStore::Load(*db, &store).ok());
  runtime::Searcher searcher(*db, &store);
  ASSERT_TRUE(runtime::PrepareQuery(*db, uint32_t(db->FindClip("walk_001")), {}, &query).ok());
  for (const runtime::SearchMethod m :
       {runtime::SearchMethod::kProposed, runtime::SearchMethod::kNoFilter,
        runtime::SearchMethod::kNoDtw, runtime::SearchMethod::kNoCompress}) {
    runtime::SearchOptions options;
    options.method = m;
    options.top_k = int(db->clips().size());  // everything it can find
    options.group_threshold = options.clip_threshold = 0;
    options.first_clip = int(prop);  // even named as the clip playing
    std::vector<runtime::SearchHit> hits;
    runtime::SearchStats stats;
    ASSERT_TRUE(searcher.Search(query, options, &hits, &stats).ok());
    SCOPED_TRACE(runtime::SearchMethodName(m));
    EXPECT_EQ(hits.size(), db->clips().size() - 1);  // every clip but the prop
    for (const runtime::SearchHit& h : hits) EXPECT_NE(h.clip, prop);
  }

  // Motion matching: the feature store skips it, a matcher on its skeleton is refused.
  runtime::FeatureStore features;
  ASSERT_TRUE(runtime::FeatureStore::Build(*db, &features).ok());
  EXPECT_TRUE(features.curve(prop).empty());
  EXPECT_FALSE(features.curve(0).empty());
  runtime::MatcherOptions options;
  options.skeleton = db->clips()[prop].skeleton;
  const runtime::Status matcher = runtime::Matcher(*db, features, options).Validate();
  ASSERT_FALSE(matcher.ok());
  EXPECT_NE(matcher.message().find("has no feature joints"), std::string::npos)
      << matcher.message();
}

// The reader holds a database to the rule: clips of a skeleton with feature joints are in a
// group, those of one without are in none. A file that breaks it (every hash intact) is refused.
TEST_F(UnindexedClips, ADatabaseThatBreaksTheRuleIsRefused) {
  namespace fmt = runtime::dbformat;
  const auto db = Open();
  const std::string good = testing::Bytes(dir_ + "/db.mocapdb");
  const testing::SectionEntry skel = testing::FindEntry(good, fmt::kSkeletons);
  // A skeleton's feature joints as SKEL stores them: 8 i32, the u8 up axis, the f32 leg length.
  const auto stored = [](const runtime::FeatureJoints& f) {
    std::string bytes;
    const auto put = [&](const void* p, size_t n) { bytes.append(static_cast<const char*>(p), n); };
    for (const int e : f.effectors) put(&e, 4);
    for (const int j : {f.root, f.left_hip, f.right_hip}) put(&j, 4);
    const uint8_t up = uint8_t(f.up);
    put(&up, 1);
    put(&f.leg_length, 4);
    return bytes;
  };
  const auto refused_with = [&](const runtime::FeatureJoints& from,
                                const runtime::FeatureJoints& to, const std::string& needle) {
    std::string file = good;
    const std::string section = file.substr(skel.offset, skel.size);
    const size_t at = section.find(stored(from));
    ASSERT_NE(at, std::string::npos);
    file.replace(skel.offset + at, stored(to).size(), stored(to));
    testing::FixHashes(&file, skel.entry);
    const std::string path = dir_ + "/broken.mocapdb";
    testing::Overwrite(path, file);
    std::unique_ptr<Database> broken;
    const runtime::Status s = Database::Open(path, {}, &broken);
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.message().find(needle), std::string::npos) << needle << " / " << s.message();
  };
  const uint32_t prop = uint32_t(db->FindClip("prop"));
  const runtime::FeatureJoints none = db->feature_joints()[db->clips()[prop].skeleton];
  runtime::FeatureJoints made_up = none;  // every joint the prop's root: valid in itself
  made_up.effectors.fill(0);
  made_up.root = made_up.left_hip = made_up.right_hip = 0;
  made_up.leg_length = 1.0f;
  refused_with(none, made_up, "clip 'prop' in a group that does not exist");
  const uint32_t walk = uint32_t(db->FindClip("walk_001"));
  // A humanoid's clips made unindexed: their eigenvectors are the first thing out of place.
  refused_with(db->feature_joints()[db->clips()[walk].skeleton], none, "bad low-level index");
}

// Named end effectors that cannot make a humanoid (one joint for all five) leave the clip
// unindexed too, and say why.
TEST(Unindexed, EndEffectorsThatMakeNoHumanoidSayWhy) {
  std::string dir;
  ASSERT_TRUE(PropFolder("unindexed_named", &dir).ok());
  BakeOptions named;
  named.end_effectors = {"lid", "lid", "lid", "lid", "lid"};
  BakeStats stats;
  ASSERT_TRUE(Bake({dir}, dir + "/db.mocapdb", named, &stats).ok());
  ASSERT_EQ(stats.unindexed.size(), 1u);
  EXPECT_NE(stats.unindexed[0].find("two separate leg chains"), std::string::npos)
      << stats.unindexed[0];
  EXPECT_EQ(stats.groups, 0u);
  std::unique_ptr<Database> db;
  ASSERT_TRUE(Database::Open(dir + "/db.mocapdb", {}, &db).ok());
  EXPECT_TRUE(db->groups().empty());
  EXPECT_FALSE(db->indexed(0));
  db.reset();
  std::filesystem::remove_all(dir);
}

// Named end effectors a prop lacks leave it unindexed beside the humanoids that have them; a
// name that no skeleton has is a typo, and fails the bake rather than leave nothing searchable.
TEST(Unindexed, NamedEndEffectorsAPropLacksAndATypo) {
  std::string dir;
  ASSERT_TRUE(PropFolder("unindexed_typo", &dir).ok());
  const std::vector<std::string> inputs = {dir + "/prop.bvh", testing::Assets("bvh/walk_001.bvh")};
  BakeOptions named;
  named.end_effectors = {"LeftHand", "RightHand", "", "", ""};
  BakeStats stats;
  ASSERT_TRUE(Bake(inputs, dir + "/db.mocapdb", named, &stats).ok());
  ASSERT_EQ(stats.unindexed.size(), 1u);
  EXPECT_NE(stats.unindexed[0].find("prop.bvh: feature joints: the left hand override 'LeftHand'"),
            std::string::npos)
      << stats.unindexed[0];
  named.end_effectors = {"LeftHnad", "", "", "", ""};
  const runtime::Status typo = Bake(inputs, dir + "/typo.mocapdb", named, &stats);
  ASSERT_FALSE(typo.ok());
  EXPECT_EQ(typo.message(), "bake: the end effector 'LeftHnad' names no joint of any skeleton");
  EXPECT_FALSE(std::filesystem::exists(dir + "/typo.mocapdb"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mocapdb::baker
