// Dynamic Time Warping on feature curves, for the search's last step (docs/search.md).
//
// A match aligns the shorter curve of the two, whole, with a window of the same length of the
// longer one (open begin and end: the window may start anywhere), under a Sakoe-Chiba band.
// The cost of an alignment is the sum of squared Euclidean frame distances along the warping
// path, divided by the window length, so that matches of different lengths compare.
//
// The search over windows prunes with lower bounds that never exceed the DTW cost (LB_Kim on the
// first and last frames, LB_Keogh against both curves' envelopes) and abandons a window's DTW as
// soon as its partial cost plus a bound on what is left passes the threshold. Pruning only skips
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

// Squared Euclidean distance between two frames of `dims` floats, accumulated in double.
inline double FrameDistance(const float* a, const float* b, int dims) {
  double d = 0;
  for (int k = 0; k < dims; ++k) {
    const double e = double(a[k]) - double(b[k]);
    d += e * e;
  }
  return d;
}

// Squared distance from a frame to the box [lower, upper], accumulated in double: never above
// FrameDistance to a frame inside the box.
inline double BoxDistance(const float* x, const float* upper, const float* lower, int dims) {
  double d = 0;
  for (int k = 0; k < dims; ++k) {
    double e = 0;
    if (x[k] > upper[k]) e = double(x[k]) - double(upper[k]);
    if (x[k] < lower[k]) e = double(lower[k]) - double(x[k]);
    d += e * e;
  }
  return d;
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
  std::vector<double> terms, cumulative_short, cumulative_long;  // per-frame bound terms
  std::vector<uint32_t> queue;                                   // envelope computation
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
  WindowMatch Run() const;
};

// The per-dimension range of a curve's frames: upper and lower, `dims` floats each.
void CurveBox(std::span<const float> curve, int dims, float* upper, float* lower);
// A bound on the cost (sum) of matching `shorter` whole with any window of a curve whose frames
// lie in the box [lower, upper]: each of its frames meets some frame of that curve, so at least
// its distance to the box. O(frames): decides for a whole clip whether any window can compete.
double BoxBound(std::span<const float> shorter, const float* upper, const float* lower, int dims);

// Plain banded DTW cost (sum, not divided) of two curves of equal length: the reference the
// pruned search is tested against, and the cost of one window.
double DtwCost(std::span<const float> a, std::span<const float> b, int dims, int radius);

}  // namespace mocapdb::runtime
