// The frame the features are measured in. The world's up axis: decided from the motion per
// skeleton at bake time, stored with the skeleton, and used by queries, so a motion recorded Z-up
// is indexed and found as its Y-up twin. The unit, the legs' length: a motion in metres, inches or
// millimetres is found as its twin in centimetres.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "database_bytes.h"
#include "mocapdb/baker/bake.h"
#include "mocapdb/importers/bvh.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/import.h"
#include "mocapdb/runtime/database.h"
#include "mocapdb/runtime/search.h"
#include "moved_bvh.h"
#include "test_data.h"

namespace mocapdb::baker {
namespace {

using runtime::Database;
using runtime::UpAxis;
using testing::Bytes;
using testing::Temp;

runtime::Clip ReadText(const std::string& text) {
  runtime::Clip clip;
  const runtime::Status s = importers::ReadBvh(text, "turned.bvh", &clip);
  EXPECT_TRUE(s.ok()) << s.message();
  return clip;
}

std::vector<float> Features(const runtime::Clip& clip, UpAxis up) {
  runtime::FeatureJoints joints;
  EXPECT_TRUE(runtime::FindFeatureJoints(clip.skeleton, {}, &joints).ok());
  joints.up = up;
  std::vector<float> out(size_t(clip.frame_count) * runtime::kFeatureDims);
  std::vector<runtime::FeatureLanes> scratch(clip.skeleton.joint_count());
  EXPECT_TRUE(
      (runtime::FeatureJob{&clip.skeleton, &joints, clip.values, out, scratch, {}}.Run().ok()));
  return out;
}

float MaxDifference(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  float d = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) d = std::max(d, std::fabs(a[i] - b[i]));
  return d;
}

std::optional<UpAxis> Decide(const runtime::Clip& clip) {
  runtime::FeatureJoints joints;
  EXPECT_TRUE(runtime::FindFeatureJoints(clip.skeleton, {}, &joints).ok());
  runtime::UpEvidence evidence;
  EXPECT_TRUE(runtime::MeasureUpEvidence(clip.skeleton, joints, clip.values, &evidence).ok());
  return runtime::DecideUpAxis(evidence);
}

TEST(UpAxis, NamesParseBack) {
  for (int k = 0; k < runtime::kUpAxisCount; ++k) {
    UpAxis up = UpAxis::kPosX;
    ASSERT_TRUE(runtime::ParseUpAxis(runtime::UpAxisName(UpAxis(k)), &up));
    EXPECT_EQ(up, UpAxis(k));
  }
  UpAxis up = UpAxis::kPosX;
  EXPECT_TRUE(runtime::ParseUpAxis("Z", &up));
  EXPECT_EQ(up, UpAxis::kPosZ);
  EXPECT_TRUE(runtime::ParseUpAxis("-Y", &up));
  EXPECT_EQ(up, UpAxis::kNegY);
  for (const char* bad : {"", "w", "+w", "++y", "y+", "up"}) {
    EXPECT_FALSE(runtime::ParseUpAxis(bad, &up)) << bad;
  }
}

// Turning the world so that +Y goes to another axis, and saying so, gives the same features; not
// saying so gives others.
TEST(UpAxis, FeaturesOfATurnedWorldAreTheSameAlongItsUp) {
  const std::string text = Bytes(testing::Assets("bvh/walk_001.bvh"));
  const runtime::Clip original = ReadText(text);
  const std::vector<float> reference = Features(original, UpAxis::kPosY);
  struct Turn {
    char axis;
    const char* degrees;
    UpAxis up;
  };
  for (const Turn t : {Turn{'X', "90", UpAxis::kPosZ}, Turn{'X', "-90", UpAxis::kNegZ},
                       Turn{'X', "180", UpAxis::kNegY}, Turn{'Z', "-90", UpAxis::kPosX},
                       Turn{'Z', "90", UpAxis::kNegX}, Turn{'Y', "37", UpAxis::kPosY}}) {
    SCOPED_TRACE(std::string(1, t.axis) + t.degrees);
    const runtime::Clip turned = ReadText(TurnedBvh(text, t.axis, t.degrees));
    EXPECT_LT(MaxDifference(Features(turned, t.up), reference), 1e-5f);
    EXPECT_EQ(Decide(turned), t.up);
    if (t.up != UpAxis::kPosY) {
      EXPECT_GT(MaxDifference(Features(turned, UpAxis::kPosY), reference), 0.5f);  // half a leg
    }
  }
  EXPECT_EQ(Decide(original), UpAxis::kPosY);
}

TEST(UpAxis, EvidenceThatSaysNothingDecidesNothing) {
  runtime::UpEvidence none;
  EXPECT_EQ(runtime::DecideUpAxis(none), std::nullopt);
  runtime::UpEvidence lying;  // the pelvis beside the feet, half the time on either side
  lying.sum[0] = 10, lying.sum[1] = 20, lying.length_sum = 200, lying.frames = 2;
  EXPECT_EQ(runtime::DecideUpAxis(lying), std::nullopt);
  runtime::UpEvidence leaning;  // always above, but 45 degrees off the axis
  leaning.sum[1] = 100, leaning.sum[2] = 100, leaning.length_sum = 142, leaning.frames = 1;
  EXPECT_EQ(runtime::DecideUpAxis(leaning), std::nullopt);
  runtime::UpEvidence standing = leaning;
  standing.sum[2] = 30;
  EXPECT_EQ(runtime::DecideUpAxis(standing), UpAxis::kPosY);
  standing.Add(standing);
  EXPECT_EQ(standing.frames, 2u);
  EXPECT_EQ(runtime::DecideUpAxis(standing), UpAxis::kPosY);
}

// No clip of the shared data gives a wrong axis. Nearly every Bandai clip decides +Y on its own
// (sprints and bows lean too far), each set as a whole does; so does RiggedFigure, whose joints are
// Z-up below a node (Z_UP) that turns the scene upright (the importer applies it). The Fox's hind
// feet trail its pelvis: its clips say nothing, and the bake keeps +Y.
TEST(UpAxis, TheSharedDataDecidesRightOrNothing) {
  MOCAPDB_REQUIRE_SHARED_DATA("bandai1");
  for (const char* set : {"bandai1", "bandai2-normal", "gltf"}) {
    std::vector<std::string> files;
    ASSERT_TRUE(importers::FindMotionFiles(testing::SharedData(set), &files).ok());
    runtime::UpEvidence all;
    size_t clips_seen = 0, decisive = 0;
    for (const std::string& f : files) {
      std::vector<importers::ImportedClip> clips;
      ASSERT_TRUE(importers::ImportFile(f, {}, &clips).ok()) << f;
      for (const importers::ImportedClip& c : clips) {
        runtime::FeatureJoints joints;
        if (!runtime::FindFeatureJoints(c.clip.skeleton, {}, &joints).ok()) continue;
        runtime::UpEvidence e;
        ASSERT_TRUE(runtime::MeasureUpEvidence(c.clip.skeleton, joints, c.clip.values, &e).ok());
        const std::optional<UpAxis> up = runtime::DecideUpAxis(e);
        EXPECT_EQ(up.value_or(UpAxis::kPosY), UpAxis::kPosY) << f << " " << c.clip.name;
        if (f.find("Fox") != std::string::npos) continue;
        EXPECT_TRUE(up || std::string(set) != "gltf") << c.clip.name;
        ++clips_seen, decisive += up.has_value();
        all.Add(e);
      }
    }
    if (std::string(set) == "gltf") continue;
    EXPECT_EQ(runtime::DecideUpAxis(all), UpAxis::kPosY) << set;
    EXPECT_GE(double(decisive), 0.95 * double(clips_seen)) << set;
  }
}

std::vector<runtime::SearchHit> Search(const Database& db, const runtime::Query& q) {
  runtime::Searcher searcher(db);
  runtime::SearchOptions options;
  options.top_k = 5;
  std::vector<runtime::SearchHit> hits;
  runtime::SearchStats stats;
  EXPECT_TRUE(searcher.Search(q, options, &hits, &stats).ok());
  return hits;
}

// A library recorded Z-up bakes into the database its Y-up twin gives: its skeleton says +Z,
// every clip has the same index and finds the same clips.
TEST(UpAxis, AZUpLibraryIsSearchedAsItsYUpTwin) {
  const std::string folder = Temp("zup_assets");
  const std::vector<std::string> names = WriteTurnedAssets(folder, 'X', "90");
  BakeStats ys, zs;
  const auto y = BakeAndOpen({testing::Assets("bvh")}, Temp("yup.mocapdb"), {}, &ys);
  const auto z = BakeAndOpen({folder}, Temp("zup.mocapdb"), {}, &zs);
  ASSERT_TRUE(y && z);
  EXPECT_EQ(ys.files_rebaked, 0u);
  EXPECT_EQ(zs.files_rebaked, names.size());
  ASSERT_EQ(z->skeletons().size(), y->skeletons().size());
  for (const runtime::FeatureJoints& j : y->feature_joints()) EXPECT_EQ(j.up, UpAxis::kPosY);
  for (const runtime::FeatureJoints& j : z->feature_joints()) EXPECT_EQ(j.up, UpAxis::kPosZ);
  ASSERT_EQ(z->clips().size(), y->clips().size());
  for (uint32_t c = 0; c < z->clips().size(); ++c) {
    SCOPED_TRACE(z->clips()[c].name);
    ASSERT_EQ(z->clips()[c].name, y->clips()[c].name);
    EXPECT_EQ(z->clips()[c].group, y->clips()[c].group);
    runtime::Query qy, qz;
    ASSERT_TRUE(runtime::PrepareQuery(*y, c, {}, &qy).ok());
    ASSERT_TRUE(runtime::PrepareQuery(*z, c, {}, &qz).ok());
    EXPECT_LT(MaxDifference(qz.features, qy.features), 1e-5f);
    const auto hy = Search(*y, qy), hz = Search(*z, qz);
    ASSERT_EQ(hz.size(), hy.size());
    for (size_t i = 0; i < hz.size(); ++i) {
      EXPECT_EQ(hz[i].clip, hy[i].clip) << i;
      EXPECT_NEAR(hz[i].dtw, hy[i].dtw, 1e-7 + 1e-4 * hy[i].dtw) << i;
    }
  }

  // A file of the other convention: its own motion gives its axis (its skeleton is not the
  // database's), so the original walk finds its turned twin at no cost; told the wrong axis, it
  // does not.
  std::vector<importers::ImportedClip> walk;
  ASSERT_TRUE(importers::ImportFile(testing::Assets("bvh/walk_001.bvh"), {}, &walk).ok());
  runtime::FeatureJoints joints;
  ASSERT_TRUE(runtime::QueryFeatureJoints(*z, walk[0].clip, {}, std::nullopt, &joints).ok());
  EXPECT_EQ(joints.up, UpAxis::kPosY);
  runtime::Query q;
  ASSERT_TRUE(runtime::PrepareQuery(*z, walk[0].clip, {}, {}, &q).ok());
  auto hits = Search(*z, q);
  ASSERT_FALSE(hits.empty());
  EXPECT_EQ(z->clips()[hits[0].clip].name, "walk_001");
  EXPECT_LT(hits[0].dtw, 1e-7);
  ASSERT_TRUE(runtime::PrepareQuery(*z, walk[0].clip, {}, {}, &q, UpAxis::kPosZ).ok());
  hits = Search(*z, q);
  EXPECT_TRUE(hits.empty() || hits[0].dtw > 1e-3);
  // The turned file itself has the database's skeleton: the database's axis.
  const runtime::Clip turned = ReadText(Bytes(folder + "/walk_001.bvh"));
  ASSERT_TRUE(runtime::QueryFeatureJoints(*z, turned, {}, std::nullopt, &joints).ok());
  EXPECT_EQ(joints.up, UpAxis::kPosZ);
}

// Each skeleton decides for itself; an axis given decides for all, and nothing is baked twice.
TEST(UpAxis, EachSkeletonHasItsOwnAxisUnlessOneIsGiven) {
  const std::string folder = Temp("zup_assets_mixed");
  const std::vector<std::string> names = WriteTurnedAssets(folder, 'X', "90");
  BakeStats stats;
  const auto both =
      BakeAndOpen({testing::Assets("bvh"), folder}, Temp("mixed.mocapdb"), {}, &stats);
  ASSERT_TRUE(both);
  EXPECT_EQ(stats.files_rebaked, names.size());
  ASSERT_GE(both->skeletons().size(), 2u);
  for (size_t k = 0; k < both->skeletons().size(); ++k) {
    const bool turned = both->skeletons()[k].joint_names[0] == "World";
    EXPECT_EQ(both->feature_joints()[k].up, turned ? UpAxis::kPosZ : UpAxis::kPosY) << k;
  }
  runtime::Query q;
  ASSERT_TRUE(runtime::PrepareQuery(*both, uint32_t(both->FindClip("walk_001#2")), {}, &q).ok());
  const auto hits = Search(*both, q);
  ASSERT_GE(hits.size(), 2u);
  std::vector<std::string> top = {both->clips()[hits[0].clip].name,
                                  both->clips()[hits[1].clip].name};
  std::sort(top.begin(), top.end());
  EXPECT_EQ(top, (std::vector<std::string>{"walk_001", "walk_001#2"}));
  EXPECT_LT(std::max(hits[0].dtw, hits[1].dtw), 1e-7);

  BakeOptions given;
  given.up_axis = UpAxis::kPosY;
  const auto forced = BakeAndOpen({folder}, Temp("forced.mocapdb"), given, &stats);
  ASSERT_TRUE(forced);
  EXPECT_EQ(stats.files_rebaked, 0u);
  EXPECT_EQ(forced->feature_joints()[0].up, UpAxis::kPosY);
}

// The same walk in other units has legs as much shorter or longer, and finds its twin in the
// centimetres database at no cost; measured in its own units (the features before the unit
// existed), the walk in millimetres is nothing like it.
TEST(LegLength, AMotionInOtherUnitsFindsItsTwin) {
  BakeStats stats;
  const auto db = BakeAndOpen({testing::Assets("bvh")}, Temp("cm.mocapdb"), {}, &stats);
  ASSERT_TRUE(db);
  const int twin = db->FindClip("walk_001");
  ASSERT_GE(twin, 0);
  const float legs = db->feature_joints()[db->clips()[size_t(twin)].skeleton].leg_length;
  EXPECT_GT(legs, 50.0f);  // a human in centimetres
  std::vector<importers::ImportedClip> walk;
  ASSERT_TRUE(importers::ImportFile(testing::Assets("bvh/walk_001.bvh"), {}, &walk).ok());
  for (const float factor : {0.01f, 1 / 2.54f, 10.0f}) {
    SCOPED_TRACE(factor);
    runtime::Clip other = walk[0].clip;
    for (Eigen::Vector3f& t : other.skeleton.rest_translations) t *= factor;
    const size_t channels = other.skeleton.channel_count();
    for (size_t i = 0; i < other.values.size(); ++i) {
      if (runtime::IsTranslation(other.skeleton.channels[i % channels])) other.values[i] *= factor;
    }
    runtime::FeatureJoints joints;
    ASSERT_TRUE(runtime::QueryFeatureJoints(*db, other, {}, std::nullopt, &joints).ok());
    EXPECT_NEAR(joints.leg_length, factor * legs, 1e-5 * factor * legs);
    runtime::Query q;
    ASSERT_TRUE(runtime::PrepareQuery(*db, other, {}, {}, &q).ok());
    auto hits = Search(*db, q);
    ASSERT_FALSE(hits.empty());
    EXPECT_EQ(hits[0].clip, uint32_t(twin));
    EXPECT_LT(hits[0].dtw, 1e-7);
    if (factor != 10.0f) continue;
    joints.leg_length = 1.0f;
    ASSERT_TRUE(runtime::PrepareQuery(other.skeleton, joints, other.values, other.frame_time, {},
                                      db->parameters(), &q)
                    .ok());
    hits = Search(*db, q);
    EXPECT_TRUE(hits.empty() || hits[0].dtw > 1.0);
  }
}

}  // namespace
}  // namespace mocapdb::baker
