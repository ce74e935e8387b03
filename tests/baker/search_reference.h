// What the search tests share: opening a baked database, and the brute-force reference that
// every search method must agree with.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "mocapdb/runtime/database.h"
#include "mocapdb/runtime/search.h"

namespace mocapdb::testing {

using namespace runtime;  // NOLINT: test code over the runtime's types

inline std::unique_ptr<Database> OpenDb(const std::string& path, size_t cache = size_t{64} << 20) {
  std::unique_ptr<Database> db;
  const Status s = Database::Open(path, {cache}, &db);
  EXPECT_TRUE(s.ok()) << s.message();
  return db;
}

inline std::string Content(const DatabaseClip& c) {
  const std::string* content = FindLabel(c.labels, "content");
  return content != nullptr ? *content : "";
}

// Brute force: every eligible clip decoded, features at the reference rate; the shorter curve
// at every dtw_step-th frame against every window of the longer one (starting at any frame,
// phase by phase as the search takes them, so that ties resolve alike) by the plain DTW; the k
// best clips by (cost, clip).
inline std::vector<SearchHit> Reference(const Database& db, const Query& q,
                                        const SearchOptions& o) {
  const double ref = ReferenceFrameTime(db);
  const size_t stride = size_t(std::max(1, o.dtw_step));
  const auto sample = [&](const std::vector<float>& full, double frame_time) {
    std::vector<float> curve;
    for (uint32_t k = 0;; ++k) {
      const size_t f = size_t(std::lround(k * ref / frame_time));
      if (f >= full.size() / kFeatureDims) return curve;
      curve.insert(curve.end(), full.begin() + f * kFeatureDims,
                   full.begin() + (f + 1) * kFeatureDims);
    }
  };
  const auto frames = [&](const std::vector<float>& c, size_t first, size_t count) {
    std::vector<float> out;
    for (size_t j = 0; j < count; ++j) {
      const size_t f = first + j * stride;
      out.insert(out.end(), c.begin() + f * kFeatureDims, c.begin() + (f + 1) * kFeatureDims);
    }
    return out;
  };
  const std::vector<float> query = sample(q.features, q.frame_time);
  std::vector<SearchHit> all;
  for (uint32_t c = 0; c < db.clips().size(); ++c) {
    if (int(c) == o.exclude_clip) continue;
    std::shared_ptr<const std::vector<float>> values;
    EXPECT_TRUE(db.DecodedClip(c, &values).ok());
    const DatabaseClip& clip = db.clips()[c];
    const Skeleton& sk = db.skeletons()[clip.skeleton];
    std::vector<float> full(size_t(clip.frame_count) * kFeatureDims);
    std::vector<runtime::FeatureLanes> scratch(sk.joint_count());
    const FeatureJob job{&sk, &db.feature_joints()[clip.skeleton], *values, full, scratch, {}};
    EXPECT_TRUE(job.Run().ok());
    const std::vector<float> curve = sample(full, clip.frame_time);
    const bool clip_longer = curve.size() >= query.size();
    const std::vector<float>& s_full = clip_longer ? query : curve;
    const std::vector<float>& longer = clip_longer ? curve : query;
    const size_t n_full = s_full.size() / kFeatureDims, m = longer.size() / kFeatureDims;
    const size_t n = (n_full + stride - 1) / stride;
    const std::vector<float> shorter = frames(s_full, 0, n);
    const int radius = BandRadius(o.band, uint32_t(n));
    SearchHit best{c, 0, INFINITY, 0, clip.frame_count};
    for (size_t phase = 0; phase < stride; ++phase) {
      for (size_t s = phase; s + (n - 1) * stride < m; s += stride) {
        const double cost =
            DtwCost(shorter, frames(longer, s, n), kFeatureDims, radius) / double(n);
        if (cost < best.dtw) {
          best.dtw = cost;
          if (clip_longer)
            best.start_frame = uint32_t(std::lround(double(s) * ref / clip.frame_time));
        }
      }
    }
    all.push_back(best);
  }
  std::sort(all.begin(), all.end(), [](const SearchHit& a, const SearchHit& b) {
    return a.dtw != b.dtw ? a.dtw < b.dtw : a.clip < b.clip;
  });
  all.resize(std::min(all.size(), size_t(o.top_k)));
  return all;
}

inline void ExpectSameHits(const std::vector<SearchHit>& got, const std::vector<SearchHit>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].clip, want[i].clip) << "rank " << i;
    EXPECT_NEAR(got[i].dtw, want[i].dtw, 1e-9 * std::max(1.0, want[i].dtw)) << "rank " << i;
    EXPECT_EQ(got[i].start_frame, want[i].start_frame) << "rank " << i;
  }
}

}  // namespace mocapdb::testing
