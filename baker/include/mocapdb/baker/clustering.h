#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "mocapdb/runtime/motion_index.h"

namespace mocapdb::baker {

// What clustering needs of a clip: its feature covariance and how many frames it came from.
struct ClusterInput {
  runtime::FeatureMatrix covariance;  // kFeatureDims x kFeatureDims (runtime::FeatureCovariance)
  uint32_t frames = 0;
};

struct ClusterOptions {
  double join_threshold = 0.75;  // ClstThr: a clip joins a group whose centre scores this much
  double acc_threshold = runtime::kAccThreshold;
  int max_iterations = 20;
};

// A group and its centre point index: the motion index of the members' pooled covariance (their
// covariances averaged with frame counts as weights), so a centre is an index like any clip's.
struct ClusterGroup {
  runtime::MotionIndex center;
  runtime::FeatureMatrix pooled_covariance;
  std::vector<uint32_t> members;  // ascending clip numbers
};

struct Clustering {
  std::vector<ClusterGroup> groups;
  std::vector<uint32_t> group_of;  // per clip
  int iterations = 0;
  bool converged = false;
};

// Adaptive k-means with EigenDis (paper section 3): clips are taken in order; each joins the group
// whose centre scores highest by EigenDis(clip, centre) if that score reaches the threshold, and
// otherwise starts a new group. Then centres are recomputed, empty groups dropped, and the pass
// repeats until no clip changes group (or max_iterations). Deterministic: the same inputs in the
// same order give the same groups.
Clustering ClusterClips(std::span<const ClusterInput> clips, const ClusterOptions& options = {});

}  // namespace mocapdb::baker
