#include "mocapdb/runtime/dtw.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace mocapdb::runtime {
namespace {

// The plain reference: for every window, the full (n+1) x (n+1) DTW matrix with the band as a
// mask, written independently of the library's row-by-row, abandoning version.
WindowMatch Reference(const std::vector<float>& shorter, const std::vector<float>& longer, int dims,
                      int radius) {
  WindowMatch best;
  const size_t n = shorter.size() / dims, m = longer.size() / dims;
  for (size_t s = 0; s + n <= m; ++s) {
    std::vector<std::vector<double>> d(n + 1, std::vector<double>(n + 1, INFINITY));
    d[0][0] = 0;
    for (size_t i = 1; i <= n; ++i) {
      for (size_t j = 1; j <= n; ++j) {
        if (std::abs(int(i) - int(j)) > radius) continue;
        double cost = 0;
        for (int k = 0; k < dims; ++k) {
          const double e = double(shorter[(i - 1) * dims + k]) - longer[(s + j - 1) * dims + k];
          cost += e * e;
        }
        d[i][j] = cost + std::min({d[i - 1][j], d[i][j - 1], d[i - 1][j - 1]});
      }
    }
    const double per_frame = d[n][n] / double(n);
    if (per_frame < best.cost) best = {per_frame, uint32_t(s), uint32_t(n)};
  }
  return best;
}

// Random walks: smooth like motion curves, so windows differ by small amounts and the bounds are
// put to work near the best match.
std::vector<float> RandomCurve(std::mt19937& rng, size_t frames, int dims) {
  std::normal_distribution<float> step(0.0f, 1.0f);
  std::vector<float> c(frames * dims);
  for (size_t f = 0; f < frames; ++f) {
    for (int k = 0; k < dims; ++k) c[f * dims + k] = (f ? c[(f - 1) * dims + k] : 0) + step(rng);
  }
  return c;
}

TEST(Dtw, PrunedSearchFindsThePlainBestWindowOnRandomCurves) {
  for (const bool lb_keogh : {false, true}) {
    std::mt19937 rng(7);
    DtwScratch scratch;
    DtwCounters counters;
    for (int trial = 0; trial < 300; ++trial) {
      const int dims = 1 + int(rng() % 15);
      const size_t n = 1 + rng() % 40, m = n + rng() % 60;
      const double band = std::vector<double>{0.0, 0.05, 0.1, 0.3, 1.0}[rng() % 5];
      const std::vector<float> a = RandomCurve(rng, n, dims);
      std::vector<float> b = RandomCurve(rng, m, dims);
      if (trial % 3 == 0) {  // plant a noisy copy of the query so that some window matches well
        const size_t at = rng() % (m - n + 1);
        std::normal_distribution<float> noise(0.0f, 0.2f);
        for (size_t i = 0; i < a.size(); ++i) b[at * dims + i] = a[i] + noise(rng);
      }
      const int radius = BandRadius(band, uint32_t(n));
      const WindowMatch want = Reference(a, b, dims, radius);
      DtwMatchJob job{a, b, dims, band, INFINITY, &scratch, &counters};
      job.lb_keogh = lb_keogh;
      const WindowMatch got = job.Run();
      ASSERT_TRUE(got.found());
      EXPECT_EQ(got.start, want.start) << "trial " << trial << (lb_keogh ? ", LB_Keogh" : "");
      EXPECT_EQ(got.length, n);
      EXPECT_NEAR(got.cost, want.cost, 1e-9 * std::max(1.0, want.cost)) << "trial " << trial;
      // The library's one-window cost agrees with the reference too.
      const std::span<const float> window(b.data() + size_t(want.start) * dims, n * dims);
      EXPECT_NEAR(DtwCost(a, window, dims, radius) / double(n), want.cost,
                  1e-9 * std::max(1.0, want.cost));
    }
    // The bounds did prune: otherwise this test would not exercise them.
    EXPECT_GT(counters.pruned_kim, 0u);
    EXPECT_EQ(counters.pruned_keogh > 0, lb_keogh);
    EXPECT_GT(counters.abandoned, 0u);
    EXPECT_EQ(counters.windows, counters.pruned_kim + counters.pruned_keogh + counters.abandoned +
                                    counters.completed);
  }
}

// A long query without a band: the distances of every row would not fit the scratch budget
// (dtw.cc), so they are computed afresh for each window; the same answer.
TEST(Dtw, LongUnbandedQueryBeyondTheDistanceBudget) {
  std::mt19937 rng(13);
  const size_t n = 600, m = 612;
  const std::vector<float> a = RandomCurve(rng, n, 3);
  std::vector<float> b = RandomCurve(rng, m, 3);
  for (size_t i = 0; i < a.size(); ++i) b[5 * 3 + i] = a[i] + 0.01f * float(i % 7);
  const WindowMatch want = Reference(a, b, 3, BandRadius(1.0, uint32_t(n)));
  DtwScratch scratch;
  const WindowMatch got = DtwMatchJob{a, b, 3, 1.0, INFINITY, &scratch}.Run();
  ASSERT_TRUE(got.found());
  EXPECT_EQ(got.start, want.start);
  EXPECT_NEAR(got.cost, want.cost, 1e-9 * std::max(1.0, want.cost));
  EXPECT_LT(scratch.ring.size(), n * 64);  // one ring, not one per row
}

TEST(Dtw, AHintSpeedsUpButDoesNotChangeTheAnswer) {
  std::mt19937 rng(5);
  DtwScratch scratch;
  for (int trial = 0; trial < 100; ++trial) {
    const size_t n = 2 + rng() % 30, m = n + rng() % 80;
    const std::vector<float> a = RandomCurve(rng, n, 4), b = RandomCurve(rng, m, 4);
    const WindowMatch plain = DtwMatchJob{a, b, 4, 0.1, INFINITY, &scratch}.Run();
    DtwMatchJob hinted{a, b, 4, 0.1, INFINITY, &scratch};
    hinted.hint = int64_t(rng() % (m - n + 1));
    const WindowMatch got = hinted.Run();
    EXPECT_EQ(got.start, plain.start) << "trial " << trial;
    EXPECT_EQ(got.cost, plain.cost) << "trial " << trial;
  }
  // A hint past the end is ignored.
  std::vector<float> a(10 * 4, 0.0f), b(20 * 4, 1.0f);
  DtwMatchJob job{a, b, 4, 0.1, INFINITY, &scratch};
  job.hint = 1000;
  EXPECT_TRUE(job.Run().found());
}

TEST(Dtw, ThresholdRejectsWindowsThatDoNotBeatIt) {
  std::mt19937 rng(3);
  const std::vector<float> a = RandomCurve(rng, 20, 3), b = RandomCurve(rng, 50, 3);
  DtwScratch scratch;
  const WindowMatch best = DtwMatchJob{a, b, 3, 0.1, INFINITY, &scratch}.Run();
  ASSERT_TRUE(best.found());
  EXPECT_FALSE((DtwMatchJob{a, b, 3, 0.1, best.cost, &scratch}.Run().found()));
  const WindowMatch again = DtwMatchJob{a, b, 3, 0.1, best.cost * 1.0001, &scratch}.Run();
  ASSERT_TRUE(again.found());
  EXPECT_EQ(again.start, best.start);
  EXPECT_EQ(again.cost, best.cost);
}

TEST(Dtw, FindsAnExactSubsequenceAtItsPlaceWithZeroCost) {
  std::mt19937 rng(11);
  const std::vector<float> b = RandomCurve(rng, 300, 15);
  const std::vector<float> a(b.begin() + 120 * 15, b.begin() + 150 * 15);
  DtwScratch scratch;
  DtwCounters counters;
  const WindowMatch m = DtwMatchJob{a, b, 15, 0.1, INFINITY, &scratch, &counters}.Run();
  EXPECT_EQ(m.start, 120u);
  EXPECT_EQ(m.length, 30u);
  EXPECT_EQ(m.cost, 0.0);
  // After the exact match every later window (150 of them) is rejected by a bound, but the one
  // matched beside it (consecutive windows that pass LB_Kim run as pairs).
  EXPECT_GE(counters.pruned_kim + counters.pruned_keogh, 149u);
  EXPECT_EQ(counters.windows, 271u);
}

TEST(Dtw, WarpingAbsorbsATimeShiftWithinTheBand) {
  // The same values at different speeds (a holds frame 5, b holds frame 0): DTW with a band of 2
  // costs nothing where a rigid comparison does.
  std::vector<float> a, b;
  for (int f : {0, 1, 2, 3, 4, 5, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18})
    a.push_back(float(f * f));
  for (int f : {0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18})
    b.push_back(float(f * f));
  EXPECT_EQ(DtwCost(a, b, 1, 2), 0.0);
  EXPECT_GT(DtwCost(a, b, 1, 0), 0.0);
}

TEST(Dtw, BandRadiusAndDegenerateInputs) {
  EXPECT_EQ(BandRadius(0.1, 100), 10);
  EXPECT_EQ(BandRadius(0.1, 5), 1);  // rounded up
  EXPECT_EQ(BandRadius(0.0, 100), 0);
  EXPECT_EQ(BandRadius(1.0, 100), 99);
  EXPECT_EQ(BandRadius(0.5, 1), 0);
  DtwScratch scratch;
  const std::vector<float> one = {1, 2, 3}, none;
  EXPECT_FALSE((DtwMatchJob{none, one, 3, 0.1, INFINITY, &scratch}.Run().found()));
  // The longer curve shorter than the shorter: nothing to match.
  const std::vector<float> two = {1, 2, 3, 4, 5, 6};
  EXPECT_FALSE((DtwMatchJob{two, one, 3, 0.1, INFINITY, &scratch}.Run().found()));
  EXPECT_FALSE((DtwMatchJob{one, two, 3, 0.1, INFINITY, nullptr}.Run().found()));
  const WindowMatch m = DtwMatchJob{one, two, 3, 0.1, INFINITY, &scratch}.Run();
  EXPECT_EQ(m.start, 0u);
  EXPECT_EQ(m.cost, 0.0);
}

}  // namespace
}  // namespace mocapdb::runtime
