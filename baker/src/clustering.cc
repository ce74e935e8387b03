#include "mocapdb/baker/clustering.h"

namespace mocapdb::baker {
namespace {

void UpdateCenters(std::span<const ClusterInput> clips, double acc_threshold,
                   std::vector<ClusterGroup>* groups) {
  for (ClusterGroup& g : *groups) {
    runtime::FeatureMatrix pooled = runtime::FeatureMatrix::Zero();
    double weight = 0;
    for (uint32_t m : g.members) {
      const double w = std::max<double>(clips[m].frames, 1.0);
      pooled += w * clips[m].covariance;
      weight += w;
    }
    g.pooled_covariance = pooled / weight;
    g.center = runtime::MotionIndexFromCovariance(g.pooled_covariance, acc_threshold);
  }
}

}  // namespace

Clustering ClusterClips(std::span<const ClusterInput> clips, const ClusterOptions& options) {
  Clustering result;
  const uint32_t n = static_cast<uint32_t>(clips.size());
  std::vector<runtime::MotionIndex> indexes(n);
  for (uint32_t i = 0; i < n; ++i) {
    indexes[i] = runtime::MotionIndexFromCovariance(clips[i].covariance, options.acc_threshold);
  }
  result.group_of.assign(n, UINT32_MAX);
  std::vector<ClusterGroup> groups;
  for (int iteration = 1; iteration <= std::max(options.max_iterations, 1); ++iteration) {
    // Assignment against the centres of the previous pass; new groups start at a clip itself.
    std::vector<ClusterGroup> next(groups.size());
    for (size_t g = 0; g < groups.size(); ++g) next[g].center = groups[g].center;
    bool changed = false;
    std::vector<uint32_t> group_of(n);
    for (uint32_t i = 0; i < n; ++i) {
      int best = -1;
      double best_score = -1;
      for (size_t g = 0; g < next.size(); ++g) {
        const double score = runtime::EigenDis(indexes[i], next[g].center);
        if (score > best_score) best_score = score, best = static_cast<int>(g);
      }
      if (best < 0 || best_score < options.join_threshold) {
        next.emplace_back();
        next.back().center = indexes[i];
        best = static_cast<int>(next.size()) - 1;
      }
      next[best].members.push_back(i);
      group_of[i] = static_cast<uint32_t>(best);
    }
    // Drop empty groups, renumbering the rest in order.
    std::vector<ClusterGroup> kept;
    std::vector<uint32_t> renumber(next.size(), UINT32_MAX);
    for (size_t g = 0; g < next.size(); ++g) {
      if (next[g].members.empty()) continue;
      renumber[g] = static_cast<uint32_t>(kept.size());
      kept.push_back(std::move(next[g]));
    }
    for (uint32_t i = 0; i < n; ++i) {
      group_of[i] = renumber[group_of[i]];
      changed = changed || group_of[i] != result.group_of[i];
    }
    UpdateCenters(clips, options.acc_threshold, &kept);
    groups = std::move(kept);
    result.group_of = std::move(group_of);
    result.iterations = iteration;
    if (!changed) {
      result.converged = true;
      break;
    }
  }
  result.groups = std::move(groups);
  return result;
}

}  // namespace mocapdb::baker
