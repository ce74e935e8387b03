// Root motion through the C interface (API 0.8): the steps a character takes, added up tick by
// tick, come to the whole clip's; an in-place pose stands at the origin facing forward; the
// matcher's best few continuations, which a game chooses among by where they go.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "mocapdb/mocapdb.h"
#include "mocapdb/runtime/database.h"
#include "mocapdb/runtime/root_motion.h"
#include "plugin_test_support.h"

namespace {

namespace rt = mocapdb::runtime;
using mocapdb::plugin_testing::Plugin;

std::vector<rt::JointTransform> ToRuntime(const std::vector<mocapdb_transform>& pose) {
  std::vector<rt::JointTransform> out(pose.size());
  for (size_t j = 0; j < pose.size(); ++j) {
    const mocapdb_transform& t = pose[j];
    out[j].translation = Eigen::Vector3f(t.translation[0], t.translation[1], t.translation[2]);
    out[j].rotation =
        Eigen::Quaternionf(t.rotation[3], t.rotation[0], t.rotation[1], t.rotation[2]);
  }
  return out;
}

class PluginRootMotion : public Plugin {
 protected:
  void SetUp() override {
    Plugin::SetUp();
    ASSERT_EQ(mocapdb_find_clip(db_, "walk_001", &walk_), MOCAPDB_OK);
    ASSERT_EQ(mocapdb_get_clip_info(db_, walk_, &walk_info_), MOCAPDB_OK);
    ASSERT_TRUE(rt::Database::Open(path_, {}, &runtime_).ok());
  }
  mocapdb_root_motion Step(double from, double to) {
    mocapdb_root_motion m{};
    EXPECT_EQ(mocapdb_sample_root_motion(db_, walk_, from, to, &m), MOCAPDB_OK)
        << mocapdb_last_error();
    return m;
  }
  uint32_t walk_ = 0;
  mocapdb_clip_info walk_info_{};
  std::unique_ptr<rt::Database> runtime_;
};

TEST_F(PluginRootMotion, StepsAddUpToTheWholeClip) {
  const double duration = walk_info_.duration;
  const mocapdb_root_motion whole = Step(0, duration);
  // The runtime's answer, bit for bit.
  const size_t n = size_t(runtime_->skeletons()[walk_info_.skeleton].joint_count());
  std::vector<rt::JointTransform> locals(n);
  std::vector<Eigen::Affine3f> globals(n);
  rt::CharacterFrame a, b;
  ASSERT_TRUE(
      (rt::SampleCharacterFrameJob{runtime_.get(), walk_, 0, locals, globals, &a}.Run().ok()));
  ASSERT_TRUE((rt::SampleCharacterFrameJob{runtime_.get(), walk_, duration, locals, globals, &b}
                   .Run()
                   .ok()));
  const rt::RootMotion expected = rt::RootMotionBetween(a, b);
  EXPECT_EQ(whole.forward, expected.forward);
  EXPECT_EQ(whole.left, expected.left);
  EXPECT_EQ(whole.turn, expected.turn);
  EXPECT_GT(std::hypot(whole.forward, whole.left), 10.0f);  // the walk goes somewhere

  // A character moved by each tick's step, in the heading it has reached, arrives where the
  // whole clip takes it, facing the same way.
  double forward = 0, left = 0, heading = 0;
  const double dt = 1.0 / 60;
  for (double t = 0; t < duration; t += dt) {
    const mocapdb_root_motion s = Step(t, std::min(t + dt, duration));
    forward += std::cos(heading) * s.forward - std::sin(heading) * s.left;
    left += std::sin(heading) * s.forward + std::cos(heading) * s.left;
    heading += s.turn;
  }
  EXPECT_NEAR(forward, whole.forward, 1e-2);
  EXPECT_NEAR(left, whole.left, 1e-2);
  EXPECT_NEAR(std::remainder(heading - whole.turn, 2 * M_PI), 0.0, 1e-4);
  // Backwards: the step undone; a zero step is none.
  const mocapdb_root_motion back = Step(duration, 0);
  EXPECT_NEAR(back.turn, -whole.turn, 1e-6);
  const mocapdb_root_motion none = Step(0.7, 0.7);
  EXPECT_EQ(none.forward, 0.0f);
  EXPECT_EQ(none.left, 0.0f);
  EXPECT_EQ(none.turn, 0.0f);
}

TEST_F(PluginRootMotion, InPlacePoseStandsAtTheOriginFacingForward) {
  const uint32_t joints = uint32_t(runtime_->skeletons()[walk_info_.skeleton].joint_count());
  const rt::Skeleton& sk = runtime_->skeletons()[walk_info_.skeleton];
  const rt::FeatureJoints& fj = runtime_->feature_joints()[walk_info_.skeleton];
  const rt::CharacterFrame reference = rt::ReferenceFrame(fj.up);
  for (const double t : {0.0, 1.3, double(walk_info_.duration)}) {
    SCOPED_TRACE(t);
    std::vector<mocapdb_transform> placed(joints), plain(joints);
    ASSERT_EQ(mocapdb_sample_clip_in_place(db_, walk_, t, placed.data(), joints), MOCAPDB_OK)
        << mocapdb_last_error();
    ASSERT_EQ(mocapdb_sample_clip(db_, walk_, t, plain.data(), joints), MOCAPDB_OK);
    for (uint32_t j = 0; j < joints; ++j) {
      if (sk.parents[j] < 0) continue;  // only the roots move
      for (int k = 0; k < 3; ++k) EXPECT_EQ(placed[j].translation[k], plain[j].translation[k]);
      for (int k = 0; k < 4; ++k) EXPECT_EQ(placed[j].rotation[k], plain[j].rotation[k]);
    }
    const std::vector<rt::JointTransform> locals = ToRuntime(placed);
    std::vector<Eigen::Affine3f> globals(joints);
    ASSERT_TRUE((rt::LocalToModelJob{&sk, locals, globals}.Run().ok()));
    const rt::CharacterFrame f = rt::PoseCharacterFrame(globals, fj);
    EXPECT_LT(f.position.norm(), 1e-3f);
    EXPECT_LT((f.left - reference.left).norm(), 1e-5f);
    EXPECT_LT((f.forward - reference.forward).norm(), 1e-5f);
  }
}

TEST_F(PluginRootMotion, BadArgumentsAreErrors) {
  mocapdb_root_motion m{};
  EXPECT_EQ(mocapdb_sample_root_motion(nullptr, walk_, 0, 1, &m), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_sample_root_motion(db_, walk_, 0, 1, nullptr), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_sample_root_motion(db_, 999, 0, 1, &m), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_sample_root_motion(db_, walk_, NAN, 1, &m), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_sample_root_motion(db_, walk_, 0, INFINITY, &m),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  std::vector<mocapdb_transform> pose(64);
  const uint32_t joints = uint32_t(runtime_->skeletons()[walk_info_.skeleton].joint_count());
  EXPECT_EQ(mocapdb_sample_clip_in_place(db_, walk_, 0, pose.data(), joints - 1),
            MOCAPDB_ERROR_BUFFER_TOO_SMALL);
  EXPECT_NE(std::string(mocapdb_last_error()).find("sample_clip_in_place"), std::string::npos);
  EXPECT_EQ(mocapdb_sample_clip_in_place(db_, walk_, NAN, pose.data(), joints),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_sample_clip_in_place(db_, 999, 0, pose.data(), joints),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_sample_clip_in_place(nullptr, walk_, 0, pose.data(), joints),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_sample_clip_in_place(db_, walk_, 0, nullptr, joints),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
}

}  // namespace
