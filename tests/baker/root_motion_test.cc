// Root motion: a character's place and heading on the ground, how it moves between two times, a
// pose put in place or lined up with another, on motions whose world movement is known.
#include "mocapdb/runtime/root_motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "database_bytes.h"
#include "moved_bvh.h"
#include "test_data.h"

namespace mocapdb::baker {
namespace {

using runtime::CharacterFrame;
using runtime::Database;
using runtime::JointTransform;
using runtime::RootMotion;
using testing::Bytes;
using testing::Temp;

constexpr double kDegrees = std::numbers::pi / 180.0;

std::string Text(double v) {
  char s[32];
  std::snprintf(s, sizeof(s), "%.4f", v);
  return s;
}

struct Sampled {
  CharacterFrame frame;
  std::vector<JointTransform> locals;
};

Sampled Sample(const Database& db, uint32_t clip, double time) {
  const size_t n = size_t(db.skeletons()[db.clips()[clip].skeleton].joint_count());
  Sampled s;
  s.locals.resize(n);
  std::vector<Eigen::Affine3f> globals(n);
  const runtime::Status st =
      runtime::SampleCharacterFrameJob{&db, clip, time, s.locals, globals, &s.frame}.Run();
  EXPECT_TRUE(st.ok()) << st.message();
  return s;
}

CharacterFrame FrameOf(const runtime::Skeleton& sk, const runtime::FeatureJoints& joints,
                       const std::vector<JointTransform>& locals) {
  std::vector<Eigen::Affine3f> globals(locals.size());
  EXPECT_TRUE((runtime::LocalToModelJob{&sk, locals, globals}.Run().ok()));
  return runtime::PoseCharacterFrame(globals, joints);
}

// The feature root's height along the up axis.
float PelvisHeight(const runtime::Skeleton& sk, const runtime::FeatureJoints& joints,
                   const std::vector<JointTransform>& locals) {
  std::vector<Eigen::Affine3f> globals(locals.size());
  EXPECT_TRUE((runtime::LocalToModelJob{&sk, locals, globals}.Run().ok()));
  return globals[size_t(joints.root)].translation().dot(runtime::ReferenceFrame(joints.up).up);
}

void ExpectSameFrame(const CharacterFrame& a, const CharacterFrame& b, float tolerance) {
  EXPECT_LT((a.position - b.position).norm(), tolerance);
  EXPECT_LT((a.left - b.left).norm(), 1e-5f);
  EXPECT_LT((a.forward - b.forward).norm(), 1e-5f);
  EXPECT_LT((a.up - b.up).norm(), 1e-6f);
}

// The walk's first pose, carried over the ground and turned by a world joint above it: frame n
// is moved by (2n, 0, -n) and turned by 3n degrees about +Y. The character frame follows the
// world exactly, so the root motion is what the world did to the pose's frame.
TEST(RootMotion, FollowsAPoseCarriedAndTurnedOverTheGround) {
  const std::string folder = Temp("root_motion_moved");
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  const std::string moved = WorldBvh(
      Bytes(testing::Assets("bvh/walk_001.bvh")), "3 Xposition Zposition Yrotation",
      [](int n) { return Text(2.0 * n) + " " + Text(-1.0 * n) + " " + Text(3.0 * n); }, true);
  ASSERT_TRUE(importers::WriteFileAtomic(folder + "/moved.bvh", moved).ok());
  const auto db = BakeAndOpen({folder}, Temp("root_motion_moved.mocapdb"));
  ASSERT_TRUE(db);
  ASSERT_EQ(db->clips().size(), 1u);
  const runtime::DatabaseClip& clip = db->clips()[0];
  ASSERT_GT(clip.frame_count, 60u);
  const CharacterFrame f0 = Sample(*db, 0, 0.0).frame;
  EXPECT_NEAR(f0.up.y(), 1.0f, 1e-6f);  // a standing pose: +Y up, as baked
  for (const uint32_t n : {1u, 10u, 30u, 59u, 60u}) {
    SCOPED_TRACE(n);
    const double angle = 3.0 * n * kDegrees;
    const Eigen::Matrix3f turn =
        Eigen::AngleAxisf(float(angle), Eigen::Vector3f::UnitY()).toRotationMatrix();
    const Eigen::Vector3f carried(2.0f * float(n), 0.0f, -1.0f * float(n));
    const Eigen::Vector3f position = carried + turn * f0.position;
    const CharacterFrame fn = Sample(*db, 0, n * clip.frame_time).frame;
    EXPECT_LT((fn.position - position).norm(), 1e-3f);
    EXPECT_LT((fn.left - turn * f0.left).norm(), 1e-5f);
    const RootMotion m = runtime::RootMotionBetween(f0, fn);
    {  // the same in one job, as a game asks each tick
      std::vector<JointTransform> l(Sample(*db, 0, 0.0).locals.size());
      std::vector<Eigen::Affine3f> g(l.size());
      RootMotion job;
      ASSERT_TRUE((runtime::SampleRootMotionJob{db.get(), 0, 0.0, n * clip.frame_time, l, g, &job}
                       .Run()
                       .ok()));
      EXPECT_EQ(job.forward, m.forward);
      EXPECT_EQ(job.left, m.left);
      EXPECT_EQ(job.turn, m.turn);
    }
    const Eigen::Vector3f d = position - f0.position;
    EXPECT_NEAR(m.forward, d.dot(f0.forward), 1e-3f);
    EXPECT_NEAR(m.left, d.dot(f0.left), 1e-3f);
    // Wrapped into (-pi, pi]: 180 degrees at frame 60.
    const double wrapped = std::remainder(angle, 2 * std::numbers::pi);
    EXPECT_NEAR(std::fabs(m.turn), std::fabs(wrapped), 1e-5);
    if (std::fabs(wrapped) < 3.1) {
      EXPECT_NEAR(m.turn, wrapped, 1e-5);
    }
    // Back again: the same step undone.
    const RootMotion back = runtime::RootMotionBetween(fn, f0);
    const CharacterFrame there = fn;
    EXPECT_NEAR(back.forward, (f0.position - there.position).dot(there.forward), 1e-3f);
    if (std::fabs(wrapped) < 3.1) {
      EXPECT_NEAR(back.turn, -wrapped, 1e-5);
    }
  }
  // Between two frames, the blend between them: half the step.
  const RootMotion half = runtime::RootMotionBetween(Sample(*db, 0, 10 * clip.frame_time).frame,
                                                     Sample(*db, 0, 10.5 * clip.frame_time).frame);
  EXPECT_NEAR(half.turn, 1.5 * kDegrees, 1e-5);
}

// Put in place, a pose stands at the origin facing the reference forward, whichever way the
// world is up; a Z-up library's root motion is its Y-up twin's.
TEST(RootMotion, InPlaceAndAlongAnyUpAxis) {
  const std::string folder = Temp("root_motion_zup");
  WriteTurnedAssets(folder, 'X', "90");
  const auto y = BakeAndOpen({testing::Assets("bvh")}, Temp("root_motion_y.mocapdb"));
  const auto z = BakeAndOpen({folder}, Temp("root_motion_z.mocapdb"));
  ASSERT_TRUE(y && z);
  const int wy = y->FindClip("walk_001"), wz = z->FindClip("walk_001");
  ASSERT_GE(wy, 0);
  ASSERT_GE(wz, 0);
  const double duration = (y->clips()[wy].frame_count - 1) * y->clips()[wy].frame_time;
  for (const auto& [db, walk] :
       {std::pair{y.get(), uint32_t(wy)}, std::pair{z.get(), uint32_t(wz)}}) {
    const uint32_t skeleton = db->clips()[walk].skeleton;
    const runtime::Skeleton& sk = db->skeletons()[skeleton];
    const runtime::FeatureJoints& joints = db->feature_joints()[skeleton];
    const CharacterFrame reference = runtime::ReferenceFrame(joints.up);
    EXPECT_LT((reference.forward - reference.left.cross(reference.up)).norm(), 1e-6f);
    for (const double t : {0.0, 0.37, 1.0, duration}) {
      SCOPED_TRACE(t);
      Sampled s = Sample(*db, walk, t);
      EXPECT_NEAR(s.frame.position.dot(s.frame.up), 0.0f, 1e-4f);  // on the ground
      const float height = PelvisHeight(sk, joints, s.locals);
      EXPECT_GT(height, 0.5f * joints.leg_length);
      runtime::MovePose(sk, s.frame, reference, s.locals);
      ExpectSameFrame(FrameOf(sk, joints, s.locals), reference, 1e-3f);
      EXPECT_NEAR(PelvisHeight(sk, joints, s.locals), height, 1e-3f);  // moved over the ground
    }
  }
  EXPECT_EQ(z->feature_joints()[z->clips()[wz].skeleton].up, runtime::UpAxis::kPosZ);
  // The walk goes somewhere, and its twin goes the same way in its own world.
  const RootMotion my =
      runtime::RootMotionBetween(Sample(*y, wy, 0).frame, Sample(*y, wy, duration).frame);
  const RootMotion mz =
      runtime::RootMotionBetween(Sample(*z, wz, 0).frame, Sample(*z, wz, duration).frame);
  EXPECT_GT(std::hypot(my.forward, my.left), 10.0f);
  EXPECT_NEAR(mz.forward, my.forward, 1e-3f);
  EXPECT_NEAR(mz.left, my.left, 1e-3f);
  EXPECT_NEAR(mz.turn, my.turn, 1e-5f);
}

// A transition lines the next clip up with the character: the pose of the clip it goes to, moved
// from its own frame onto the frame of the pose it leaves, stands where that one stood.
TEST(RootMotion, ATransitionContinuesWhereTheCharacterStands) {
  const auto db = BakeAndOpen({testing::Assets("bvh")}, Temp("root_motion_assets.mocapdb"));
  ASSERT_TRUE(db);
  const int walk = db->FindClip("walk_001"), turn = db->FindClip("turn_002");
  ASSERT_GE(walk, 0);
  ASSERT_GE(turn, 0);
  const Sampled leaving = Sample(*db, walk, 1.5);
  Sampled arriving = Sample(*db, turn, 0.4);
  const runtime::Skeleton& sk = db->skeletons()[db->clips()[turn].skeleton];
  const runtime::FeatureJoints& joints = db->feature_joints()[db->clips()[turn].skeleton];
  ASSERT_GT((leaving.frame.position - arriving.frame.position).norm(), 1.0f);
  runtime::MovePose(sk, arriving.frame, leaving.frame, arriving.locals);
  ExpectSameFrame(FrameOf(sk, joints, arriving.locals), leaving.frame, 1e-3f);
}

TEST(RootMotion, ErrorsNameWhatIsWrong) {
  const auto db = BakeAndOpen({testing::Assets("bvh"), testing::TestData("no_hands.bvh")},
                              Temp("root_motion_errors.mocapdb"));
  ASSERT_TRUE(db);
  const int prop = db->FindClip("no_hands");
  ASSERT_GE(prop, 0);
  {
    const size_t n = size_t(db->skeletons()[db->clips()[prop].skeleton].joint_count());
    std::vector<JointTransform> l(n);
    std::vector<Eigen::Affine3f> g(n);
    CharacterFrame f;
    const runtime::Status s =
        runtime::SampleCharacterFrameJob{db.get(), uint32_t(prop), 0.0, l, g, &f}.Run();
    EXPECT_FALSE(s.ok());
    EXPECT_NE(s.message().find("has no feature joints"), std::string::npos) << s.message();
  }
  std::vector<JointTransform> locals(4);
  std::vector<Eigen::Affine3f> globals(4);
  CharacterFrame f;
  runtime::Status s = runtime::SampleCharacterFrameJob{db.get(), 0, 0.0, locals, globals, &f}.Run();
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("joints"), std::string::npos) << s.message();
  s = runtime::SampleCharacterFrameJob{db.get(), 9999, 0.0, locals, globals, &f}.Run();
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("no clip 9999"), std::string::npos) << s.message();
  s = runtime::SampleCharacterFrameJob{db.get(), 0, 0.0, locals, globals, nullptr}.Run();
  EXPECT_FALSE(s.ok());
  s = runtime::SampleRootMotionJob{db.get(), 0, 0.0, 1.0, locals, globals, nullptr}.Run();
  EXPECT_FALSE(s.ok());
  RootMotion m;
  s = runtime::SampleRootMotionJob{db.get(), 9999, 0.0, 1.0, locals, globals, &m}.Run();
  EXPECT_NE(s.message().find("no clip 9999"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace mocapdb::baker
