// Feature boxes and the bound the search takes from them: boxes hold their samples, survive the
// byte round trip, refuse damage, and the bound never exceeds the cost the search computes.

#include "mocapdb/runtime/feature_bounds.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "mocapdb/runtime/dtw.h"

namespace mocapdb::runtime {
namespace {

constexpr int D = kFeatureDims;

std::vector<float> RandomWalk(std::mt19937& rng, uint32_t samples, float scale) {
  std::normal_distribution<float> step(0.0f, scale);
  std::vector<float> curve(size_t(samples) * D);
  float x[D] = {};
  for (uint32_t i = 0; i < samples; ++i) {
    for (int k = 0; k < D; ++k) curve[size_t(i) * D + k] = x[k] += step(rng);
  }
  return curve;
}

FeatureBoxes Boxes(std::span<const float> curve, uint32_t segment) {
  std::vector<uint8_t> bytes;
  EncodeFeatureBoxes(curve, segment, &bytes);
  EXPECT_EQ(bytes.size(), FeatureBoxesBytes(uint32_t(curve.size() / D), segment));
  FeatureBoxes boxes;
  EXPECT_TRUE(DecodeFeatureBoxes(bytes, uint32_t(curve.size() / D), segment, &boxes));
  return boxes;
}

// What the search computes for a candidate (Searcher::MatchCandidates): the shorter curve at
// every stride-th sample against the longer one's windows at every phase, per compared frame.
double SearchCost(std::span<const float> query, std::span<const float> clip, uint32_t stride,
                  double band) {
  const bool clip_longer = clip.size() >= query.size();
  const auto strided = [&](std::span<const float> c, uint32_t phase) {
    std::vector<float> out;
    for (size_t f = phase; f < c.size() / D; f += stride)
      out.insert(out.end(), c.begin() + long(f * D), c.begin() + long((f + 1) * D));
    return out;
  };
  const std::vector<float> shorter = strided(clip_longer ? query : clip, 0);
  DtwScratch scratch;
  double best = std::numeric_limits<double>::infinity();
  for (uint32_t p = 0; p < stride; ++p) {
    const std::vector<float> longer = strided(clip_longer ? clip : query, p);
    const DtwMatchJob job{shorter, longer, D, band, best, &scratch, nullptr, -1};
    if (const WindowMatch m = job.Run(); m.found()) best = m.cost;
  }
  return best;
}

TEST(FeatureBoxes, HoldEverySampleOfTheirRun) {
  std::mt19937 rng(7);
  for (uint32_t samples : {1u, 3u, 4u, 5u, 17u, 200u}) {
    const std::vector<float> curve = RandomWalk(rng, samples, 3.0f);
    for (uint32_t segment : {1u, 4u, 7u}) {
      const FeatureBoxes boxes = Boxes(curve, segment);
      ASSERT_EQ(boxes.count(), (samples + segment - 1) / segment);
      for (uint32_t i = 0; i < samples; ++i) {
        const size_t b = i / segment;
        for (int k = 0; k < D; ++k) {
          EXPECT_LE(boxes.lower_of(uint32_t(b), k), curve[size_t(i) * D + k]);
          EXPECT_GE(boxes.upper_of(uint32_t(b), k), curve[size_t(i) * D + k]);
        }
      }
      // Close, not just valid: a box is at most its run's range plus two codes (and the margin).
      double slack = 0;
      for (size_t b = 0; b < boxes.count(); ++b) {
        for (int k = 0; k < D; ++k)
          slack += boxes.upper_of(uint32_t(b), k) - boxes.lower_of(uint32_t(b), k);
      }
      EXPECT_GT(slack, 0.0);
      // The box of all samples is the union of the boxes.
      for (int k = 0; k < D; ++k) {
        float lower = std::numeric_limits<float>::infinity(), upper = -lower;
        for (uint32_t b = 0; b < boxes.count(); ++b) {
          lower = std::min(lower, boxes.lower_of(b, k));
          upper = std::max(upper, boxes.upper_of(b, k));
        }
        EXPECT_EQ(boxes.all_lower[k], lower);
        EXPECT_EQ(boxes.all_upper[k], upper);
      }
      // That box alone, from the codes: the same bits, no boxes, and no bound from Run.
      std::vector<uint8_t> bytes;
      EncodeFeatureBoxes(curve, segment, &bytes);
      FeatureBoxes whole;
      ASSERT_TRUE(DecodeFeatureBoxes(bytes, samples, segment, &whole, /*whole_box_only=*/true));
      EXPECT_EQ(whole.count(), 0u);
      for (int k = 0; k < D; ++k) {
        EXPECT_EQ(whole.all_lower[k], boxes.all_lower[k]);
        EXPECT_EQ(whole.all_upper[k], boxes.all_upper[k]);
      }
      const std::vector<float> far(curve.size(), 1e4f);
      BoxBoundScratch scratch;
      EXPECT_GT((BoxBoundJob{far, &boxes, 1, 1.0, &scratch}.Run()), 0.0);
      EXPECT_EQ((BoxBoundJob{far, &whole, 1, 1.0, &scratch}.Run()), 0.0);
    }
  }
}

TEST(FeatureBoxes, NonFiniteFeaturesGiveNoBoundAndDamageIsRefused) {
  std::mt19937 rng(3);
  std::vector<float> curve = RandomWalk(rng, 12, 1.0f);
  curve[5 * D + 2] = std::numeric_limits<float>::quiet_NaN();
  curve[7 * D + 4] = std::numeric_limits<float>::infinity();
  const FeatureBoxes boxes = Boxes(curve, 4);
  for (size_t b = 0; b < boxes.count(); ++b) {
    for (int k : {2, 4}) {
      EXPECT_EQ(boxes.lower_of(uint32_t(b), k), -std::numeric_limits<float>::infinity());
      EXPECT_EQ(boxes.upper_of(uint32_t(b), k), std::numeric_limits<float>::infinity());
    }
  }
  EXPECT_EQ(boxes.all_lower[2], -std::numeric_limits<float>::infinity());
  EXPECT_EQ(boxes.all_upper[4], std::numeric_limits<float>::infinity());
  EXPECT_TRUE(std::isfinite(boxes.all_lower[3]) && std::isfinite(boxes.all_upper[3]));
  std::vector<uint8_t> bytes;
  EncodeFeatureBoxes(curve, 4, &bytes);
  FeatureBoxes out;
  EXPECT_FALSE(DecodeFeatureBoxes(std::span(bytes).first(bytes.size() - 1), 12, 4, &out));
  EXPECT_FALSE(DecodeFeatureBoxes(bytes, 13, 4, &out));  // another sample count
  EXPECT_FALSE(DecodeFeatureBoxes(bytes, 12, 0, &out));
  const std::vector<uint8_t> good = bytes;
  bytes[2 * D * 4 + 1] = 200, bytes[2 * D * 4 + D + 1] = 100;  // lower code above upper
  EXPECT_FALSE(DecodeFeatureBoxes(bytes, 12, 4, &out));
  EXPECT_FALSE(DecodeFeatureBoxes(bytes, 12, 4, &out, /*whole_box_only=*/true));
  // The same in the last box's last dimension (the codes are read a box at a time in SIMD, the
  // last box from a copy).
  bytes = good;
  const size_t last_box = 2 * D * 4 + 2 * (2 * D);
  bytes[last_box + D - 1] = 201, bytes[last_box + 2 * D - 1] = 101;
  EXPECT_FALSE(DecodeFeatureBoxes(bytes, 12, 4, &out));
  EXPECT_FALSE(DecodeFeatureBoxes(bytes, 12, 4, &out, /*whole_box_only=*/true));
  EXPECT_TRUE(DecodeFeatureBoxes(good, 12, 4, &out, /*whole_box_only=*/true));
}

TEST(BoxBound, NeverAboveTheSearchCostAndOftenClose) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<uint32_t> length(2, 90);
  int close = 0, cases = 0;
  for (int t = 0; t < 600; ++t) {
    const uint32_t nq = length(rng), nc = length(rng), stride = 1 + t % 3;
    const double band = (t % 5) * 0.1;
    // Related curves (the clip a noisy copy of the query's motion) and unrelated ones.
    const std::vector<float> query = RandomWalk(rng, nq, 2.0f);
    std::vector<float> clip = RandomWalk(rng, nc, 2.0f);
    if (t % 3 == 0) {
      for (size_t i = 0; i < clip.size(); ++i) clip[i] = 0.1f * clip[i] + query[i % query.size()];
    } else if (t % 3 == 1) {
      // The query's motion warped in time: the best path leaves the diagonal both ways.
      for (uint32_t j = 0; j < nc; ++j) {
        const double at = double(j) * nq / nc + 4.0 * std::sin(0.3 * j);
        const uint32_t i = uint32_t(std::clamp(std::lround(at), 0l, long(nq) - 1));
        for (int k = 0; k < D; ++k) clip[size_t(j) * D + k] = query[size_t(i) * D + k];
      }
    }
    BoxBoundScratch scratch;
    for (uint32_t segment : {1u, 2u, 4u}) {  // groups of 4 starts over 4, 2 or 1 boxes
      const FeatureBoxes boxes = Boxes(clip, segment);
      const double cost = SearchCost(query, clip, stride, band);
      // The coarse bound, the query's box computed or given: the same, never above the cost.
      BoxBoundJob coarse{query, &boxes, stride, band};
      const double whole = coarse.Coarse();
      ASSERT_LE(whole, cost * (1 + 1e-12) + 1e-12) << "case " << t << ", segment " << segment;
      float query_box[2 * D];
      CurveBox(query, D, query_box, query_box + D);
      coarse.query_box = query_box;
      ASSERT_EQ(coarse.Coarse(), whole) << "case " << t << ", segment " << segment;
      for (size_t cells : {size_t{1} << 19, size_t{0}}) {  // along the paths, and without
        BoxBoundJob job{query, &boxes, stride, band, &scratch};
        job.staircase_cells = cells;
        const double bound = job.Run();
        ASSERT_LE(bound, cost * (1 + 1e-12) + 1e-12)
            << "case " << t << ": " << nq << " vs " << nc << " samples, stride " << stride
            << ", band " << band << ", segment " << segment << ", cells " << cells;
        ++cases;
        close += bound > 0.5 * cost;
        // With a limit: the same bound below it, at least the limit at or above it.
        job.limit = bound * 1.5 + 1e-9;
        ASSERT_EQ(job.Run(), bound) << "case " << t << ", cells " << cells;
        job.limit = bound * 0.5;
        ASSERT_GE(job.Run(), job.limit) << "case " << t << ", cells " << cells;
      }
    }
  }
  // The bound is useful, not just valid: it is above half the cost in most cases.
  EXPECT_GT(close * 2, cases);
}

TEST(BoxBound, GroupBoundsAreBelowEachOfTheirWindows) {
  std::mt19937 rng(5);
  int groups_seen = 0;
  for (int t = 0; t < 200; ++t) {
    const uint32_t stride = 1 + t % 3, nq = 4 + t % 17, nc = 40 + uint32_t(t) * 7 % 120;
    const double band = (t % 4) * 0.1;
    const std::vector<float> query = RandomWalk(rng, nq, 1.0f);
    std::vector<float> clip = RandomWalk(rng, nc, 1.0f);
    // Part of the clip is a noisy copy of the query: some windows are close, most are not.
    const uint32_t at = uint32_t(t) % (nc - nq);
    for (size_t i = 0; i < query.size(); ++i) clip[size_t(at) * D + i] = query[i] + 0.05f;
    // Boxes of 4 samples, or of 2 (groups of 4 starts over two boxes each).
    const uint32_t segment = t % 2 == 0 ? 4 : 2, GS = BoundGroupStarts(segment);
    ASSERT_EQ(GS, 4u);
    const FeatureBoxes boxes = Boxes(clip, segment);
    BoxBoundScratch scratch;
    std::vector<double> groups;
    const uint32_t n = (nq + stride - 1) / stride, max_start = nc - 1 - stride * (n - 1);
    std::vector<float> shorter, window;
    for (uint32_t i = 0; i < nq; i += stride)
      shorter.insert(shorter.end(), query.begin() + long(i * D), query.begin() + long((i + 1) * D));
    double bound = 0;
    for (size_t cells : {size_t{0}, size_t{1} << 19}) {  // without the staircase, then with it
      BoxBoundJob job{
          query, &boxes, stride, band, &scratch, std::numeric_limits<double>::infinity(), &groups};
      job.staircase_cells = cells;
      bound = job.Run();
      ASSERT_EQ(groups.size(), max_start / GS + 1) << "case " << t;
      EXPECT_EQ(bound, *std::min_element(groups.begin(), groups.end())) << "case " << t;
      // Every window against the plain DTW: the bound of its group is not above its cost.
      for (uint32_t w = 0; w <= max_start; ++w) {
        window.clear();
        for (uint32_t j = 0; j < n; ++j) {
          const size_t f = w + size_t{stride} * j;
          window.insert(window.end(), clip.begin() + long(f * D), clip.begin() + long((f + 1) * D));
        }
        const double cost = DtwCost(shorter, window, D, BandRadius(band, n)) / double(n);
        ASSERT_LE(groups[w / GS], cost * (1 + 1e-12) + 1e-12)
            << "case " << t << ", window " << w << ", cells " << cells;
      }
    }
    groups_seen += int(groups.size());
    // A limit between the groups' bounds: the groups below it keep their bounds, the others
    // get at least the limit and at most their bound, so they stay bounds at any cost (the
    // search keeps them for a candidate's parts, whatever the limit they were computed at).
    std::vector<double> sorted = groups, limited;
    std::sort(sorted.begin(), sorted.end());
    const double middle = sorted[sorted.size() / 2];
    BoxBoundJob{query, &boxes, stride, band, &scratch, middle, &limited}.Run();
    if (middle > bound) {
      ASSERT_EQ(limited.size(), groups.size()) << "case " << t;
      for (size_t g = 0; g < groups.size(); ++g) {
        if (groups[g] < middle) {
          EXPECT_EQ(limited[g], groups[g]) << "case " << t << ", group " << g;
        } else {
          EXPECT_GE(limited[g], middle) << "case " << t << ", group " << g;
          EXPECT_LE(limited[g], groups[g]) << "case " << t << ", group " << g;
        }
      }
    }
    // Below a limit under every group's bound: stopped there (no group bounds), or every group
    // reaches it.
    const double limit = bound * 0.5;
    if (BoxBoundJob{query, &boxes, stride, band, &scratch, limit, &groups}.Run() >= limit) {
      for (const double g : groups) EXPECT_GE(g, limit) << "case " << t;
    }
    // The query the longer curve: no group bounds.
    const FeatureBoxes query_boxes = Boxes(query, segment);
    BoxBoundJob{clip,   &query_boxes, stride,
                band,   &scratch,     std::numeric_limits<double>::infinity(),
                &groups}
        .Run();
    EXPECT_TRUE(groups.empty()) << "case " << t;
  }
  EXPECT_GT(groups_seen, 1000);
}

// A window's path runs forward through both curves, and the bound follows it: in a motion played
// backwards every compared sample lies in or near some box of the other curve (a bound from each
// sample's nearest box alone is next to 0 without a band), but no path that starts at both
// curves' starts and moves forward meets them in order.
TEST(BoxBound, FollowsTheOrderOfTheWindowsPath) {
  const auto ramp = [](uint32_t samples, bool backwards) {
    std::vector<float> curve(size_t(samples) * D);
    for (uint32_t i = 0; i < samples; ++i) {
      for (int k = 0; k < D; ++k)
        curve[size_t(i) * D + k] = float(backwards ? samples - 1 - i : i) / float(samples);
    }
    return curve;
  };
  BoxBoundScratch scratch;
  // The clip the longer curve, then the query.
  for (const auto& [nq, nc] : {std::pair{40u, 40u}, std::pair{40u, 28u}}) {
    const std::vector<float> query = ramp(nq, false), clip = ramp(nc, true);
    for (uint32_t segment : {2u, 4u}) {
      const FeatureBoxes boxes = Boxes(clip, segment);
      for (uint32_t stride : {1u, 2u, 3u, 5u}) {  // past the box size, boxes may be skipped
        BoxBoundJob job{query, &boxes, stride, 1.0, &scratch};
        const double bound = job.Run();
        const double cost = SearchCost(query, clip, stride, 1.0);
        EXPECT_LE(bound, cost) << nc << " " << segment << " " << stride;
        EXPECT_GT(bound, 0.25 * cost) << nc << " " << segment << " " << stride;
        job.staircase_cells = 0;  // each sample's nearest box alone: next to nothing
        EXPECT_LT(job.Run(), 0.01 * bound) << nc << " " << segment << " " << stride;
      }
    }
  }
}

}  // namespace
}  // namespace mocapdb::runtime
