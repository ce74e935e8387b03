#include <gtest/gtest.h>

#include "mocapdb/runtime/clip.h"

namespace mocapdb::runtime {
namespace {

constexpr ChannelType kZXY[] = {ChannelType::kRotationZ, ChannelType::kRotationX,
                                ChannelType::kRotationY};

TEST(Skeleton, AddJointBuildsChannelRanges) {
  Skeleton sk;
  const ChannelType root[] = {ChannelType::kTranslationX, ChannelType::kTranslationY,
                              ChannelType::kTranslationZ, ChannelType::kRotationZ};
  EXPECT_EQ(sk.AddJoint("root", -1, Eigen::Vector3f::Zero(), root), 0);
  EXPECT_EQ(sk.AddJoint("a", 0, Eigen::Vector3f(1, 0, 0), kZXY), 1);
  EXPECT_EQ(sk.AddJoint("a_End", 1, Eigen::Vector3f(1, 0, 0), {}, kJointEndSite), 2);
  EXPECT_EQ(sk.AddJoint("b", 0, Eigen::Vector3f(0, 1, 0), kZXY), 3);
  ASSERT_TRUE(sk.Validate().ok()) << sk.Validate().message();
  EXPECT_EQ(sk.channel_count(), 10);
  EXPECT_EQ(sk.joint_count_excluding_end_sites(), 3);
  EXPECT_EQ(sk.joint_channels(1).size(), 3u);
  EXPECT_TRUE(sk.joint_channels(2).empty());
  const int owners[] = {0, 0, 0, 0, 1, 1, 1, 3, 3, 3};
  for (int c = 0; c < 10; ++c) EXPECT_EQ(sk.channel_joint(c), owners[c]) << c;
  EXPECT_EQ(sk.FindJoint("b"), 3);
  EXPECT_EQ(sk.FindJoint("missing"), -1);
}

TEST(Skeleton, ValidateRejectsChildBeforeParent) {
  Skeleton sk;
  sk.AddJoint("root", -1, Eigen::Vector3f::Zero(), kZXY);
  sk.AddJoint("child", 0, Eigen::Vector3f::Zero(), kZXY);
  sk.parents[0] = 1;
  EXPECT_NE(sk.Validate().message().find("earlier joint"), std::string::npos);
}

TEST(Skeleton, ValidateRejectsRepeatedAndMixedChannels) {
  Skeleton repeated;
  const ChannelType twice[] = {ChannelType::kRotationX, ChannelType::kRotationX};
  repeated.AddJoint("j", -1, Eigen::Vector3f::Zero(), twice);
  EXPECT_NE(repeated.Validate().message().find("repeated"), std::string::npos);

  Skeleton mixed;
  const ChannelType both[] = {ChannelType::kRotationX, ChannelType::kQuaternionX,
                              ChannelType::kQuaternionY, ChannelType::kQuaternionZ,
                              ChannelType::kQuaternionW};
  mixed.AddJoint("j", -1, Eigen::Vector3f::Zero(), both);
  EXPECT_NE(mixed.Validate().message().find("both Euler and quaternion"), std::string::npos);

  Skeleton partial;
  const ChannelType half[] = {ChannelType::kQuaternionX, ChannelType::kQuaternionW};
  partial.AddJoint("j", -1, Eigen::Vector3f::Zero(), half);
  EXPECT_NE(partial.Validate().message().find("all four"), std::string::npos);
}

TEST(Clip, ValidateChecksValueCountAndFrameTime) {
  Clip clip;
  clip.name = "c";
  clip.skeleton.AddJoint("j", -1, Eigen::Vector3f::Zero(), kZXY);
  clip.frame_count = 2;
  clip.values.assign(6, 0.0f);
  EXPECT_TRUE(clip.Validate().ok());
  EXPECT_EQ(clip.frame(1).size(), 3u);
  EXPECT_DOUBLE_EQ(clip.duration(), clip.frame_time);
  clip.values.pop_back();
  EXPECT_FALSE(clip.Validate().ok());
  clip.values.push_back(0);
  clip.frame_time = 0;
  EXPECT_FALSE(clip.Validate().ok());
}

TEST(Clip, LabelsSetAndFind) {
  Clip clip;
  clip.SetLabel("content", "walk");
  clip.SetLabel("style", "happy");
  clip.SetLabel("content", "run");
  ASSERT_NE(clip.FindLabel("content"), nullptr);
  EXPECT_EQ(*clip.FindLabel("content"), "run");
  EXPECT_EQ(clip.labels.size(), 2u);
  EXPECT_EQ(clip.FindLabel("take"), nullptr);
}

}  // namespace
}  // namespace mocapdb::runtime
