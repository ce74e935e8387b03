#include "mocapdb/runtime/feature_bounds.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "mocapdb/runtime/dtw.h"
#include "simd.h"

namespace mocapdb::runtime {

namespace {

constexpr int D = kFeatureDims;
constexpr float kUnbounded = -1.0f;  // step of a dimension with non-finite values: no bound

// The one dequantization, shared by the encoder's outward rounding and the decoder.
float Dequantize(float lo, float step, int code) { return lo + float(code) * step; }

uint32_t BoxCount(uint32_t samples, uint32_t segment) {
  return segment == 0 ? 0 : (samples + segment - 1) / segment;
}

// For g = 0..groups-1: sums[g] += weight * min(v[lo(g)..hi(g)]), where lo and hi never decrease
// with g (a monotone queue: O(n + groups)).
template <typename Range>
void AddSlidingMinima(const float* v, uint32_t groups, Range range, double weight, double* sums,
                      std::vector<uint32_t>& queue, uint32_t n) {
  queue.resize(n);
  size_t head = 0, tail = 0;
  uint32_t next = 0;
  for (uint32_t g = 0; g < groups; ++g) {
    const auto [lo, hi] = range(g);
    for (; next <= hi; ++next) {
      while (tail > head && v[queue[tail - 1]] >= v[next]) --tail;
      queue[tail++] = next;
    }
    while (queue[head] < lo) ++head;
    sums[g] += weight * v[queue[head]];
  }
}

// Relative margin that keeps a bound built on float distances below DTW's cost in double: a sum
// of 15 float squares is off by less than 1e-6 relative.
constexpr double kFloatMargin = 1e-5;

// s->distance[i] = squared distance of point i from box i, i < n (dimension k of points and
// boxes at k * point_step and k * box_step), where either the points vary with i (kPointsVary:
// one box) or the boxes do (one point). Float arithmetic, in SIMD: the bound's inner loop, hence
// kFloatMargin. Eight distances at a time are summed over the dimensions in registers, in
// dimension order as the scalar tail sums them (two sums interleaved: one chain of 15 dependent
// additions would leave the core waiting).
template <bool kPointsVary>
void SquaredDistances(const float* points, size_t point_step, const float* upper,
                      const float* lower, size_t box_step, uint32_t n, BoxBoundScratch* s) {
  s->distance.resize(n);
  float* d = s->distance.data();
  uint32_t i = 0;
#if defined(MOCAPDB_SSE2)
  // GCC does not turn the max below into SIMD by itself (it honours NaNs); _mm_max_ps(v, 0) is
  // 0 for a NaN v, as the scalar loop.
  const __m128 zero = _mm_setzero_ps();
  const auto gap = [&](int k, uint32_t at) {
    const float* pk = points + size_t(k) * point_step;
    const float* uk = upper + size_t(k) * box_step;
    const float* lk = lower + size_t(k) * box_step;
    const __m128 x = kPointsVary ? _mm_loadu_ps(pk + at) : _mm_set1_ps(*pk);
    const __m128 u = kPointsVary ? _mm_set1_ps(*uk) : _mm_loadu_ps(uk + at);
    const __m128 l = kPointsVary ? _mm_set1_ps(*lk) : _mm_loadu_ps(lk + at);
    const __m128 e = _mm_max_ps(_mm_max_ps(_mm_sub_ps(x, u), _mm_sub_ps(l, x)), zero);
    return _mm_mul_ps(e, e);
  };
  for (; i + 8 <= n; i += 8) {
    __m128 a = zero, b = zero;
    for (int k = 0; k < D; ++k) a = _mm_add_ps(a, gap(k, i)), b = _mm_add_ps(b, gap(k, i + 4));
    _mm_storeu_ps(d + i, a);
    _mm_storeu_ps(d + i + 4, b);
  }
  for (; i + 4 <= n; i += 4) {
    __m128 a = zero;
    for (int k = 0; k < D; ++k) a = _mm_add_ps(a, gap(k, i));
    _mm_storeu_ps(d + i, a);
  }
#endif
  for (; i < n; ++i) {
    float sum = 0.0f;
    for (int k = 0; k < D; ++k) {
      const float x =
          kPointsVary ? points[size_t(k) * point_step + i] : points[size_t(k) * point_step];
      const float up = upper[size_t(k) * box_step + (kPointsVary ? 0 : i)];
      const float lo = lower[size_t(k) * box_step + (kPointsVary ? 0 : i)];
      // Inside the interval, or a NaN feature: no distance (NaN compares false).
      const float above = x - up, below = lo - x;
      const float e = above > 0.0f ? above : below > 0.0f ? below : 0.0f;
      sum += e * e;
    }
    d[i] = sum;
  }
}

// The windows of one bound: the shorter curve's n compared samples (rows), against windows of
// the longer one that start at any sample up to max_start, in groups of GS starts (a multiple of
// the box length L); compared sample j of the window at W is the longer curve's sample W + st j,
// |i - j| <= r on a path.
struct Grid {
  uint32_t n, r, st, L, GS, max_start, groups;
  uint32_t width;  // the most boxes (runs of L samples of the longer curve) a row of a group meets
  // The compared samples of a window that every whole box holds at least (st <= L): a path
  // visits each as a cell of its own, so a box is that many columns.
  uint32_t slots;
  std::pair<uint32_t, uint32_t> starts(uint32_t g) const {
    return {g * GS, std::min(max_start, g * GS + GS - 1)};
  }
  // The first and the last sample of the longer curve that row i meets in the window at 0.
  uint32_t before(uint32_t i) const { return st * (i > r ? i - r : 0); }
  uint32_t after(uint32_t i) const { return st * std::min(n - 1, i + r); }
};

// s->sums[g] = the cheapest path of group g's windows through a grid of rows by cells, a box of
// the longer curve being `slots` cells, each costing the least distance of the row's compared
// sample from the box's samples (row_costs(i, first, count): row i's costs of boxes first ..
// first + count - 1). That is at most each window's DTW. A window's path runs from its first
// cell to its last through every compared sample of both curves, and a box inside the window
// holds at least `slots` of the window's: taking the samples of the window's first box as that
// box's last cells, and those of any box after its first `slots` - 1 as its last cell, maps the
// path's cells onto grid cells, consecutive ones onto the same or neighbouring ones, each no
// dearer. So the grid's path may start and end anywhere in the windows' first and last boxes.
// When a box may lie between two compared samples (st > L), each row is represented by the
// first sample it meets (the last row by the window's last), in boxes that never decrease.
// False when every group reached `stop`.
//
// Every group's row has one shape, shifted by GS / L boxes per group: group g's row i is cells
// g GS / L q + lo(i) .. g GS / L q + hi(i), the last group's too (its windows past the last start
// would meet boxes past the row's, which cost infinity; its paths start only in the boxes of its
// real starts). The cells are stored cell by cell with the
// groups side by side, and a row is computed a cell at a time for all live groups: the minima and
// sums of one group's row form a chain that would leave the core waiting, those of neighbouring
// groups are independent (and the loops vectorize).
template <typename RowCosts>
bool StaircaseSums(const Grid& grid, double stop, RowCosts row_costs, BoxBoundScratch* s) {
  const uint32_t n = grid.n, st = grid.st, L = grid.L, G = grid.groups, q = grid.slots;
  const uint32_t shift = grid.GS / L;  // boxes from one group to the next
  const bool skips = st > L;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const auto lo = [&](uint32_t i) { return grid.before(i) / L * q; };  // group 0's first cell
  const auto cells = [&](uint32_t i) {                                 // a group's cells in row i
    return (grid.GS - 1 + (skips && i == 0 ? 0 : grid.after(i))) / L * q + q - lo(i);
  };
  // No fill: a row reads only the previous row's cells of its live groups, which that row wrote.
  s->path.resize(size_t(G) * grid.width * q);
  s->next_path.resize(s->path.size());
  s->row_min.resize(G);
  s->running.resize(G);
  s->infinities.assign(G, kInf);
  const double* const inf_row = s->infinities.data();
  // s->sums[g]: the least cost of group g's paths through the rows so far, which only grows; the
  // groups g_lo .. g_hi are computed, the ones outside reached `stop` and are left there (a
  // dead group inside goes on, harmlessly).
  uint32_t g_lo = 0, g_hi = G - 1;
  // The last group's first row: paths start in the boxes of its starts, the cells after them
  // are reached from the left.
  const uint32_t last_starts = (grid.starts(G - 1).second / L - (G - 1) * shift + 1) * q;
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t live = g_hi - g_lo + 1, row_cells = cells(i);
    // The boxes the live groups' cells lie in, relative to the first: group g_lo + j, cell c is
    // box j shift + c / q; past the row's last box, infinity. Stored in `shift` rows, row m
    // holding boxes m, m + shift, ..., so that one cell's costs for all groups are contiguous.
    const uint32_t first = grid.before(i) / L + g_lo * shift;
    const uint32_t count = (grid.starts(g_hi).second + grid.after(i)) / L - first + 1;
    const float* box_cost = row_costs(i, first, count);
    const uint32_t per_row = live + (row_cells - 1) / q / shift;
    s->row_cost.resize(size_t(shift) * per_row);
    for (uint32_t m = 0; m < shift; ++m) {
      for (uint32_t k = 0; k < per_row; ++k) {
        const uint32_t b = k * shift + m;
        s->row_cost[size_t(m) * per_row + k] = b < count ? double(box_cost[b]) : kInf;
      }
    }
    double* const prev = s->path.data();
    double* const cur = s->next_path.data();
    double* const row_min = s->row_min.data() + g_lo;
    std::fill_n(row_min, live, kInf);
    const auto at = [&](double* row, uint32_t c) { return row + size_t(c) * G + g_lo; };
    const uint32_t d = i == 0 ? 0 : lo(i) - lo(i - 1), prev_cells = i == 0 ? 0 : cells(i - 1);
    double* const running = s->running.data() + g_lo;
    if (skips) std::fill_n(running, live, kInf);
    for (uint32_t c = 0, pc = 0; c < row_cells; ++c) {
      const uint32_t box = c / q;
      const double* cost = s->row_cost.data() + size_t(box % shift) * per_row + box / shift;
      double* out = at(cur, c);
      if (i == 0) {  // paths start in a window's first box
        if (c < shift * q) {
          std::copy_n(cost, live, out);
        } else {
          const double* left = at(cur, c - 1);
          for (uint32_t j = 0; j < live; ++j) out[j] = cost[j] + left[j];
        }
        if (c >= last_starts && c < shift * q) {
          out[G - 1 - g_lo] = cost[G - 1 - g_lo] + at(cur, c - 1)[G - 1 - g_lo];
        }
      } else if (skips) {  // one cell a box: from any cell above up to this one
        for (; pc < prev_cells && pc <= c + d; ++pc) {
          const double* above = at(prev, pc);
          for (uint32_t j = 0; j < live; ++j) running[j] = std::min(running[j], above[j]);
        }
        for (uint32_t j = 0; j < live; ++j) out[j] = cost[j] + running[j];
      } else {  // from the cell above, the one above-left or the one to the left
        const double* up = c + d < prev_cells ? at(prev, c + d) : inf_row;
        const double* diagonal =
            c + d >= 1 && c + d - 1 < prev_cells ? at(prev, c + d - 1) : inf_row;
        const double* left = c > 0 ? at(cur, c - 1) : inf_row;
        for (uint32_t j = 0; j < live; ++j) {
          out[j] = cost[j] + std::min(std::min(up[j], diagonal[j]), left[j]);
        }
      }
      for (uint32_t j = 0; j < live; ++j) row_min[j] = std::min(row_min[j], out[j]);
    }
    std::copy_n(row_min, live, s->sums.data() + g_lo);
    std::swap(s->path, s->next_path);
    while (g_lo <= g_hi && s->sums[g_lo] >= stop) ++g_lo;
    while (g_hi > g_lo && s->sums[g_hi] >= stop) --g_hi;
    if (g_lo > g_hi) return false;
  }
  // The paths that end in a window's last box.
  const uint32_t last = n - 1, e0 = st * last / L * q - lo(last), e1 = cells(last);
  for (uint32_t g = g_lo; g <= g_hi; ++g) {
    if (s->sums[g] >= stop) continue;
    double end = kInf;
    for (uint32_t c = e0; c < e1; ++c) end = std::min(end, s->path[size_t(c) * G + g]);
    s->sums[g] = end;
  }
  return true;
}

// Per dimension, the least lower and the greatest upper code of `boxes` boxes (each D lower codes,
// then D upper ones); false if a box has a lower code above its upper one. The coarse pass
// decodes only this for most candidates: in SSE2 all dimensions at once, a box per step.
bool CodeRange(const uint8_t* p, uint32_t boxes, uint8_t* least, uint8_t* greatest) {
  std::fill_n(least, D, uint8_t{255});
  std::fill_n(greatest, D, uint8_t{0});
  bool ordered = true;
  uint32_t b = 0;
#if defined(MOCAPDB_SSE2)
  static_assert(D < 16, "a box's lower codes fit one register");
  if (boxes > 0) {
    __m128i low_min = _mm_set1_epi8(char(255)), high_max = _mm_setzero_si128();
    __m128i in_order = _mm_set1_epi8(char(255));
    // 16 bytes from each half: lane D of the lower half is the first upper code and lane D of
    // the upper half the next box's first lower code (the last box's is read from a copy, so as
    // not to read past the boxes); both are left out below.
    const auto step = [&](const uint8_t* box) {
      const __m128i low = _mm_loadu_si128(reinterpret_cast<const __m128i*>(box));
      const __m128i high = _mm_loadu_si128(reinterpret_cast<const __m128i*>(box + D));
      low_min = _mm_min_epu8(low_min, low);
      high_max = _mm_max_epu8(high_max, high);
      in_order = _mm_and_si128(in_order, _mm_cmpeq_epi8(_mm_min_epu8(low, high), low));
    };
    for (; b + 1 < boxes; ++b) step(p + size_t(b) * 2 * D);
    uint8_t last[2 * D + 1] = {};
    std::memcpy(last, p + size_t(b) * 2 * D, 2 * D);
    step(last);
    ++b;
    uint8_t lows[16], highs[16], order[16];
    _mm_storeu_si128(reinterpret_cast<__m128i*>(lows), low_min);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(highs), high_max);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(order), in_order);
    for (int k = 0; k < D; ++k) {
      least[k] = lows[k], greatest[k] = highs[k];
      ordered &= order[k] != 0;
    }
  }
#endif
  for (; b < boxes; ++b) {
    for (int k = 0; k < D; ++k) {
      const uint8_t low = p[size_t(b) * 2 * D + size_t(k)],
                    high = p[size_t(b) * 2 * D + D + size_t(k)];
      ordered &= low <= high;
      least[k] = std::min(least[k], low), greatest[k] = std::max(greatest[k], high);
    }
  }
  return ordered;
}

// The query dimension by dimension, as SquaredDistances<true> reads points.
void TransposeQuery(std::span<const float> query, uint32_t samples, std::vector<float>* out) {
  out->resize(size_t(samples) * D);
  for (uint32_t i = 0; i < samples; ++i) {
    for (int k = 0; k < D; ++k) (*out)[size_t(k) * samples + i] = query[size_t(i) * D + k];
  }
}

}  // namespace

size_t FeatureBoxesBytes(uint32_t samples, uint32_t segment) {
  return 2 * D * sizeof(float) + size_t{BoxCount(samples, segment)} * 2 * D;
}

void EncodeFeatureBoxes(std::span<const float> curve, uint32_t segment, std::vector<uint8_t>* out) {
  const uint32_t samples = uint32_t(curve.size() / D);
  float lo[D], step[D];
  for (int k = 0; k < D; ++k) {
    float mn = std::numeric_limits<float>::infinity(), mx = -mn;
    bool finite = true;
    for (uint32_t i = 0; i < samples; ++i) {
      const float v = curve[size_t(i) * D + k];
      finite = finite && std::isfinite(v);
      mn = std::min(mn, v), mx = std::max(mx, v);
    }
    lo[k] = finite && samples > 0 ? mn : 0.0f;
    step[k] = (mx - mn) / 255.0f;
    if (!finite || !std::isfinite(step[k])) {
      step[k] = kUnbounded;  // non-finite values, or a range wider than float: no bound
      continue;
    }
    // Rounded up until code 255 reaches the maximum (a few ulps at most).
    while (Dequantize(lo[k], step[k], 255) < mx) {
      step[k] = std::nextafter(step[k], std::numeric_limits<float>::infinity());
    }
  }
  const size_t at = out->size();
  out->resize(at + FeatureBoxesBytes(samples, segment));
  uint8_t* p = out->data() + at;
  std::memcpy(p, lo, sizeof lo);
  std::memcpy(p + sizeof lo, step, sizeof step);
  p += sizeof lo + sizeof step;
  for (uint32_t b = 0; b < BoxCount(samples, segment); ++b, p += 2 * D) {
    const uint32_t first = b * segment, last = std::min(samples, first + segment);
    for (int k = 0; k < D; ++k) {
      if (!(step[k] > 0)) {
        p[k] = 0, p[D + k] = step[k] == 0 ? 0 : 255;
        continue;
      }
      float mn = std::numeric_limits<float>::infinity(), mx = -mn;
      for (uint32_t i = first; i < last; ++i) {
        mn = std::min(mn, curve[size_t(i) * D + k]), mx = std::max(mx, curve[size_t(i) * D + k]);
      }
      // Nearest codes, then outward until the decoded box holds the run.
      int low = std::clamp(int(std::floor((mn - lo[k]) / step[k])), 0, 255);
      int high = std::clamp(int(std::ceil((mx - lo[k]) / step[k])), 0, 255);
      while (low > 0 && Dequantize(lo[k], step[k], low) > mn) --low;
      while (high < 255 && Dequantize(lo[k], step[k], high) < mx) ++high;
      p[k] = uint8_t(low), p[D + k] = uint8_t(high);
    }
  }
}

bool DecodeFeatureBoxes(std::span<const uint8_t> bytes, uint32_t samples, uint32_t segment,
                        FeatureBoxes* out, bool whole_box_only) {
  if (segment == 0 || bytes.size() != FeatureBoxesBytes(samples, segment)) return false;
  float lo[D], step[D];
  std::memcpy(lo, bytes.data(), sizeof lo);
  std::memcpy(step, bytes.data() + sizeof lo, sizeof step);
  const uint8_t* p = bytes.data() + sizeof lo + sizeof step;
  const uint32_t boxes = BoxCount(samples, segment);
  out->samples = samples;
  out->segment = segment;
  out->upper.resize(whole_box_only ? 0 : size_t(boxes) * D);
  out->lower.resize(whole_box_only ? 0 : size_t(boxes) * D);
  constexpr float kInf = std::numeric_limits<float>::infinity();
  // Features computed by another build (compiler, FMA contraction, a change of the kinematics'
  // arithmetic) may differ by float rounding, which grows with the size of the skeleton, not of
  // one feature: boxes are widened by 1e-5 of the clip's largest feature magnitude, far above
  // that and far below a quantization step (a 255th of a dimension's range).
  float scale = 0;
  for (int k = 0; k < D; ++k) {
    if (step[k] >= 0 && std::isfinite(lo[k]) && std::isfinite(step[k])) {
      scale = std::max({scale, std::fabs(lo[k]), std::fabs(Dequantize(lo[k], step[k], 255))});
    }
  }
  const float margin = 1e-5f * (scale + 1.0f);
  // Dequantizing is monotone, so the box of all samples comes from the least and the greatest
  // code; then dimension by dimension, as the boxes are laid out: one test of the dimension's
  // step, then plain loops over its boxes' codes (box b's at p + b * 2D).
  uint8_t least[D], greatest[D];
  const bool ordered = CodeRange(p, boxes, least, greatest);
  for (int k = 0; k < D; ++k) {
    const uint8_t* codes = p + k;
    const bool bounded = step[k] >= 0 && std::isfinite(lo[k]) && std::isfinite(step[k]);
    if (boxes == 0) {
      out->all_lower[k] = kInf, out->all_upper[k] = -kInf;
    } else if (!bounded) {  // no bound on this dimension
      out->all_lower[k] = -kInf, out->all_upper[k] = kInf;
    } else {
      out->all_lower[k] = Dequantize(lo[k], step[k], least[k]) - margin;
      out->all_upper[k] = Dequantize(lo[k], step[k], greatest[k]) + margin;
    }
    if (whole_box_only) continue;
    float* lower = out->lower.data() + size_t(k) * boxes;
    float* upper = out->upper.data() + size_t(k) * boxes;
    if (!bounded) {
      std::fill_n(lower, boxes, -kInf);
      std::fill_n(upper, boxes, kInf);
      continue;
    }
    for (uint32_t b = 0; b < boxes; ++b) {
      lower[b] = Dequantize(lo[k], step[k], codes[b * 2 * D]) - margin;
      upper[b] = Dequantize(lo[k], step[k], codes[b * 2 * D + D]) + margin;
    }
  }
  return ordered;
}

double BoxBoundJob::Coarse() const {
  if (boxes == nullptr || boxes->segment == 0) return 0;
  const uint32_t st = std::max<uint32_t>(1, stride), L = boxes->segment;
  const uint32_t mq = uint32_t(query.size() / D), mc = boxes->samples;
  if (mq == 0 || mc == 0) return 0;
  if (mc >= mq) {  // each compared query sample meets clip samples, inside the clip's box
    const uint32_t n = (mq + st - 1) / st;
    return BoxBound(query, boxes->all_upper, boxes->all_lower, D, st) / double(n);
  }
  double sum = 0;
  // Each compared clip sample, in its box, meets query samples, inside the query's box: at
  // least the gap between the two boxes.
  float computed[2 * D];
  if (query_box == nullptr) CurveBox(query, D, computed, computed + D);
  const float* q_upper = query_box != nullptr ? query_box : computed;
  const float* q_lower = q_upper + D;
  const uint32_t n = (mc + st - 1) / st;
  for (uint32_t b = 0; b < boxes->count(); ++b) {
    const uint32_t k0 = (b * L + st - 1) / st, k1 = std::min(n - 1, (b * L + L - 1) / st);
    if (k0 > k1) continue;
    double gap = 0;
    for (int k = 0; k < D; ++k) {
      const double e = std::max({0.0, double(boxes->lower_of(b, k)) - q_upper[k],
                                 double(q_lower[k]) - boxes->upper_of(b, k)});
      gap += e * e;
    }
    sum += gap * double(k1 - k0 + 1);
  }
  return sum / double(n);
}

double BoxBoundJob::Run() const {
  if (group_bounds != nullptr) group_bounds->clear();
  if (boxes == nullptr || scratch == nullptr || boxes->segment == 0 ||
      boxes->count() != BoxCount(boxes->samples, boxes->segment)) {
    return 0;  // no boxes, or only the box of all samples (DecodeFeatureBoxes' whole_box_only)
  }
  const uint32_t st = std::max<uint32_t>(1, stride), L = boxes->segment;
  const uint32_t mq = uint32_t(query.size() / D), mc = boxes->samples, S = boxes->count();
  if (mq == 0 || mc == 0) return 0;
  // As the search: the shorter curve at every st-th sample, whole, against windows of the
  // longer one starting at any sample W <= max_start, its j-th compared sample being W + st * j.
  const bool clip_longer = mc >= mq;
  const uint32_t n = ((clip_longer ? mq : mc) + st - 1) / st;
  const double stop = limit * double(n) / (1.0 - kFloatMargin);  // in sums
  const uint32_t r = uint32_t(BandRadius(band, n));
  const uint32_t max_start = (clip_longer ? mc : mq) - 1 - st * (n - 1);
  const uint32_t GS = BoundGroupStarts(L);
  const uint32_t groups = max_start / GS + 1;  // window starts [g GS, g GS + GS - 1]
  const Grid grid{n,
                  r,
                  st,
                  L,
                  GS,
                  max_start,
                  groups,
                  (GS + st * std::min(n - 1, 2 * r)) / L + 2,
                  st > L ? 1 : L / st};
  BoxBoundScratch& s = *scratch;
  s.sums.assign(groups, 0.0);
  // Every group's partial sum only grows: once all reach the limit, so does the bound.
  const auto reached = [&](uint32_t step) {
    return step % 8 == 7 && *std::min_element(s.sums.begin(), s.sums.end()) >= stop;
  };
  // The windows' last start: a compared sample meets only the part of the other curve that the
  // windows' bands reach, and only that part gets distances.
  const uint32_t last_start = grid.starts(groups - 1).second;
  // Compared query sample i to clip boxes first .. first + count - 1.
  const auto query_row = [&](uint32_t i, uint32_t first, uint32_t count) {
    SquaredDistances<false>(&query[size_t(i) * st * D], 1, boxes->upper.data() + first,
                            boxes->lower.data() + first, S, count, &s);
    return s.distance.data();
  };
  if (!clip_longer) TransposeQuery(query, mq, &s.points);
  if (size_t(groups) * grid.width * grid.slots <= staircase_cells) {
    if (clip_longer) {
      if (!StaircaseSums(grid, stop, query_row, &s)) return limit;
    } else {
      // Row k: compared clip sample k, in its box c, to the query's runs of L samples: the
      // least distance of box c from a sample of the run, computed once per box for the runs
      // its rows reach.
      uint32_t cached = UINT32_MAX, cached_first = 0;
      const auto clip_row = [&](uint32_t k, uint32_t first, uint32_t count) {
        const uint32_t c = st * k / L;
        if (c != cached || first < cached_first ||
            first + count > cached_first + uint32_t(s.run_minima.size())) {
          const uint32_t k_last = std::min(n - 1, (c * L + L - 1) / st);  // box c's last row
          const uint32_t last_run = (last_start + grid.after(k_last)) / L;
          cached = c, cached_first = first;
          const uint32_t x0 = first * L, x1 = std::min(mq, (last_run + 1) * L);
          SquaredDistances<true>(s.points.data() + x0, mq, &boxes->upper[c], &boxes->lower[c], S,
                                 x1 - x0, &s);
          s.run_minima.resize(last_run - first + 1);
          for (uint32_t run = 0; run < s.run_minima.size(); ++run) {  // x0 starts a run
            float m = std::numeric_limits<float>::infinity();
            for (uint32_t x = run * L; x < std::min(x1 - x0, run * L + L); ++x) {
              m = std::min(m, s.distance[x]);
            }
            s.run_minima[run] = m;
          }
        }
        return s.run_minima.data() + (first - cached_first);
      };
      if (!StaircaseSums(grid, stop, clip_row, &s)) return limit;
    }
  } else if (clip_longer) {
    // Compared query sample i meets clip samples W + st * j, |i - j| <= r: the boxes over them.
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t before = grid.before(i), after = grid.after(i);
      const uint32_t first = before / L, count = (last_start + after) / L - first + 1;
      AddSlidingMinima(
          query_row(i, first, count), groups,
          [&](uint32_t g) {
            const auto [w0, w1] = grid.starts(g);
            return std::pair<uint32_t, uint32_t>{(w0 + before) / L - first,
                                                 (w1 + after) / L - first};
          },
          1.0, s.sums.data(), s.queue, count);
      if (reached(i)) return limit;
    }
  } else {
    // Compared clip samples st * k of box b meet query samples W + st * j, |k - j| <= r.
    for (uint32_t b = 0; b < S; ++b) {
      const uint32_t k0 = (b * L + st - 1) / st, k1 = std::min(n - 1, (b * L + L - 1) / st);
      if (k0 > k1) continue;  // no compared sample in this box
      const uint32_t before = grid.before(k0), after = grid.after(k1);
      const uint32_t count = last_start + after - before + 1;
      SquaredDistances<true>(s.points.data() + before, mq, &boxes->upper[b], &boxes->lower[b], S,
                             count, &s);  // the query samples box b reaches, to box b
      AddSlidingMinima(
          s.distance.data(), groups,
          [&](uint32_t g) {
            const auto [w0, w1] = grid.starts(g);
            return std::pair<uint32_t, uint32_t>{w0, w1 + after - before};
          },
          double(k1 - k0 + 1), s.sums.data(), s.queue, count);
      if (reached(b)) return limit;
    }
  }
  const auto bound = [&](double sum) { return sum / double(n) * (1.0 - kFloatMargin); };
  if (group_bounds != nullptr && clip_longer) {
    group_bounds->resize(groups);
    for (uint32_t g = 0; g < groups; ++g) (*group_bounds)[g] = bound(s.sums[g]);
  }
  return bound(*std::min_element(s.sums.begin(), s.sums.end()));
}

}  // namespace mocapdb::runtime
