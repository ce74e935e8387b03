// Dynamic Time Warping on feature curves, for the search's last step (docs/search.md).
//
// A match aligns the shorter curve of the two, whole, with a window of the same length of the
// longer one (open begin and end: the window may start anywhere), under a Sakoe-Chiba band.
// The cost of an alignment is the sum of squared Euclidean frame distances along the warping
// path, divided by the window length, so that matches of different lengths compare.
//
// The search over windows prunes with lower bounds that never exceed the DTW cost (LB_Kim on the
// first and last frames; optionally LB_Keogh against both curves' envelopes) and abandons a
// window's DTW as soon as its partial cost plus a bound on what is left passes the threshold.
// Frame distances are kept across windows, which share all but one per row. Pruning only skips
// windows that cannot beat the threshold, so the best window and its cost are those of plain DTW.
#pragma once

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace mocapdb::runtime {

// Band radius in frames for a window of `length` frames: ceil(fraction * length), at least 0,
// at most length - 1 (1.0 or more: no band).
int BandRadius(double fraction, uint32_t length);

namespace detail {
// term(0) + ... + term(n - 1) in four interleaved sums (term k into sum k % 4), added pairwise at
// the end: the one summation order of both distances below, so that a box distance stays below
// a frame distance term by term, hence in total.
template <typename Term>
inline double FourWaySum(int n, Term term) {
  double s[4] = {0, 0, 0, 0};
  int k = 0;
  for (; k + 4 <= n; k += 4) {
    for (int l = 0; l < 4; ++l) s[l] += term(k + l);
  }
  for (int l = 0; k < n; ++k, ++l) s[l] += term(k);
  return (s[0] + s[1]) + (s[2] + s[3]);
}
// The two distances below for a dimension count known at compile time (kDims > 0: the loops
// unroll and vectorize) or not (kDims = 0: `dims`); the same sums in the same order either way.
template <int kDims>
inline double FrameDistanceT(const float* a, const float* b, int dims) {
  return FourWaySum(kDims > 0 ? kDims : dims, [&](int k) {
    const double e = double(a[k]) - double(b[k]);
    return e * e;
  });
}
template <int kDims>
inline double BoxDistanceT(const float* x, const float* upper, const float* lower, int dims) {
  return FourWaySum(kDims > 0 ? kDims : dims, [&](int k) {
    const double above = double(x[k]) - double(upper[k]);
    const double below = double(lower[k]) - double(x[k]);
    const double e = above > 0 ? above : below > 0 ? below : 0.0;
    return e * e;
  });
}
}  // namespace detail

// Squared Euclidean distance between two frames of `dims` floats, accumulated in double in four
// interleaved sums (dimension k into sum k % 4), added pairwise at the end: one chain of 15
// dependent additions was most of a DTW cell's time; four chains vectorize.
inline double FrameDistance(const float* a, const float* b, int dims) {
  return detail::FrameDistanceT<0>(a, b, dims);
}

// Squared distance from a frame to the box [lower, upper], summed in FrameDistance's order, so
// that it stays below FrameDistance to any frame inside the box term by term, hence in total.
inline double BoxDistance(const float* x, const float* upper, const float* lower, int dims) {
  return detail::BoxDistanceT<0>(x, upper, lower, dims);
}

struct WindowMatch {
  double cost = std::numeric_limits<double>::infinity();  // per frame of the window
  uint32_t start = 0;                                     // window start in the longer curve
  uint32_t length = 0;                                    // window length (the shorter curve's)
  bool found() const { return length != 0; }
};

// Counters of one or more matches (what the pruning saved).
struct DtwCounters {
  uint64_t windows = 0;       // windows considered
  uint64_t pruned_kim = 0;    // rejected by LB_Kim
  uint64_t pruned_keogh = 0;  // rejected by LB_Keogh (either envelope)
  uint64_t abandoned = 0;     // DTW started and abandoned early
  uint64_t completed = 0;     // DTW run to the end
  uint64_t pruned_clips = 0;  // whole candidates rejected by BoxBound
};

// Per-thread working memory of DtwMatchJob; grows to the largest curves seen, then stays.
struct DtwScratch {
  std::vector<float> upper, lower;  // envelopes: longer curve, then shorter curve
  std::vector<double> row0, row1;   // DTW rows
  std::vector<double> group_rows;   // two rows of up to eight windows at once
  std::vector<double> terms, cumulative_short, cumulative_long;  // per-frame bound terms
  std::vector<uint32_t> queue;                                   // envelope computation
  std::vector<double> ring;         // frame distances kept across windows (dtw.cc)
  std::vector<uint32_t> ring_next;  // per row: the column after those in the ring
};

// Best window of `longer` for `shorter` (both frames x dims, frame-major; longer has at least as
// many frames). Windows whose cost is not below `threshold` (per frame) are not reported: the
// result is then not found(). Allocates only when the scratch has to grow.
struct DtwMatchJob {
  std::span<const float> shorter;
  std::span<const float> longer;
  int dims = 0;
  double band = 0.1;  // Sakoe-Chiba radius as a fraction of the window length
  double threshold = std::numeric_limits<double>::infinity();
  DtwScratch* scratch = nullptr;
  DtwCounters* counters = nullptr;  // optional
  // A window start of `longer` to evaluate first (-1: none): a likely match makes the bounds
  // prune the rest. The result is the same, except that an equal-cost tie goes to the hint.
  int64_t hint = -1;
  // LB_Keogh against both envelopes before each window's DTW, and its terms as the bound of what
  // is left when abandoning. Off by default: since frame distances are kept across windows
  // (dtw.cc), a window's DTW costs about as much as its two LB_Keogh sums, and on the Bandai
  // sets the search without them ran about 2x faster in DTW (docs/search.md). Same results.
  bool lb_keogh = false;
  WindowMatch Run() const;
};

// The per-dimension range of a curve's frames: upper and lower, `dims` floats each.
void CurveBox(std::span<const float> curve, int dims, float* upper, float* lower);
// A bound on the cost (sum) of matching `shorter` whole (its every step-th frame, from the
// first) with any window of a curve whose frames lie in the box [lower, upper]: each of those
// frames meets some frame of that curve, so at least its distance to the box. O(frames):
// decides for a whole clip whether any window can compete.
double BoxBound(std::span<const float> shorter, const float* upper, const float* lower, int dims,
                uint32_t step = 1);

// Plain banded DTW cost (sum, not divided) of two curves of equal length: the reference the
// pruned search is tested against, and the cost of one window.
double DtwCost(std::span<const float> a, std::span<const float> b, int dims, int radius);

}  // namespace mocapdb::runtime
