#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include <filesystem>
#include <set>

#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/import.h"
#include "mocapdb/importers/labels.h"
#include "test_data.h"

namespace mocapdb::importers {
namespace {

TEST(Import, BundledAssetsImportWithLabels) {
  std::vector<std::string> files;
  ASSERT_TRUE(FindMotionFiles(testing::Assets(""), &files).ok());
  ASSERT_EQ(files.size(), 24u);
  EXPECT_TRUE(std::is_sorted(files.begin(), files.end()));
  LabelTable labels;
  ASSERT_TRUE(labels.Load(testing::Assets("labels.csv")).ok());
  EXPECT_EQ(labels.size(), 24u);
  int bvh = 0, gltf = 0;
  for (const std::string& file : files) {
    std::vector<ImportedClip> clips;
    const Status s = ImportFile(file, {}, &clips);
    ASSERT_TRUE(s.ok()) << s.message();
    ASSERT_EQ(clips.size(), 1u);
    bvh += clips[0].format == SourceFormat::kBvh;
    gltf += clips[0].format == SourceFormat::kGltf;
    const auto* l = labels.Find(file);
    ASSERT_NE(l, nullptr) << file;
    EXPECT_EQ(l->at(0).key, "content");
    // The content label is the motion named in the file name.
    EXPECT_EQ(std::filesystem::path(file).stem().string().rfind(l->at(0).value + "_", 0), 0u);
    if (clips[0].format == SourceFormat::kBvh) {
      // The generator prints numbers in one format per file: no verbatim fallback.
      EXPECT_FALSE(clips[0].bvh.motion_verbatim) << file;
    }
  }
  EXPECT_EQ(bvh, 18);
  EXPECT_EQ(gltf, 6);
}

// Without the format record (a query's reader) a BVH file gives the same clip, and no record.
TEST(Import, BvhWithoutItsFormatRecord) {
  const std::string file = testing::Assets("bvh/walk_001.bvh");
  std::vector<ImportedClip> with, without;
  ASSERT_TRUE(ImportFile(file, {}, &with).ok());
  ASSERT_TRUE(ImportFile(file, {.gltf = {}, .bvh_format = false}, &without).ok());
  ASSERT_EQ(with.size(), 1u);
  ASSERT_EQ(without.size(), 1u);
  EXPECT_EQ(without[0].format, SourceFormat::kBvh);
  EXPECT_EQ(without[0].clip.skeleton, with[0].clip.skeleton);
  EXPECT_EQ(without[0].clip.frame_time, with[0].clip.frame_time);
  ASSERT_EQ(without[0].clip.values.size(), with[0].clip.values.size());
  EXPECT_EQ(std::memcmp(without[0].clip.values.data(), with[0].clip.values.data(),
                        with[0].clip.values.size() * sizeof(float)),
            0);
  EXPECT_FALSE(with[0].bvh.header.empty());
  EXPECT_TRUE(without[0].bvh.header.empty());
}

TEST(Import, UnknownExtensionAndMissingPath) {
  std::vector<ImportedClip> clips;
  const Status s = ImportFile("motion.fbx", {}, &clips);
  EXPECT_NE(s.message().find("unknown file type '.fbx'"), std::string::npos);
  std::vector<std::string> files;
  EXPECT_FALSE(FindMotionFiles("/nonexistent/folder", &files).ok());
  EXPECT_TRUE(IsMotionFile("A.BVH"));
  EXPECT_TRUE(IsMotionFile("a.glb"));
  EXPECT_FALSE(IsMotionFile("a.csv"));
}

class LabelCsv : public ::testing::Test {
 protected:
  std::string Write(const std::string& text) {
    const std::string path = dir_ + "/labels.csv";
    EXPECT_TRUE(WriteFileAtomic(path, text).ok());
    return path;
  }
  void SetUp() override {
    dir_ = ::testing::TempDir() + "/labels_test";
    std::filesystem::create_directories(dir_);
  }
  std::string dir_;
};

TEST_F(LabelCsv, QuotedFieldsAndRelativePaths) {
  LabelTable t;
  ASSERT_TRUE(t.Load(Write("content,file,note\r\nwalk,a/b.bvh,\"says \"\"hi\"\", twice\"\n\n"
                           "run,c.bvh,plain\n"))
                  .ok());
  ASSERT_EQ(t.size(), 2u);
  const auto* l = t.Find(dir_ + "/a/../a/b.bvh");
  ASSERT_NE(l, nullptr);
  ASSERT_EQ(l->size(), 2u);
  EXPECT_EQ((*l)[0].value, "walk");
  EXPECT_EQ((*l)[1].key, "note");
  EXPECT_EQ((*l)[1].value, "says \"hi\", twice");
  EXPECT_EQ(t.Find(dir_ + "/missing.bvh"), nullptr);
}

// As a spreadsheet saves it: a UTF-8 byte order mark and CRLF line ends.
TEST_F(LabelCsv, ByteOrderMarkIsNotPartOfTheHeader) {
  LabelTable t;
  const Status s =
      t.Load(Write("\xEF\xBB\xBF"
                   "file,content\r\na.bvh,walk\r\n"));
  ASSERT_TRUE(s.ok()) << s.message();
  const auto* l = t.Find(dir_ + "/a.bvh");
  ASSERT_NE(l, nullptr);
  ASSERT_EQ(l->size(), 1u);
  EXPECT_EQ((*l)[0].key, "content");
  EXPECT_EQ((*l)[0].value, "walk");
}

TEST_F(LabelCsv, ErrorsNameTheLine) {
  LabelTable t;
  Status s = t.Load(Write("file,content\na.bvh,walk\nb.bvh\n"));
  EXPECT_NE(s.message().find("labels.csv:3: 1 fields, the header has 2"), std::string::npos)
      << s.message();
  s = t.Load(Write("name,content\n"));
  EXPECT_NE(s.message().find("no 'file' column"), std::string::npos);
  s = t.Load(Write("file,content\n\"a.bvh,walk\n"));
  EXPECT_NE(s.message().find("labels.csv:2: unterminated quoted field"), std::string::npos);
}

}  // namespace
}  // namespace mocapdb::importers

#include "mocapdb/runtime/kinematics.h"
#include "mocapdb/runtime/motion_index.h"

namespace mocapdb::importers {
namespace {

void ExpectFeatureJoints(const std::string& file, const std::array<const char*, 5>& names) {
  std::vector<ImportedClip> clips;
  ASSERT_TRUE(ImportFile(file, {}, &clips).ok()) << file;
  const runtime::Skeleton& sk = clips[0].clip.skeleton;
  runtime::FeatureJoints f;
  const Status s = runtime::FindFeatureJoints(sk, {}, &f);
  ASSERT_TRUE(s.ok()) << file << ": " << s.message();
  for (int e = 0; e < runtime::kEndEffectorCount; ++e) {
    EXPECT_EQ(sk.joint_names[f.effectors[e]], names[e]) << file;
  }
  std::vector<float> features(size_t(clips[0].clip.frame_count) * runtime::kFeatureDims);
  std::vector<runtime::FeatureLanes> scratch(sk.joint_count());
  ASSERT_TRUE(
      (runtime::FeatureJob{&sk, &f, clips[0].clip.values, features, scratch, {}}).Run().ok());
  // FeatureJob computes only the joints the features need, Euler rotations as matrices: the
  // positions of GlobalTransformsJob (quaternions) to float rounding, well inside the margin the
  // stored feature bounds allow for it (1e-5 of the clip's largest feature, feature_bounds.cc).
  float scale = 0;
  for (float v : features) scale = std::max(scale, std::abs(v));
  const float tolerance = 1e-6f * (scale + 1.0f);
  const size_t channels = sk.channel_count();
  std::vector<Eigen::Affine3f> globals(sk.joint_count());
  for (size_t frame = 0; frame < size_t(clips[0].clip.frame_count); ++frame) {
    const auto values =
        std::span<const float>(clips[0].clip.values).subspan(frame * channels, channels);
    ASSERT_TRUE((runtime::GlobalTransformsJob{&sk, values, globals}).Run().ok());
    float want[runtime::kFeatureDims];
    runtime::FrameFeatures(globals, f, want);
    for (int k = 0; k < runtime::kFeatureDims; ++k) {
      const float got = features[frame * runtime::kFeatureDims + size_t(k)];
      ASSERT_NEAR(got, want[k], tolerance) << file << ", frame " << frame << ", dimension " << k;
    }
  }
  const runtime::MotionIndex index = runtime::ComputeMotionIndex(features);
  EXPECT_GE(index.length(), 1);
  EXPECT_LE(index.length(), runtime::kFeatureDims);
}

TEST(FeatureJointsOnFiles, BundledHumanoid) {
  ExpectFeatureJoints(testing::Assets("bvh/walk_001.bvh"),
                      {"LeftHand", "RightHand", "LeftFoot", "RightFoot", "Head"});
  ExpectFeatureJoints(testing::Assets("gltf/walk_004.gltf"),
                      {"LeftHand", "RightHand", "LeftFoot", "RightFoot", "Head"});
}

TEST(FeatureJointsOnFiles, BandaiSkeleton) {
  MOCAPDB_REQUIRE_SHARED_DATA("bandai1/dataset-1_walk_normal_001.bvh");
  ExpectFeatureJoints(testing::SharedData("bandai1/dataset-1_walk_normal_001.bvh"),
                      {"Hand_L", "Hand_R", "Foot_L", "Foot_R", "Head"});
}

TEST(FeatureJointsOnFiles, FoxRigNamesItsFrontPawsHands) {
  MOCAPDB_REQUIRE_SHARED_DATA("gltf/Fox.gltf");
  // The quadruped's rig calls its front paws hands; of two foot joints the upper one is taken.
  ExpectFeatureJoints(
      testing::SharedData("gltf/Fox.gltf"),
      {"b_LeftHand_011", "b_RightHand_08", "b_LeftFoot01_017", "b_RightFoot01_021", "b_Head_05"});
}

// Names that say nothing of hands and feet ("arm_joint_L_3"): found by the skeleton's branching.
TEST(FeatureJointsOnFiles, RiggedFigureByItsStructure) {
  MOCAPDB_REQUIRE_SHARED_DATA("gltf/RiggedFigure.gltf");
  ExpectFeatureJoints(
      testing::SharedData("gltf/RiggedFigure.gltf"),
      {"arm_joint_L_3", "arm_joint_R_3", "leg_joint_L_5", "leg_joint_R_5", "neck_joint_2"});
}

TEST(FeatureJointsOnFiles, TwoJointsAreNoFigure) {
  MOCAPDB_REQUIRE_SHARED_DATA("gltf/RiggedSimple.gltf");
  std::vector<ImportedClip> clips;
  ASSERT_TRUE(ImportFile(testing::SharedData("gltf/RiggedSimple.gltf"), {}, &clips).ok());
  runtime::FeatureJoints f;
  const Status s = runtime::FindFeatureJoints(clips[0].clip.skeleton, {}, &f);
  EXPECT_NE(s.message().find("name it with an override"), std::string::npos) << s.message();
}

// The Bandai skeleton with its names blanked: its branching gives the hands and the head the
// names give, the feet on the same legs (the toes, where those chains end) and so the same hips.
// Its rest offsets are no standing pose (every joint carries rotations), so the sides are the
// rest pose's guess: compared as pairs.
TEST(FeatureJointsOnFiles, BandaiSkeletonWithoutNames) {
  const std::string file = testing::SharedData("bandai1/dataset-1_walk_normal_001.bvh");
  MOCAPDB_REQUIRE_SHARED_DATA("bandai1/dataset-1_walk_normal_001.bvh");
  std::vector<ImportedClip> clips;
  ASSERT_TRUE(ImportFile(file, {}, &clips).ok());
  runtime::Skeleton sk = clips[0].clip.skeleton;
  runtime::FeatureJoints named, blank;
  ASSERT_TRUE(runtime::FindFeatureJoints(sk, {}, &named).ok());
  for (int j = 0; j < sk.joint_count(); ++j) sk.joint_names[j] = "joint" + std::to_string(j);
  const Status s = runtime::FindFeatureJoints(sk, {}, &blank);
  ASSERT_TRUE(s.ok()) << s.message();
  const auto pair = [](int a, int b) { return std::minmax(a, b); };
  using runtime::kLeftFoot, runtime::kLeftHand, runtime::kRightFoot, runtime::kRightHand;
  EXPECT_EQ(blank.effectors[runtime::kHead], named.effectors[runtime::kHead]);
  EXPECT_EQ(pair(blank.effectors[kLeftHand], blank.effectors[kRightHand]),
            pair(named.effectors[kLeftHand], named.effectors[kRightHand]));
  EXPECT_EQ(pair(sk.parents[blank.effectors[kLeftFoot]], sk.parents[blank.effectors[kRightFoot]]),
            pair(named.effectors[kLeftFoot], named.effectors[kRightFoot]));
  EXPECT_EQ(pair(blank.left_hip, blank.right_hip), pair(named.left_hip, named.right_hip));
}

// The fox with its names blanked: its spine runs forward, so the tail (three joints) ends
// farther "down" than the hind feet; the legs are the pair with as many joints each (four).
TEST(FeatureJointsOnFiles, FoxWithoutNamesTheTailIsNoLeg) {
  MOCAPDB_REQUIRE_SHARED_DATA("gltf/Fox.gltf");
  std::vector<ImportedClip> clips;
  ASSERT_TRUE(ImportFile(testing::SharedData("gltf/Fox.gltf"), {}, &clips).ok());
  runtime::Skeleton sk = clips[0].clip.skeleton;
  const std::vector<std::string> names = sk.joint_names;
  for (int j = 0; j < sk.joint_count(); ++j) sk.joint_names[j] = "joint" + std::to_string(j);
  runtime::FeatureJoints f;
  const Status s = runtime::FindFeatureJoints(sk, {}, &f);
  ASSERT_TRUE(s.ok()) << s.message();
  std::set<std::string> got;
  for (const int e : f.effectors) got.insert(names[e]);
  EXPECT_EQ(got, (std::set<std::string>{"b_LeftHand_011", "b_RightHand_08", "b_LeftFoot02_018",
                                        "b_RightFoot02_022", "b_Head_05"}));
}

}  // namespace
}  // namespace mocapdb::importers
