#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>

#include "mocapdb/runtime/motion_index.h"

namespace mocapdb::runtime {
namespace {

constexpr ChannelType kYXZ[] = {ChannelType::kRotationY, ChannelType::kRotationX,
                                ChannelType::kRotationZ};
constexpr ChannelType kRootChannels[] = {ChannelType::kTranslationX, ChannelType::kTranslationY,
                                         ChannelType::kTranslationZ, ChannelType::kRotationY,
                                         ChannelType::kRotationX,    ChannelType::kRotationZ};

// A humanoid with the given joint names: {hips, left up-leg, left foot, right up-leg, right
// foot, spine, head, left arm, left hand, right arm, right hand}.
Skeleton Humanoid(const std::array<const char*, 11>& n) {
  Skeleton sk;
  const int hips = sk.AddJoint(n[0], -1, Eigen::Vector3f::Zero(), kRootChannels);
  const int lup = sk.AddJoint(n[1], hips, {10, -5, 0}, kYXZ);
  sk.AddJoint(n[2], lup, {0, -80, 0}, kYXZ);
  const int rup = sk.AddJoint(n[3], hips, {-10, -5, 0}, kYXZ);
  sk.AddJoint(n[4], rup, {0, -80, 0}, kYXZ);
  const int spine = sk.AddJoint(n[5], hips, {0, 20, 0}, kYXZ);
  sk.AddJoint(n[6], spine, {0, 40, 0}, kYXZ);
  const int larm = sk.AddJoint(n[7], spine, {15, 30, 0}, kYXZ);
  sk.AddJoint(n[8], larm, {30, 0, 0}, kYXZ);
  const int rarm = sk.AddJoint(n[9], spine, {-15, 30, 0}, kYXZ);
  sk.AddJoint(n[10], rarm, {-30, 0, 0}, kYXZ);
  return sk;
}

const std::array<std::string, kEndEffectorCount> kNoOverride{};

// Humanoid's joint names in the Mixamo style.
constexpr std::array<const char*, 11> kMixamoNames = {
    "Hips", "LeftUpLeg", "LeftFoot", "RightUpLeg", "RightFoot", "Spine",
    "Head", "LeftArm",   "LeftHand", "RightArm",   "RightHand"};

// The feature joints of a skeleton whose names the heuristic knows.
FeatureJoints JointsOf(const Skeleton& sk) {
  FeatureJoints joints;
  EXPECT_TRUE(FindFeatureJoints(sk, kNoOverride, &joints).ok());
  return joints;
}

// `frames` frames of channel values drawn uniformly from [lo, hi] (the same for the same seed).
std::vector<float> RandomFrames(const Skeleton& sk, size_t frames, float lo, float hi,
                                unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> angle(lo, hi);
  std::vector<float> values(frames * sk.channel_count());
  for (float& v : values) v = angle(rng);
  return values;
}

TEST(FeatureJoints, FindsJointsAcrossNamingConventions) {
  const std::array<std::array<const char*, 11>, 4> conventions = {{
      kMixamoNames,
      {"Hips", "UpperLeg_L", "Foot_L", "UpperLeg_R", "Foot_R", "Chest", "Head", "UpperArm_L",
       "Hand_L", "UpperArm_R", "Hand_R"},  // Bandai
      {"pelvis", "l_hip", "l_ankle", "r_hip", "r_ankle", "spine", "head", "l_shoulder", "l_wrist",
       "r_shoulder", "r_wrist"},
      {"hip", "lthigh", "lfoot", "rthigh", "rfoot", "abdomen", "head", "lshldr", "lhand", "rshldr",
       "rhand"},
  }};
  for (const auto& names : conventions) {
    const Skeleton sk = Humanoid(names);
    FeatureJoints f;
    const Status s = FindFeatureJoints(sk, kNoOverride, &f);
    ASSERT_TRUE(s.ok()) << names[0] << ": " << s.message();
    EXPECT_EQ(f.effectors[kLeftHand], 8) << names[8];
    EXPECT_EQ(f.effectors[kRightHand], 10) << names[10];
    EXPECT_EQ(f.effectors[kLeftFoot], 2) << names[2];
    EXPECT_EQ(f.effectors[kRightFoot], 4) << names[4];
    EXPECT_EQ(f.effectors[kHead], 6);
    EXPECT_EQ(f.root, 0);
    EXPECT_EQ(f.left_hip, 1);
    EXPECT_EQ(f.right_hip, 3);
  }
}

TEST(FeatureJoints, PrefersTheJointClosestToTheRoot) {
  Skeleton sk = Humanoid(kMixamoNames);
  sk.AddJoint("LeftHandIndex1", 8, {3, 0, 0}, kYXZ);
  sk.AddJoint("LeftToeBase", 2, {0, 0, 10}, kYXZ);
  FeatureJoints f;
  ASSERT_TRUE(FindFeatureJoints(sk, kNoOverride, &f).ok());
  EXPECT_EQ(f.effectors[kLeftHand], 8);
  EXPECT_EQ(f.effectors[kLeftFoot], 2);
}

// Humanoid(), its names saying nothing, its rest translations mapped by `turn` (a rotation or a
// mirror).
Skeleton Anonymous(const Eigen::Matrix3f& turn = Eigen::Matrix3f::Identity()) {
  Skeleton sk = Humanoid({"root", "a", "b", "c", "d", "e", "f", "g", "h", "i", "j"});
  for (Eigen::Vector3f& t : sk.rest_translations) t = turn * t;
  return sk;
}

void ExpectHumanoidJoints(const FeatureJoints& f) {
  EXPECT_EQ(f.effectors[kLeftHand], 8);
  EXPECT_EQ(f.effectors[kRightHand], 10);
  EXPECT_EQ(f.effectors[kLeftFoot], 2);
  EXPECT_EQ(f.effectors[kRightFoot], 4);
  EXPECT_EQ(f.effectors[kHead], 6);
  EXPECT_EQ(f.root, 0);
  EXPECT_EQ(f.left_hip, 1);
  EXPECT_EQ(f.right_hip, 3);
}

TEST(FeatureJoints, WithoutNamesTheBranchingAndTheRestPoseTell) {
  FeatureJoints f;
  // Y up, facing +Z: the left limbs are on +X (as Humanoid() builds them).
  ASSERT_TRUE(FindFeatureJoints(Anonymous(), kNoOverride, &f).ok());
  ExpectHumanoidJoints(f);
  // Z up, facing -Y (Blender's frame): the same skeleton turned about X.
  const Eigen::Matrix3f z_up =
      Eigen::AngleAxisf(std::numbers::pi_v<float> / 2, Eigen::Vector3f::UnitX()).matrix();
  ASSERT_TRUE(FindFeatureJoints(Anonymous(z_up), kNoOverride, &f).ok());
  ExpectHumanoidJoints(f);
  // Mirrored, with names that give the sides: the names win over the pose.
  Skeleton named = Anonymous(Eigen::Vector3f(-1, 1, 1).asDiagonal());
  named.joint_names = {"root",          "leg_joint_L_1", "leg_joint_L_2", "leg_joint_R_1",
                       "leg_joint_R_2", "torso",         "neck",          "arm_joint_L_1",
                       "arm_joint_L_2", "arm_joint_R_1", "arm_joint_R_2"};
  ASSERT_TRUE(FindFeatureJoints(named, kNoOverride, &f).ok());
  ExpectHumanoidJoints(f);
  // The same mirror without names: the pose decides, so the sides swap.
  ASSERT_TRUE(
      FindFeatureJoints(Anonymous(Eigen::Vector3f(-1, 1, 1).asDiagonal()), kNoOverride, &f).ok());
  EXPECT_EQ(f.effectors[kLeftHand], 10);
  EXPECT_EQ(f.effectors[kLeftFoot], 4);
}

TEST(FeatureJoints, WithoutNamesFingersToesAndATailAreNotLimbs) {
  Skeleton sk = Anonymous();
  const int left_toe = sk.AddJoint("k", 2, {0, -5, 10}, kYXZ);  // the legs go on to toes
  const int right_toe = sk.AddJoint("l", 4, {0, -5, 10}, kYXZ);
  for (int i = 0; i < 3; ++i)
    sk.AddJoint("f" + std::to_string(i), 8, {5, 0, 2.0f * float(i)}, kYXZ);
  // A tail from the hips, as many joints as a leg, pointing back and a little down.
  const int t1 = sk.AddJoint("t1", 0, {0, -2, -20}, kYXZ);
  sk.AddJoint("t3", sk.AddJoint("t2", t1, {0, -10, -20}, kYXZ), {0, -10, -20}, kYXZ);
  // Three joints hanging from the head (eyes, jaw): a split, but a small subtree, not the chest.
  for (int i = 0; i < 3; ++i)
    sk.AddJoint("e" + std::to_string(i), 6, {2.0f * float(i), 5, 5}, kYXZ);
  FeatureJoints f;
  ASSERT_TRUE(FindFeatureJoints(sk, kNoOverride, &f).ok());
  EXPECT_EQ(f.effectors[kLeftHand], 8);  // where the fingers split
  EXPECT_EQ(f.effectors[kRightHand], 10);
  EXPECT_EQ(f.effectors[kLeftFoot], left_toe);  // where the leg chains end
  EXPECT_EQ(f.effectors[kRightFoot], right_toe);
  EXPECT_EQ(f.effectors[kHead], 6);  // where the face splits
}

TEST(FeatureJoints, OverridesAndClearErrors) {
  // A chain of joints has no hips or chest to find.
  Skeleton chain;
  int parent = chain.AddJoint("root", -1, Eigen::Vector3f::Zero(), kRootChannels);
  for (const char* name : {"a", "b", "c", "d", "e"}) {
    parent = chain.AddJoint(name, parent, {0, 10, 0}, kYXZ);
  }
  FeatureJoints f;
  const Status missing = FindFeatureJoints(chain, kNoOverride, &f);
  EXPECT_NE(missing.message().find("cannot find the left hand"), std::string::npos);
  EXPECT_NE(missing.message().find("three branches"), std::string::npos) << missing.message();
  const Skeleton sk = Anonymous();
  const std::array<std::string, kEndEffectorCount> names = {"j", "h", "b", "d", "f"};
  ASSERT_TRUE(FindFeatureJoints(sk, names, &f).ok());
  EXPECT_EQ(f.effectors[kLeftHand], 10);  // the overrides win over the structure
  EXPECT_EQ(f.effectors[kRightHand], 8);
  const std::array<std::string, kEndEffectorCount> bad = {"h", "j", "b", "nope", "f"};
  EXPECT_NE(FindFeatureJoints(sk, bad, &f).message().find("override 'nope'"), std::string::npos);
}

TEST(Features, SameMotionWhereverAndWhicheverWayItGoes) {
  const Skeleton sk = Humanoid(kMixamoNames);
  const FeatureJoints joints = JointsOf(sk);
  std::vector<float> a = RandomFrames(sk, 1, -40, 40, 5);
  a[0] = 3, a[1] = 95, a[2] = -7;
  std::vector<float> b = a;  // the same pose, moved and turned about the vertical axis
  b[0] += 250, b[2] -= 120, b[3] += 73;
  std::vector<float> fa(kFeatureDims), fb(kFeatureDims);
  std::vector<FeatureLanes> scratch(sk.joint_count());
  ASSERT_TRUE((FeatureJob{&sk, &joints, a, fa, scratch, {}}).Run().ok());
  ASSERT_TRUE((FeatureJob{&sk, &joints, b, fb, scratch, {}}).Run().ok());
  for (int k = 0; k < kFeatureDims; ++k) EXPECT_NEAR(fa[k], fb[k], 1e-3) << k;
  // In the rest pose the left hand is to the left (+x), the head up, the feet down, in leg
  // lengths.
  std::vector<float> rest(sk.channel_count(), 0.0f);
  ASSERT_TRUE((FeatureJob{&sk, &joints, rest, fa, scratch, {}}).Run().ok());
  const float legs = joints.leg_length;
  EXPECT_NEAR(fa[3 * kLeftHand + 0], 45 / legs, 1e-6);
  EXPECT_NEAR(fa[3 * kRightHand + 0], -45 / legs, 1e-6);
  EXPECT_NEAR(fa[3 * kHead + 1], 60 / legs, 1e-6);
  EXPECT_NEAR(fa[3 * kLeftFoot + 1], -85 / legs, 1e-6);
}

// The unit is the legs' length in the rest pose (hip offset and thigh-to-foot bone: sqrt(125) +
// 80), so the same body in metres, or scaled by a node above it, has the same features; a rest pose
// without lengths keeps the skeleton's units.
TEST(Features, InLegLengthsWhateverTheUnits) {
  const Skeleton cm = Humanoid(kMixamoNames);
  const FeatureJoints joints = JointsOf(cm);
  EXPECT_FLOAT_EQ(joints.leg_length, std::sqrt(125.0f) + 80);
  EXPECT_EQ(RestLegLength(cm, joints), joints.leg_length);
  Skeleton m = cm;
  for (Eigen::Vector3f& t : m.rest_translations) t *= 0.01f;
  const FeatureJoints mj = JointsOf(m);
  EXPECT_FLOAT_EQ(mj.leg_length, 0.01f * joints.leg_length);
  std::vector<float> a = RandomFrames(cm, 3, -40, 40, 11);
  std::vector<float> b = a;
  for (size_t f = 0; f < 3; ++f) {  // the root's translation channels come first
    for (int k = 0; k < 3; ++k) b[f * cm.channel_count() + k] *= 0.01f;
  }
  std::vector<float> fa(3 * kFeatureDims), fb(3 * kFeatureDims);
  std::vector<FeatureLanes> scratch(cm.joint_count());
  ASSERT_TRUE((FeatureJob{&cm, &joints, a, fa, scratch, {}}).Run().ok());
  ASSERT_TRUE((FeatureJob{&m, &mj, b, fb, scratch, {}}).Run().ok());
  float largest = 0;
  for (size_t k = 0; k < fa.size(); ++k) {
    EXPECT_NEAR(fa[k], fb[k], 1e-5) << k;
    largest = std::max(largest, std::fabs(fa[k]));
  }
  EXPECT_GT(largest, 0.3f);  // body-sized numbers, not centimetres
  EXPECT_LT(largest, 3.0f);
  // A scale above the legs shortens them as it shortens the motion.
  Skeleton scaled = cm;
  scaled.rest_scales[0] = Eigen::Vector3f::Constant(0.5f);
  EXPECT_FLOAT_EQ(JointsOf(scaled).leg_length, 0.5f * joints.leg_length);
  Skeleton flat = cm;
  for (Eigen::Vector3f& t : flat.rest_translations) t.setZero();
  EXPECT_EQ(JointsOf(flat).leg_length, 1.0f);
}

// Skeletons with more joints than FeatureJob plans for on the stack compute every joint: the
// same features as the same body with fewer joints.
TEST(Features, LargeSkeletonsGiveTheSameFeatures) {
  const Skeleton small = Humanoid(kMixamoNames);
  Skeleton large = Humanoid(kMixamoNames);
  for (int i = 0; i < 600; ++i) large.AddJoint("Prop" + std::to_string(i), 0, {1, 2, 3}, kYXZ);
  FeatureJoints fs, fl;
  ASSERT_TRUE(FindFeatureJoints(small, kNoOverride, &fs).ok());
  ASSERT_TRUE(FindFeatureJoints(large, kNoOverride, &fl).ok());
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> angle(-60, 60);
  std::vector<float> a(small.channel_count()), b(large.channel_count());
  for (float& v : a) v = angle(rng);
  for (size_t c = 0; c < b.size(); ++c) b[c] = c < a.size() ? a[c] : angle(rng);
  std::vector<float> out_small(kFeatureDims), out_large(kFeatureDims);
  std::vector<FeatureLanes> scratch(large.joint_count());
  ASSERT_TRUE((FeatureJob{&small, &fs, a, out_small, scratch, {}}).Run().ok());
  ASSERT_TRUE((FeatureJob{&large, &fl, b, out_large, scratch, {}}).Run().ok());
  EXPECT_EQ(out_small, out_large);
}

// FeatureChannels names every channel FeatureJob reads: the others may hold anything (a
// lead-only decode leaves them as they were) and the features keep their bits.
TEST(Features, FeatureChannelsAreAllTheyRead) {
  const Skeleton sk = Humanoid(kMixamoNames);
  FeatureJoints joints;
  ASSERT_TRUE(FindFeatureJoints(sk, kNoOverride, &joints).ok());
  const std::vector<uint8_t> read = FeatureChannels(sk, joints);
  ASSERT_EQ(read.size(), sk.channel_count());
  // Unread: the rotations of both feet, the head and both hands (their positions are their
  // parents' business); every channel above them is read.
  std::vector<uint8_t> expected(sk.channel_count(), 1);
  for (const char* name : {"LeftFoot", "RightFoot", "Head", "LeftHand", "RightHand"}) {
    const int j = sk.FindJoint(name);
    ASSERT_GE(j, 0) << name;
    for (uint32_t c = sk.channel_begin[j]; c < sk.channel_begin[j + 1]; ++c) expected[c] = 0;
  }
  EXPECT_EQ(read, expected);
  const std::vector<float> a = RandomFrames(sk, 4, -50, 50, 9);
  std::vector<float> b = a;
  for (size_t i = 0; i < b.size(); ++i) {
    if (!read[i % sk.channel_count()]) b[i] = std::numeric_limits<float>::quiet_NaN();
  }
  std::vector<float> fa(4 * kFeatureDims), fb(4 * kFeatureDims);
  std::vector<FeatureLanes> scratch(sk.joint_count());
  ASSERT_TRUE((FeatureJob{&sk, &joints, a, fa, scratch, {}}).Run().ok());
  ASSERT_TRUE((FeatureJob{&sk, &joints, b, fb, scratch, {}}).Run().ok());
  EXPECT_EQ(std::memcmp(fa.data(), fb.data(), fa.size() * sizeof(float)), 0);
  // Past the joints FeatureJob plans for, it computes every joint: every channel is read.
  Skeleton large = Humanoid(kMixamoNames);
  for (int i = 0; i < 600; ++i) large.AddJoint("Prop" + std::to_string(i), 0, {1, 2, 3}, kYXZ);
  ASSERT_TRUE(FindFeatureJoints(large, kNoOverride, &joints).ok());
  EXPECT_EQ(FeatureChannels(large, joints), std::vector<uint8_t>(large.channel_count(), 1));
}

// A frame list picks frames of the values in its order (repeats allowed), as if each were run on
// its own; a frame past the values is an error.
TEST(Features, FrameListPicksFrames) {
  const Skeleton sk = Humanoid(kMixamoNames);
  const FeatureJoints joints = JointsOf(sk);
  const size_t frames = 5;
  const std::vector<float> values = RandomFrames(sk, frames, -90, 90, 9);
  std::vector<float> all(frames * kFeatureDims);
  std::vector<FeatureLanes> scratch(sk.joint_count());
  ASSERT_TRUE((FeatureJob{&sk, &joints, values, all, scratch, {}}).Run().ok());
  const std::vector<uint32_t> pick = {4, 0, 4, 2};
  std::vector<float> picked(pick.size() * kFeatureDims);
  ASSERT_TRUE((FeatureJob{&sk, &joints, values, picked, scratch, pick}).Run().ok());
  for (size_t i = 0; i < pick.size(); ++i) {
    for (int k = 0; k < kFeatureDims; ++k) {
      EXPECT_EQ(picked[i * kFeatureDims + k], all[pick[i] * kFeatureDims + k]) << i << " " << k;
    }
  }
  // Frames differ, so a list that ignored the picks would fail above.
  EXPECT_NE(all[0], all[4 * kFeatureDims]);
  const std::vector<uint32_t> past = {1, 5};
  const Status s = FeatureJob{&sk, &joints, values, picked, scratch, past}.Run();
  EXPECT_NE(s.message().find("frame 5 past the values' 5"), std::string::npos) << s.message();
  std::vector<float> small(kFeatureDims);
  EXPECT_FALSE((FeatureJob{&sk, &joints, values, small, scratch, pick}).Run().ok());
}

// FeatureJob runs kFeatureLanes frames at once: a frame's features are the same bits whatever
// lane it lands in and however many frames share its job (a tail of fewer frames repeats the
// last one), so the search's sampled curves match the baker's.
TEST(Features, EveryFrameGetsTheSameBitsInAnyLane) {
  const Skeleton sk = Humanoid(kMixamoNames);
  const FeatureJoints joints = JointsOf(sk);
  const uint32_t frames = 3 * kFeatureLanes - 3;
  std::vector<float> values = RandomFrames(sk, frames, -400, 400, 21);
  values[5] = 1e7f;  // a rotation past the exact reduction: libm's path in one lane only
  std::vector<FeatureLanes> scratch(sk.joint_count());
  std::vector<float> all(frames * kFeatureDims);
  ASSERT_TRUE((FeatureJob{&sk, &joints, values, all, scratch, {}}).Run().ok());
  std::vector<uint32_t> reversed;
  for (uint32_t f = frames; f-- > 0;) reversed.push_back(f);
  std::vector<float> back(frames * kFeatureDims), one(kFeatureDims);
  ASSERT_TRUE((FeatureJob{&sk, &joints, values, back, scratch, reversed}).Run().ok());
  for (uint32_t f = 0; f < frames; ++f) {
    const std::vector<uint32_t> alone = {f};
    ASSERT_TRUE((FeatureJob{&sk, &joints, values, one, scratch, alone}).Run().ok());
    for (int k = 0; k < kFeatureDims; ++k) {
      const float want = all[f * kFeatureDims + k];
      EXPECT_EQ(std::bit_cast<uint32_t>(one[k]), std::bit_cast<uint32_t>(want)) << f << " " << k;
      EXPECT_EQ(std::bit_cast<uint32_t>(back[(frames - 1 - f) * kFeatureDims + k]),
                std::bit_cast<uint32_t>(want))
          << f << " " << k;
    }
  }
  EXPECT_NE(all[0], all[kFeatureDims]);  // frames differ
}

// The rotations' sines and cosines: within a few float ulp of the exact values over many turns
// and at every quadrant boundary (where a reduction in radians loses most), exact at the
// multiples of 90 degrees; past 2^22 degrees, and for non-finite angles, libm's.
TEST(Features, SinCosDegreesIsAccurateEverywhere) {
  std::vector<float> angles = {0.0f,       -0.0f,       1e-30f,    -1e-20f, 45.0f,
                               -45.0f,     89.99999f,   90.0f,     180.0f,  -270.0f,
                               359.99997f, 1e5f + 0.5f, 4194303.5f};
  for (int q = -16; q <= 16; ++q) {
    const float b = 45.0f * float(q);
    angles.push_back(std::nextafter(b, -1e9f)), angles.push_back(std::nextafter(b, 1e9f));
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> wide(-3600, 3600);
  for (int i = 0; i < 20000; ++i) angles.push_back(wide(rng));
  while (angles.size() % kFeatureLanes != 0) angles.push_back(0.0f);
  float s[kFeatureLanes], c[kFeatureLanes];
  double worst = 0;
  for (size_t i = 0; i < angles.size(); i += kFeatureLanes) {
    SinCosDegrees(&angles[i], s, c);
    for (int l = 0; l < kFeatureLanes; ++l) {
      const double d = angles[i + size_t(l)];
      const double r = std::fmod(d, 360.0) * (std::numbers::pi / 180.0);
      const double ws = std::sin(r), wc = std::cos(r);
      // Relative to the value, with the absolute floor of a float near 1 (2^-24).
      const double es = std::fabs(s[l] - ws) / (std::fabs(ws) + 6e-8);
      const double ec = std::fabs(c[l] - wc) / (std::fabs(wc) + 6e-8);
      worst = std::max({worst, es, ec});
      ASSERT_LT(es, 2.5e-7) << d;
      ASSERT_LT(ec, 2.5e-7) << d;
    }
  }
  EXPECT_GT(worst, 0.0);  // not exact everywhere: the comparison compares
  const float exact[kFeatureLanes] = {0, 90, 180, 270, -90, -180, 360, 720};
  SinCosDegrees(exact, s, c);
  const float want_s[kFeatureLanes] = {0, 1, 0, -1, -1, 0, 0, 0};
  const float want_c[kFeatureLanes] = {1, 0, -1, 0, 0, -1, 1, 1};
  for (int l = 0; l < kFeatureLanes; ++l) {
    EXPECT_EQ(s[l], want_s[l]) << exact[l];
    EXPECT_EQ(c[l], want_c[l]) << exact[l];
  }
  const float inf = std::numeric_limits<float>::infinity();
  const float odd[kFeatureLanes] = {1e7f, -3e9f, 4194304.0f, inf, -inf, std::nanf(""), 10, 20};
  SinCosDegrees(odd, s, c);
  for (int l = 0; l < 6; ++l) {
    const float a = odd[l] * (std::numbers::pi_v<float> / 180.0f);
    EXPECT_EQ(std::bit_cast<uint32_t>(s[l]), std::bit_cast<uint32_t>(std::sin(a))) << odd[l];
    EXPECT_EQ(std::bit_cast<uint32_t>(c[l]), std::bit_cast<uint32_t>(std::cos(a))) << odd[l];
  }
  EXPECT_NEAR(s[6], std::sin(10 * std::numbers::pi / 180), 1e-7);  // lanes beside them are kept
}

TEST(MotionIndex, EigenvaluesOfAKnownCovariance) {
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(kFeatureDims, kFeatureDims);
  cov(3, 3) = 9, cov(7, 7) = 4, cov(11, 11) = 1;
  const MotionIndex index = MotionIndexFromCovariance(cov);
  // 9/14 = 0.64, then 13/14 = 0.93 > 0.9: two eigenvalues are kept.
  ASSERT_EQ(index.length(), 2);
  EXPECT_NEAR(index.eigenvalues[0], 9, 1e-6);
  EXPECT_NEAR(index.eigenvalues[1], 4, 1e-6);
  EXPECT_NEAR(std::fabs(index.vector(0)[3]), 1, 1e-6);
  EXPECT_NEAR(std::fabs(index.vector(1)[7]), 1, 1e-6);
  EXPECT_EQ(MotionIndexFromCovariance(cov, 0.99).length(), 3);
  EXPECT_EQ(MotionIndexFromCovariance(Eigen::MatrixXd::Zero(kFeatureDims, kFeatureDims)).length(),
            0);
}

TEST(MotionIndex, CovarianceOfFeatures) {
  // x alternates +-2 on dimension 0, y = 3x on dimension 1: variance 4 and 36, covariance 12.
  std::vector<float> features;
  for (int i = 0; i < 10; ++i) {
    std::vector<float> row(kFeatureDims, 1.0f);
    row[0] = i % 2 ? 2.0f : -2.0f;
    row[1] = 3 * row[0];
    features.insert(features.end(), row.begin(), row.end());
  }
  const Eigen::MatrixXd cov = FeatureCovariance(features);
  EXPECT_NEAR(cov(0, 0), 4, 1e-9);
  EXPECT_NEAR(cov(1, 1), 36, 1e-9);
  EXPECT_NEAR(cov(0, 1), 12, 1e-9);
  EXPECT_NEAR(cov(5, 5), 0, 1e-9);
  const MotionIndex index = ComputeMotionIndex(features);
  ASSERT_EQ(index.length(), 1);  // one direction of motion: (1, 3) / sqrt(10)
  EXPECT_NEAR(index.eigenvalues[0], 40, 1e-4);
  EXPECT_NEAR(std::fabs(index.vector(0)[1] / index.vector(0)[0]), 3, 1e-4);
}

MotionIndex RandomIndex(std::mt19937& rng, int m) {
  std::normal_distribution<double> normal;
  Eigen::MatrixXd a(kFeatureDims, kFeatureDims);
  for (int i = 0; i < a.size(); ++i) a.data()[i] = normal(rng);
  const Eigen::MatrixXd cov = a * a.transpose();
  MotionIndex index = MotionIndexFromCovariance(cov, 1.1);
  index.eigenvalues.resize(m);
  index.eigenvectors.resize(size_t(m) * kFeatureDims);
  return index;
}

TEST(EigenDis, SelfIsOneRangeAndSignInvariance) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 20; ++trial) {
    const MotionIndex a = RandomIndex(rng, 4), b = RandomIndex(rng, 3);
    EXPECT_NEAR(EigenDis(a, a), 1.0, 1e-6);
    const double ab = EigenDis(a, b), ba = EigenDis(b, a);
    EXPECT_GE(ab, 0.0);
    EXPECT_LE(ab, 1.0);
    EXPECT_GE(ba, 0.0);
    EXPECT_LE(ba, 1.0);
    MotionIndex flipped = b;
    for (float& v : flipped.eigenvectors) v = -v;  // eigenvector signs are arbitrary
    EXPECT_NEAR(EigenDis(a, flipped), ab, 1e-9);
    EXPECT_NEAR(EigenDis(flipped, a), ba, 1e-9);
  }
}

TEST(EigenDis, SymmetricWhenTheWeightsAgree) {
  // The score weighs by the query's eigenvalues; with equal eigenvalues (and lengths) both
  // directions weigh alike and the score is symmetric, as the correlations are.
  std::mt19937 rng(11);
  for (int trial = 0; trial < 10; ++trial) {
    MotionIndex a = RandomIndex(rng, 3), b = RandomIndex(rng, 3);
    b.eigenvalues = a.eigenvalues;
    EXPECT_NEAR(EigenDis(a, b), EigenDis(b, a), 1e-9);
  }
}

TEST(EigenDis, ShorterTargetAndEmptyQuery) {
  std::mt19937 rng(2);
  const MotionIndex a = RandomIndex(rng, 3);
  MotionIndex first_only = a;
  first_only.eigenvalues.resize(1);
  first_only.eigenvectors.resize(kFeatureDims);
  // Only the first term remains: the query's first normalized weight.
  const double w0 = a.eigenvalues[0] / (a.eigenvalues[0] + a.eigenvalues[1] + a.eigenvalues[2]);
  EXPECT_NEAR(EigenDis(a, first_only), w0, 1e-6);
  EXPECT_NEAR(EigenDis(first_only, a), 1.0, 1e-6);
  EXPECT_EQ(EigenDis(MotionIndex{}, a), 0.0);
}

TEST(SimplifyCurve, KeepsTheCornersFirst) {
  // A 1D polyline over 101 frames with corners at frames 30 and 70.
  std::vector<float> curve;
  for (int i = 0; i <= 100; ++i) {
    curve.push_back(i <= 30   ? float(i)
                    : i <= 70 ? 30.0f - float(i - 30) * 2
                              : -50.0f + float(i - 70));
  }
  const std::vector<uint32_t> four = SimplifyCurve(curve, 1, 4.0 / 101);
  EXPECT_EQ(four, (std::vector<uint32_t>{0, 30, 70, 100}));
  const std::vector<uint32_t> fifth = SimplifyCurve(curve, 1, 0.2);
  EXPECT_EQ(fifth.size(), 21u);
  EXPECT_TRUE(std::is_sorted(fifth.begin(), fifth.end()));
  EXPECT_EQ(std::adjacent_find(fifth.begin(), fifth.end()), fifth.end());
  EXPECT_EQ(fifth.front(), 0u);
  EXPECT_EQ(fifth.back(), 100u);
  EXPECT_EQ(SimplifyCurve(std::span<const float>(curve).first(2), 1, 0.2).size(), 2u);
}

}  // namespace
}  // namespace mocapdb::runtime
