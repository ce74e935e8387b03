#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "mocapdb/runtime/kinematics.h"
#include "mocapdb/runtime/sampling.h"

namespace mocapdb::runtime {
namespace {

using Eigen::Vector3f;

// Reference rotation matrices written out by hand (not Eigen's AngleAxis), degrees.
Eigen::Matrix3d RotX(double d) {
  const double c = std::cos(d * std::numbers::pi / 180), s = std::sin(d * std::numbers::pi / 180);
  Eigen::Matrix3d m;
  m << 1, 0, 0, 0, c, -s, 0, s, c;
  return m;
}
Eigen::Matrix3d RotY(double d) {
  const double c = std::cos(d * std::numbers::pi / 180), s = std::sin(d * std::numbers::pi / 180);
  Eigen::Matrix3d m;
  m << c, 0, s, 0, 1, 0, -s, 0, c;
  return m;
}
Eigen::Matrix3d RotZ(double d) {
  const double c = std::cos(d * std::numbers::pi / 180), s = std::sin(d * std::numbers::pi / 180);
  Eigen::Matrix3d m;
  m << c, -s, 0, s, c, 0, 0, 0, 1;
  return m;
}
Eigen::Matrix3d RotAxis(ChannelType t, double d) {
  return t == ChannelType::kRotationX ? RotX(d) : t == ChannelType::kRotationY ? RotY(d) : RotZ(d);
}

// Root with translation + three Euler channels in `order`, one child at `offset`, an end site.
Skeleton TwoJointSkeleton(std::array<ChannelType, 3> order, Vector3f offset) {
  Skeleton sk;
  std::vector<ChannelType> root = {ChannelType::kTranslationX, ChannelType::kTranslationY,
                                   ChannelType::kTranslationZ};
  root.insert(root.end(), order.begin(), order.end());
  sk.AddJoint("root", -1, Vector3f::Zero(), root);
  sk.AddJoint("child", 0, offset, order);
  sk.AddJoint("child_End", 1, Vector3f(0, 1, 0), {}, kJointEndSite);
  return sk;
}

std::vector<Eigen::Affine3f> Globals(const Skeleton& sk, const std::vector<float>& values) {
  std::vector<Eigen::Affine3f> out(values.size() / sk.channel_count() * sk.joint_count());
  const GlobalTransformsJob job{&sk, values, out};
  EXPECT_TRUE(job.Run().ok());
  return out;
}

TEST(Kinematics, ZXYNinetyDegreesByHand) {
  // R = Rz(90) Rx(90) Ry(90): Ry takes +x to -z, Rx takes -z to +y, Rz takes +y to -x.
  const Skeleton sk =
      TwoJointSkeleton({ChannelType::kRotationZ, ChannelType::kRotationX, ChannelType::kRotationY},
                       Vector3f(2, 0, 0));
  const std::vector<float> frame = {10, 20, 30, 90, 90, 90, 0, 0, 0};
  const auto g = Globals(sk, frame);
  EXPECT_TRUE(g[0].translation().isApprox(Vector3f(10, 20, 30)));
  EXPECT_LT((g[1].translation() - Vector3f(8, 20, 30)).norm(), 1e-5f);
}

TEST(Kinematics, XYZNinetyDegreesByHand) {
  // R = Rx(90) Ry(90) Rz(90): Rz takes +x to +y, Ry keeps +y, Rx takes +y to +z.
  const Skeleton sk =
      TwoJointSkeleton({ChannelType::kRotationX, ChannelType::kRotationY, ChannelType::kRotationZ},
                       Vector3f(2, 0, 0));
  const std::vector<float> frame = {0, 0, 0, 90, 90, 90, 0, 0, 0};
  const auto g = Globals(sk, frame);
  EXPECT_LT((g[1].translation() - Vector3f(0, 0, 2)).norm(), 1e-5f);
}

TEST(Kinematics, EveryEulerOrderMatchesMatrixProduct) {
  const ChannelType X = ChannelType::kRotationX, Y = ChannelType::kRotationY,
                    Z = ChannelType::kRotationZ;
  const std::array<std::array<ChannelType, 3>, 6> orders = {
      {{X, Y, Z}, {X, Z, Y}, {Y, X, Z}, {Y, Z, X}, {Z, X, Y}, {Z, Y, X}}};
  for (const auto& order : orders) {
    const Vector3f offset(1.5f, -0.5f, 2.0f);
    const Skeleton sk = TwoJointSkeleton(order, offset);
    const double a[3] = {37, -58, 121}, b[3] = {-12, 75, 33};
    std::vector<float> frame = {1, 2, 3};
    for (double v : a) frame.push_back(static_cast<float>(v));
    for (double v : b) frame.push_back(static_cast<float>(v));
    const auto g = Globals(sk, frame);
    Eigen::Matrix3d ra = Eigen::Matrix3d::Identity(), rb = Eigen::Matrix3d::Identity();
    for (int k = 0; k < 3; ++k) {
      ra = ra * RotAxis(order[k], a[k]);
      rb = rb * RotAxis(order[k], b[k]);
    }
    const Eigen::Vector3d child = Eigen::Vector3d(1, 2, 3) + ra * offset.cast<double>();
    const Eigen::Vector3d tip = child + ra * rb * Eigen::Vector3d(0, 1, 0);
    EXPECT_LT((g[1].translation().cast<double>() - child).norm(), 1e-5);
    EXPECT_LT((g[2].translation().cast<double>() - tip).norm(), 1e-5);
    EXPECT_LT((g[2].linear().cast<double>() - ra * rb).norm(), 1e-5);
  }
}

TEST(Kinematics, TranslationChannelsReplaceOffsetComponents) {
  Skeleton sk;
  sk.AddJoint("root", -1, Vector3f::Zero(), {});
  const ChannelType only_y[] = {ChannelType::kTranslationY};
  sk.AddJoint("child", 0, Vector3f(4, 5, 6), only_y);
  const std::vector<float> frame = {-1};
  const auto g = Globals(sk, frame);
  EXPECT_TRUE(g[1].translation().isApprox(Vector3f(4, -1, 6)));
}

TEST(Kinematics, QuaternionAndScaleChannels) {
  Skeleton sk;
  const ChannelType trs[] = {ChannelType::kQuaternionX, ChannelType::kQuaternionY,
                             ChannelType::kQuaternionZ, ChannelType::kQuaternionW,
                             ChannelType::kScaleX,      ChannelType::kScaleY,
                             ChannelType::kScaleZ};
  sk.AddJoint("root", -1, Vector3f(0, 0, 1), trs);
  sk.AddJoint("child", 0, Vector3f(1, 0, 0), {});
  // 90 degrees about +z as (x, y, z, w), given unnormalized (x2) to test normalization,
  // then scale 3 along x.
  const float h = std::sqrt(0.5f);
  const std::vector<float> frame = {0, 0, 2 * h, 2 * h, 3, 1, 1};
  const auto g = Globals(sk, frame);
  // child offset (1,0,0) scaled to (3,0,0), rotated to (0,3,0), plus root (0,0,1).
  EXPECT_LT((g[1].translation() - Vector3f(0, 3, 1)).norm(), 1e-5f);
}

TEST(Kinematics, RestRotationUsedWithoutRotationChannels) {
  Skeleton sk;
  sk.AddJoint("root", -1, Vector3f::Zero(), {});
  sk.rest_rotations[0] =
      Eigen::Quaternionf(Eigen::AngleAxisf(float(std::numbers::pi), Vector3f::UnitY()));
  sk.AddJoint("child", 0, Vector3f(1, 0, 0), {});
  const JointTransform local = LocalTransform(sk, 0, {});
  EXPECT_TRUE(local.rotation.isApprox(sk.rest_rotations[0]));
  std::vector<Eigen::Affine3f> out(2);
  // A skeleton with no channels has no frames to read: nothing is written.
  EXPECT_TRUE((GlobalTransformsJob{&sk, {}, out}).Run().ok());
}

TEST(Kinematics, FrameRangeIsFrameMajorAndMatchesSingleFrames) {
  const Skeleton sk =
      TwoJointSkeleton({ChannelType::kRotationZ, ChannelType::kRotationX, ChannelType::kRotationY},
                       Vector3f(0, 1, 0));
  std::vector<float> values;
  for (int f = 0; f < 3; ++f) {
    for (int c = 0; c < sk.channel_count(); ++c) values.push_back(float(10 * f + 3 * c));
  }
  const auto all = Globals(sk, values);
  ASSERT_EQ(all.size(), 3u * sk.joint_count());
  for (int f = 0; f < 3; ++f) {
    const std::vector<float> one(values.begin() + f * sk.channel_count(),
                                 values.begin() + (f + 1) * sk.channel_count());
    const auto single = Globals(sk, one);
    for (int j = 0; j < sk.joint_count(); ++j) {
      EXPECT_TRUE(all[f * sk.joint_count() + j].matrix().isApprox(single[j].matrix())) << f << j;
    }
  }
  std::vector<JointTransform> locals(3 * sk.joint_count());
  ASSERT_TRUE((LocalTransformsJob{&sk, values, locals}).Run().ok());
  EXPECT_EQ(locals[sk.joint_count()].translation, Vector3f(10, 13, 16));
}

TEST(Kinematics, JobsRejectWrongSizes) {
  const Skeleton sk =
      TwoJointSkeleton({ChannelType::kRotationZ, ChannelType::kRotationX, ChannelType::kRotationY},
                       Vector3f(0, 1, 0));
  std::vector<float> values(sk.channel_count() * 2);
  std::vector<Eigen::Affine3f> small(sk.joint_count() * 2 - 1);
  EXPECT_FALSE((GlobalTransformsJob{&sk, values, small}).Run().ok());
  std::vector<Eigen::Affine3f> enough(sk.joint_count() * 2);
  values.pop_back();
  EXPECT_FALSE((GlobalTransformsJob{&sk, values, enough}).Run().ok());
  EXPECT_FALSE((GlobalTransformsJob{nullptr, values, enough}).Run().ok());
}

TEST(Kinematics, LocalToModelMatchesGlobalTransforms) {
  const Skeleton sk =
      TwoJointSkeleton({ChannelType::kRotationY, ChannelType::kRotationX, ChannelType::kRotationZ},
                       Vector3f(0.5f, 2, -1));
  const std::vector<float> values = {1, 2, 3, 30, -45, 60, 10, 20, -80};
  const auto globals = Globals(sk, values);
  std::vector<JointTransform> locals(sk.joint_count());
  ASSERT_TRUE((LocalTransformsJob{&sk, values, locals}).Run().ok());
  std::vector<Eigen::Affine3f> models(sk.joint_count());
  ASSERT_TRUE((LocalToModelJob{&sk, locals, models}).Run().ok());
  for (int j = 0; j < sk.joint_count(); ++j) {
    EXPECT_TRUE(models[j].matrix().isApprox(globals[j].matrix(), 1e-6f)) << j;
  }
  std::vector<Eigen::Affine3f> small(sk.joint_count() - 1);
  EXPECT_FALSE((LocalToModelJob{&sk, locals, small}).Run().ok());
}

// In-memory sampling: frames at their times, blends between them, clamps outside the clip.
TEST(Kinematics, SampleValuesBlendsNeighbourFrames) {
  const Skeleton sk =
      TwoJointSkeleton({ChannelType::kRotationZ, ChannelType::kRotationX, ChannelType::kRotationY},
                       Vector3f(0, 1, 0));
  const std::vector<float> values = {0, 0, 0, 0, 0, 0, 0,  0, 0,  // frame 0
                                     2, 4, 6, 0, 0, 0, 0,  0, 0,  // frame 1
                                     4, 0, 0, 0, 0, 0, 90, 0, 0};
  std::vector<JointTransform> pose(sk.joint_count());
  const auto sample = [&](double time) {
    const Status s = SampleValuesJob{&sk, values, 0.5, time, pose}.Run();
    EXPECT_TRUE(s.ok()) << s.message();
  };
  sample(0.5);  // frame 1 exactly
  EXPECT_EQ(pose[0].translation, Vector3f(2, 4, 6));
  sample(0.75);  // halfway to frame 2: translation averaged, the child's Z turn halved
  EXPECT_TRUE(pose[0].translation.isApprox(Vector3f(3, 2, 3)));
  EXPECT_NEAR(pose[1].rotation.angularDistance(Eigen::Quaternionf::Identity()),
              std::numbers::pi / 4, 1e-5);
  sample(100.0);  // clamped to the last frame
  EXPECT_EQ(pose[0].translation, Vector3f(4, 0, 0));
  sample(-1.0);
  EXPECT_EQ(pose[0].translation, Vector3f(0, 0, 0));
  EXPECT_FALSE(
      (SampleValuesJob{&sk, std::span<const float>(values).first(10), 0.5, 0, pose}).Run().ok());
  EXPECT_FALSE((SampleValuesJob{&sk, values, 0.5, std::nan(""), pose}).Run().ok());
}

}  // namespace
}  // namespace mocapdb::runtime
