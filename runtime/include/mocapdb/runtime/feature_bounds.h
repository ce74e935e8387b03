// Feature bounds: per clip, the boxes of its feature curve over runs of a few samples, stored in
// the database's index (section FBND, docs/database.md). From them the search bounds a
// candidate's DTW cost from below without decoding it, so a candidate that cannot enter the
// results is never decoded (docs/search.md).
#pragma once

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "mocapdb/runtime/motion_index.h"

namespace mocapdb::runtime {

// Samples per box, by default: at the search's default step of 2 a box holds one compared
// sample of every window, which keeps the bound close (on bandai1 a third fewer candidates are
// decoded than with boxes of 4) at 30 bytes per box, 10% of a Bandai database.
constexpr uint32_t kBoundSegment = 2;
constexpr uint32_t kMaxBoundSegment = 64;  // what a database may hold

// The boxes of one curve (samples x kFeatureDims), stored as the curve's per-dimension minimum
// and a step (2 x 15 floats), then per box 15 lower and 15 upper codes of one byte, rounded
// outward so that the decoded box holds every sample of its run. Appends to *out.
void EncodeFeatureBoxes(std::span<const float> curve, uint32_t segment, std::vector<uint8_t>* out);
// Bytes EncodeFeatureBoxes writes for a curve of `samples` samples.
size_t FeatureBoxesBytes(uint32_t samples, uint32_t segment);

// Window starts per group of BoxBoundJob (and of its group_bounds): 4, or the segment where
// that is longer (a multiple of the segment). Groups of fewer starts bound a little closer and
// cost as many more grid cells.
inline uint32_t BoundGroupStarts(uint32_t segment) {
  return segment >= 4 || segment == 0 ? segment : segment * (4 / segment);
}

// One clip's boxes, decoded: box b covers samples [b * segment, (b + 1) * segment). Dimension
// by dimension (upper[k * count() + b]), so that the bound's inner loop runs over boxes in SIMD.
struct FeatureBoxes {
  uint32_t samples = 0;
  uint32_t segment = 0;
  std::vector<float> upper, lower;                         // kFeatureDims x boxes
  float all_upper[kFeatureDims], all_lower[kFeatureDims];  // the box of all samples
  uint32_t count() const { return uint32_t(upper.size() / kFeatureDims); }
  float upper_of(uint32_t box, int k) const { return upper[size_t(k) * count() + box]; }
  float lower_of(uint32_t box, int k) const { return lower[size_t(k) * count() + box]; }
};
// False if the bytes are not the boxes of `samples` samples (damage). Widens every box by a
// margin far above float rounding, so that features computed by another build of the library
// (another compiler, FMA contraction) still lie inside. With whole_box_only, only the box of all
// samples (what BoxBoundJob::Coarse reads where the clip is the longer curve): upper and lower
// are left empty, and BoxBoundJob::Run gives no bound from them.
bool DecodeFeatureBoxes(std::span<const uint8_t> bytes, uint32_t samples, uint32_t segment,
                        FeatureBoxes* out, bool whole_box_only = false);

struct BoxBoundScratch {
  std::vector<float> distance, points, run_minima;
  std::vector<double> sums, path, next_path, row_cost, row_min, running, infinities;
  std::vector<uint32_t> queue;
};

// A lower bound on the cost the search's DTW (DtwMatchJob through every window and phase, see
// Searcher) gives a candidate whose curve lies in `boxes`, for `query` (all samples, at the same
// rate): per compared frame, like WindowMatch::cost. Windows are taken in groups of GS
// starts. A window's warping path runs from its first cell to its last, and each of its cells
// pairs a compared frame of the shorter curve with a frame of the longer one inside the band,
// which lies in a known box (of the clip, or of `segment` query frames where the query is the
// longer curve). So the path costs at least the cheapest path through (frame, box) cells that
// each cost the least distance of the frame from the box: a DTW on the boxes, per group.
struct BoxBoundJob {
  std::span<const float> query;
  const FeatureBoxes* boxes = nullptr;
  uint32_t stride = 2;  // SearchOptions::dtw_step
  double band = 0.1;    // SearchOptions::band
  BoxBoundScratch* scratch = nullptr;
  // Stops as soon as the bound is known to reach `limit` (then returns a value >= limit).
  double limit = std::numeric_limits<double>::infinity();
  // Optional, where the clip is the longer curve: the bound of each group of GS window starts
  // (GS = BoundGroupStarts(segment); group g: starts g GS to g GS + GS - 1, the last group up to
  // the last start), like the result. So the part of a long clip whose windows' bounds stay below a
  // cost is all that can hold a window below it (Searcher decodes only that). A group whose
  // bound reaches `limit` may get any value from `limit` up to its bound (the part of its sums
  // computed when it reached the limit), so every value is a bound of its group. Left empty
  // when Run stops at `limit`, or when the query is the longer curve.
  std::vector<double>* group_bounds = nullptr;
  // The DTW on the boxes keeps two rows of cells per group in the scratch, up to this many cells
  // a row. Past it (a long query against a far longer take) each compared frame costs its
  // distance to the nearest box it can meet, in any order: looser.
  size_t staircase_cells = size_t{1} << 19;
  // Optional: the box of all of `query`'s samples (CurveBox: upper, then lower), which Coarse
  // otherwise computes on every call (a search has it once for all candidates).
  const float* query_box = nullptr;
  double Run() const;
  // A looser bound in O(samples + boxes), from the box of all samples alone: the order in which
  // the search takes candidates.
  double Coarse() const;
};

}  // namespace mocapdb::runtime
