#include "mocapdb/runtime/feature_bounds.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

#include "mocapdb/runtime/dtw.h"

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
#if defined(__SSE2__)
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
                        FeatureBoxes* out) {
  if (segment == 0 || bytes.size() != FeatureBoxesBytes(samples, segment)) return false;
  float lo[D], step[D];
  std::memcpy(lo, bytes.data(), sizeof lo);
  std::memcpy(step, bytes.data() + sizeof lo, sizeof step);
  const uint8_t* p = bytes.data() + sizeof lo + sizeof step;
  const uint32_t boxes = BoxCount(samples, segment);
  out->samples = samples;
  out->segment = segment;
  out->upper.resize(size_t(boxes) * D);
  out->lower.resize(size_t(boxes) * D);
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
  std::fill(std::begin(out->all_upper), std::end(out->all_upper), -kInf);
  std::fill(std::begin(out->all_lower), std::end(out->all_lower), kInf);
  for (uint32_t b = 0; b < boxes; ++b, p += 2 * D) {
    for (int k = 0; k < D; ++k) {
      if (p[k] > p[D + k]) return false;
      float& lower = out->lower[size_t(k) * boxes + b];
      float& upper = out->upper[size_t(k) * boxes + b];
      if (!(step[k] >= 0) || !std::isfinite(lo[k]) || !std::isfinite(step[k])) {
        lower = -kInf, upper = kInf;  // no bound on this dimension
        continue;
      }
      lower = Dequantize(lo[k], step[k], p[k]);
      upper = Dequantize(lo[k], step[k], p[D + k]);
      lower -= margin;
      upper += margin;
    }
    for (int k = 0; k < D; ++k) {
      out->all_upper[k] = std::max(out->all_upper[k], out->upper_of(b, k));
      out->all_lower[k] = std::min(out->all_lower[k], out->lower_of(b, k));
    }
  }
  return true;
}

double BoxBoundJob::Coarse() const {
  if (boxes == nullptr || boxes->segment == 0) return 0;
  const uint32_t st = std::max<uint32_t>(1, stride), L = boxes->segment;
  const uint32_t mq = uint32_t(query.size() / D), mc = boxes->samples;
  if (mq == 0 || mc == 0) return 0;
  double sum = 0;
  if (mc >= mq) {  // each compared query sample meets clip samples, inside the clip's box
    const uint32_t n = (mq + st - 1) / st;
    for (uint32_t i = 0; i < n; ++i) {
      sum += BoxDistance(&query[size_t(i) * st * D], boxes->all_upper, boxes->all_lower, D);
    }
    return sum / double(n);
  }
  // Each compared clip sample, in its box, meets query samples, inside the query's box: at
  // least the gap between the two boxes.
  float q_upper[D], q_lower[D];
  CurveBox(query, D, q_upper, q_lower);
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
  if (boxes == nullptr || scratch == nullptr || boxes->segment == 0) return 0;
  const uint32_t st = std::max<uint32_t>(1, stride), L = boxes->segment;
  const uint32_t mq = uint32_t(query.size() / D), mc = boxes->samples, S = boxes->count();
  if (mq == 0 || mc == 0) return 0;
  // As the search: the shorter curve at every st-th sample, whole, against windows of the
  // longer one starting at any sample W <= max_start, its j-th compared sample being W + st * j.
  const bool clip_longer = mc >= mq;
  const uint32_t n = ((clip_longer ? mq : mc) + st - 1) / st;
  const double stop = limit * double(n) / (1.0 - kFloatMargin);  // in sums
  // Every group's partial sum only grows: once all reach the limit, so does the bound.
  const auto reached = [&](uint32_t step) {
    return step % 8 == 7 && *std::min_element(scratch->sums.begin(), scratch->sums.end()) >= stop;
  };
  const uint32_t m_long = clip_longer ? mc : mq;
  const uint32_t r = uint32_t(BandRadius(band, n));
  const uint32_t max_start = m_long - 1 - st * (n - 1);
  const uint32_t groups = max_start / L + 1;  // window starts [g L, g L + L - 1]
  const auto starts = [&](uint32_t g) {
    return std::pair<uint32_t, uint32_t>{g * L, std::min(max_start, g * L + L - 1)};
  };
  BoxBoundScratch& s = *scratch;
  s.sums.assign(groups, 0.0);
  // The windows' last start: a compared sample meets only the part of the other curve that the
  // windows' bands reach, and only that part gets distances.
  const uint32_t last_start = starts(groups - 1).second;
  const uint32_t W = (L + st * std::min(n - 1, 2 * r)) / L + 2;  // a row's boxes in one group
  if (clip_longer && size_t(groups) * W <= staircase_cells) {
    // A window's path is a staircase through (compared query sample, box) cells, from the
    // window's first sample to its last, each cell at least the sample's distance to the box:
    // a DTW on the boxes, per group over the boxes its windows' bands reach. Boxes follow each
    // other without a gap when no box lies between two compared samples (st <= L). Else each
    // row is represented by the first sample it meets (the last row by the window's last), in
    // boxes that never decrease.
    const bool skips = st > L;
    constexpr double kInf = std::numeric_limits<double>::infinity();
    s.path.assign(size_t(groups) * W, kInf);
    s.next_path.assign(size_t(groups) * W, kInf);
    const auto reach = [&](uint32_t i, uint32_t g) {  // the boxes of row i in group g
      const auto [w0, w1] = starts(g);
      const uint32_t before = st * (i > r ? i - r : 0), after = st * std::min(n - 1, i + r);
      return std::pair<uint32_t, uint32_t>{(w0 + before) / L,
                                           (w1 + (skips && i == 0 ? 0 : after)) / L};
    };
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t before = st * (i > r ? i - r : 0), after = st * std::min(n - 1, i + r);
      const uint32_t first = before / L, count = (last_start + after) / L - first + 1;
      SquaredDistances<false>(&query[size_t(i) * st * D], 1, boxes->upper.data() + first,
                              boxes->lower.data() + first, S, count, &s);
      double least = kInf;
      for (uint32_t g = 0; g < groups; ++g) {
        const auto [lo, hi] = reach(i, g);
        const double* prev = &s.path[size_t(g) * W];
        double* cur = &s.next_path[size_t(g) * W];
        double left = kInf;
        if (i == 0) {
          const uint32_t start_hi = starts(g).second / L;  // a window's first box
          for (uint32_t b = lo; b <= hi; ++b) {
            cur[b - lo] = left = double(s.distance[b - first]) + (b <= start_hi ? 0.0 : left);
          }
        } else {
          const auto [plo, phi] = reach(i - 1, g);
          const auto up = [&](uint32_t b) { return b >= plo && b <= phi ? prev[b - plo] : kInf; };
          double running = kInf;
          uint32_t pb = plo;
          for (uint32_t b = lo; b <= hi; ++b) {
            double from;
            if (skips) {
              for (; pb <= std::min(b, phi); ++pb) running = std::min(running, prev[pb - plo]);
              from = running;
            } else {
              from = std::min({up(b), b > 0 ? up(b - 1) : kInf, left});
            }
            cur[b - lo] = left = double(s.distance[b - first]) + from;
          }
        }
        double row_min = kInf;
        for (uint32_t b = lo; b <= hi; ++b) row_min = std::min(row_min, cur[b - lo]);
        least = std::min(least, row_min);
      }
      std::swap(s.path, s.next_path);
      if (least >= stop) return limit;  // a row's least only grows
    }
    for (uint32_t g = 0; g < groups; ++g) {  // the paths that end in a window's last box
      const auto [w0, w1] = starts(g);
      const uint32_t lo = reach(n - 1, g).first;
      double end = kInf;
      for (uint32_t b = (w0 + st * (n - 1)) / L; b <= (w1 + st * (n - 1)) / L; ++b) {
        end = std::min(end, s.path[size_t(g) * W + (b - lo)]);
      }
      s.sums[g] = end;
    }
  } else if (clip_longer) {
    // Compared query sample i meets clip samples W + st * j, |i - j| <= r: the boxes over them.
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t before = st * (i > r ? i - r : 0), after = st * std::min(n - 1, i + r);
      const uint32_t first = before / L, count = (last_start + after) / L - first + 1;
      SquaredDistances<false>(&query[size_t(i) * st * D], 1, boxes->upper.data() + first,
                              boxes->lower.data() + first, S, count,
                              &s);  // query sample i to the boxes it reaches
      AddSlidingMinima(
          s.distance.data(), groups,
          [&](uint32_t g) {
            const auto [w0, w1] = starts(g);
            return std::pair<uint32_t, uint32_t>{(w0 + before) / L - first,
                                                 (w1 + after) / L - first};
          },
          1.0, s.sums.data(), s.queue, count);
      if (reached(i)) return limit;
    }
  } else {
    // Compared clip samples st * k of box b meet query samples W + st * j, |k - j| <= r.
    s.points.resize(size_t(mq) * D);  // the query, dimension by dimension
    for (uint32_t i = 0; i < mq; ++i) {
      for (int k = 0; k < D; ++k) s.points[size_t(k) * mq + i] = query[size_t(i) * D + k];
    }
    for (uint32_t b = 0; b < S; ++b) {
      const uint32_t k0 = (b * L + st - 1) / st, k1 = std::min(n - 1, (b * L + L - 1) / st);
      if (k0 > k1) continue;  // no compared sample in this box
      const uint32_t before = st * (k0 > r ? k0 - r : 0), after = st * std::min(n - 1, k1 + r);
      const uint32_t count = last_start + after - before + 1;
      SquaredDistances<true>(s.points.data() + before, mq, &boxes->upper[b], &boxes->lower[b], S,
                             count, &s);  // the query samples box b reaches, to box b
      AddSlidingMinima(
          s.distance.data(), groups,
          [&](uint32_t g) {
            const auto [w0, w1] = starts(g);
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
