#include <gtest/gtest.h>

#include <random>

#include "mocapdb/baker/clustering.h"

namespace mocapdb::baker {
namespace {

using runtime::kFeatureDims;

// A clip whose motion lies mostly along two feature axes, with a little isotropic noise.
ClusterInput ClipAlong(int axis_a, int axis_b, std::mt19937& rng, uint32_t frames = 100) {
  std::normal_distribution<double> noise(0.0, 0.05);
  Eigen::MatrixXd basis = Eigen::MatrixXd::Zero(kFeatureDims, 2);
  basis(axis_a, 0) = 1;
  basis(axis_b, 1) = 1;
  for (int i = 0; i < basis.size(); ++i) basis.data()[i] += noise(rng);
  Eigen::MatrixXd cov = basis * Eigen::Vector2d(9, 4).asDiagonal() * basis.transpose();
  cov += 0.01 * Eigen::MatrixXd::Identity(kFeatureDims, kFeatureDims);
  return {cov, frames};
}

TEST(Clustering, ConstructedFamiliesFormTheirGroups) {
  std::mt19937 rng(4);
  std::vector<ClusterInput> clips;
  std::vector<int> family;
  for (int i = 0; i < 15; ++i) {  // interleaved: order must not decide membership
    const int f = i % 3;
    clips.push_back(f == 0   ? ClipAlong(0, 1, rng)
                    : f == 1 ? ClipAlong(6, 7, rng)
                             : ClipAlong(12, 13, rng));
    family.push_back(f);
  }
  const Clustering c = ClusterClips(clips);
  EXPECT_TRUE(c.converged);
  ASSERT_EQ(c.groups.size(), 3u);
  for (size_t i = 0; i < clips.size(); ++i) {
    for (size_t j = 0; j < clips.size(); ++j) {
      EXPECT_EQ(c.group_of[i] == c.group_of[j], family[i] == family[j]) << i << " " << j;
    }
  }
  for (const ClusterGroup& g : c.groups) {
    EXPECT_EQ(g.members.size(), 5u);
    EXPECT_TRUE(std::is_sorted(g.members.begin(), g.members.end()));
    // The centre is an index like any clip's, and each member scores high against it.
    ASSERT_GE(g.center.length(), 1);
    for (uint32_t m : g.members) {
      EXPECT_GE(
          runtime::EigenDis(runtime::MotionIndexFromCovariance(clips[m].covariance), g.center),
          0.75);
    }
  }
}

TEST(Clustering, ThresholdControlsTheNumberOfGroups) {
  std::mt19937 rng(8);
  std::vector<ClusterInput> clips;
  for (int i = 0; i < 12; ++i) clips.push_back(ClipAlong(i % 4, (i % 4) + 4, rng));
  ClusterOptions loose, strict;
  loose.join_threshold = 0.0;    // everything joins the first group
  strict.join_threshold = 1.01;  // nothing ever joins: one group per clip
  EXPECT_EQ(ClusterClips(clips, loose).groups.size(), 1u);
  EXPECT_EQ(ClusterClips(clips, strict).groups.size(), clips.size());
  EXPECT_EQ(ClusterClips(clips).groups.size(), 4u);
}

TEST(Clustering, DeterministicAndEdgeCases) {
  std::mt19937 rng(1);
  std::vector<ClusterInput> clips;
  for (int i = 0; i < 9; ++i) clips.push_back(ClipAlong(i % 3, 14 - i % 3, rng));
  const Clustering a = ClusterClips(clips), b = ClusterClips(clips);
  EXPECT_EQ(a.group_of, b.group_of);
  ASSERT_EQ(a.groups.size(), b.groups.size());
  for (size_t g = 0; g < a.groups.size(); ++g) {
    EXPECT_EQ(a.groups[g].center.eigenvalues, b.groups[g].center.eigenvalues);
  }
  EXPECT_TRUE(ClusterClips({}).groups.empty());
  const Clustering one = ClusterClips(std::span(clips).first(1));
  ASSERT_EQ(one.groups.size(), 1u);
  EXPECT_EQ(one.group_of, (std::vector<uint32_t>{0}));
  std::vector<ClusterInput> same(4, clips[0]);
  EXPECT_EQ(ClusterClips(same).groups.size(), 1u);
}

}  // namespace
}  // namespace mocapdb::baker
