#include "mocapdb/runtime/dtw.h"

#include <algorithm>
#include <cmath>

#include "simd.h"

namespace mocapdb::runtime {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// upper/lower[p] = max/min of x over frames [p - r, p + r] (clipped), per dimension, in O(n)
// with a monotone queue (Lemire's streaming min-max). `queue` is scratch of n entries.
void Envelope(const float* x, uint32_t n, int dims, int r, float* upper, float* lower,
              std::vector<uint32_t>& queue) {
  queue.resize(n);
  for (int k = 0; k < dims; ++k) {
    for (int side = 0; side < 2; ++side) {
      float* out = side == 0 ? upper : lower;
      // side 0 keeps a decreasing queue (front = max), side 1 an increasing one (front = min).
      const auto dominated = [&](uint32_t older, uint32_t newer) {
        const float a = x[size_t(older) * dims + k], b = x[size_t(newer) * dims + k];
        return side == 0 ? a <= b : a >= b;
      };
      size_t head = 0, tail = 0;
      uint32_t next = 0;
      for (uint32_t p = 0; p < n; ++p) {
        const uint32_t hi = std::min<uint32_t>(n - 1, p + uint32_t(r));
        for (; next <= hi; ++next) {
          while (tail > head && dominated(queue[tail - 1], next)) --tail;
          queue[tail++] = next;
        }
        while (int64_t(queue[head]) < int64_t(p) - r) ++head;
        out[size_t(p) * dims + k] = x[size_t(queue[head]) * dims + k];
      }
    }
  }
}

// LB_Keogh terms of `x` (n frames) against an envelope, with their sum; stops early (returning
// the partial sum, which is then already >= limit) when the sum reaches `limit`.
template <int kDims>
double KeoghTerms(const float* x, uint32_t n, const float* upper, const float* lower, int dims,
                  double limit, double* terms) {
  double sum = 0;
  for (uint32_t i = 0; i < n; ++i) {
    const size_t o = size_t(i) * dims;
    terms[i] = detail::BoxDistanceT<kDims>(x + o, upper + o, lower + o, dims);
    sum += terms[i];
    if (sum >= limit) return sum;
  }
  return sum;
}

void Cumulate(const double* terms, uint32_t n, double* cumulative) {
  cumulative[n] = 0;
  for (uint32_t i = n; i-- > 0;) cumulative[i] = cumulative[i + 1] + terms[i];
}

// Frame distances between the short curve's frames (rows) and the long curve's (columns), kept
// across the windows of one match: window `start` compares row i with columns start + [i - r,
// i + r], so the next window needs one new column per row, not 2r + 1. Each row keeps the last
// `mask + 1` columns it computed (a ring, at least 2r + 8 wide) and `next[i]`, the column after
// them. Windows must come in non-decreasing order of start between Reset calls. Without `keep`
// (rings of every row would exceed kRingBudget) one ring serves every row, filled afresh.
// A row's first kRingMirror entries are repeated after its end, so that the columns of
// consecutive windows, `(c & mask) + g`, are contiguous in memory for g < kRingMirror.
constexpr size_t kRingBudget = size_t{1} << 20;  // doubles: 8 MB of scratch at most
constexpr uint32_t kRingMirror = 8;
struct DistanceRings {
  double* ring;
  uint32_t* next;
  uint32_t mask;
  bool keep;
  size_t Stride() const { return size_t(mask) + 1 + kRingMirror; }
  void Reset(uint32_t n) const { std::fill(next, next + n, 0u); }
  // Row i's distances to columns [from, to); returns the ring of row i (index column & mask).
  template <int kDims>
  const double* Row(const float* a, const float* longer, int dims, uint32_t i, uint32_t from,
                    uint32_t to) const {
    double* row = keep ? ring + size_t(i) * Stride() : ring;
    // Columns before `from` are never asked for again; those from next[i] on are new.
    uint32_t c = keep ? std::max(next[i], from) : from;
    const float* ai = a + size_t(i) * dims;
    for (; c < to; ++c) {
      const uint32_t at = c & mask;
      row[at] = detail::FrameDistanceT<kDims>(ai, longer + size_t(c) * dims, dims);
      if (at < kRingMirror) row[at + mask + 1] = row[at];
    }
    next[i] = std::max(next[i], to);
    return row;
  }
};

// Banded DTW of a (n frames) and the window of `longer` at `start` (n frames), abandoned (kInf)
// as soon as a row's minimum plus the bound on the rows still to come (per row: `rows_left`, per
// column: `columns_left`) reaches `limit`. Rows are a's frames; row0/row1 have n + 1 entries.
template <int kDims>
double AbandoningDtw(const float* a, const float* longer, uint32_t start, uint32_t n, int dims,
                     int r, double limit, const double* rows_left, const double* columns_left,
                     const DistanceRings& rings, double* prev, double* cur) {
  std::fill(prev, prev + n + 1, kInf);
  std::fill(cur, cur + n + 1, kInf);
  prev[0] = 0;  // the path starts at (0, 0)
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t lo = i > uint32_t(r) ? i - uint32_t(r) : 0;
    const uint32_t hi = std::min<uint32_t>(n - 1, i + uint32_t(r));
    const double* d = rings.Row<kDims>(a, longer, dims, i, start + lo, start + hi + 1);
    cur[lo] = kInf;  // column lo - 1 is outside the band
    double row_min = kInf;
    double left = kInf;  // cur[j], kept in a register: it is the loop's dependency chain
    for (uint32_t j = lo; j <= hi; ++j) {
      left = d[(start + j) & rings.mask] + std::min(std::min(prev[j + 1], prev[j]), left);
      cur[j + 1] = left;
      row_min = std::min(row_min, left);
    }
    if (i == 0) prev[0] = kInf;
    const uint32_t next_column = std::min<uint32_t>(n, i + uint32_t(r) + 1);
    if (row_min + std::max(rows_left[i + 1], columns_left[next_column]) >= limit) return kInf;
    std::swap(prev, cur);
  }
  return prev[n];
}

// The N windows at `start`, `start + 1`, ... at once, without row or column bounds (LB_Keogh
// off): their cells are independent, so the N dependency chains (each cell waits on its left
// neighbour's add and min) interleave. Each window is abandoned on its own rows, exactly as
// AbandoningDtw would abandon it; the group stops when all are. `rows` holds 2 (n + 1) N
// entries: the previous and the current row, the N windows' cells of a column side by side, so
// that with SSE2 two windows take one instruction (the same IEEE operations in the same order:
// the same costs, bit for bit).
template <int kDims, int N>
void AbandoningDtwGroup(const float* a, const float* longer, uint32_t start, uint32_t n, int dims,
                        int r, double limit, const DistanceRings& rings, double* rows,
                        double cost[N]) {
  static_assert(N % 2 == 0 && N <= int(kRingMirror), "pairs of windows, within the mirror");
  double* prev = rows;
  double* cur = rows + size_t(n + 1) * N;
  std::fill(rows, rows + 2 * size_t(n + 1) * N, kInf);
  std::fill_n(prev, N, 0.0);
  unsigned alive = (1u << N) - 1;
  for (uint32_t i = 0; i < n && alive != 0; ++i) {
    const uint32_t lo = i > uint32_t(r) ? i - uint32_t(r) : 0;
    const uint32_t hi = std::min<uint32_t>(n - 1, i + uint32_t(r));
    const double* d = rings.Row<kDims>(a, longer, dims, i, start + lo, start + hi + N);
    std::fill_n(cur + size_t(lo) * N, N, kInf);
    unsigned below = 0;  // the windows whose row minimum is below the limit
#if defined(MOCAPDB_SSE2)
    // std::min(x, y) is y < x ? y : x, which is _mm_min_pd(y, x): the same result for NaNs too.
    constexpr int P = N / 2;
    __m128d left[P], row_min[P], diag[P];
    for (int p = 0; p < P; ++p) {
      left[p] = row_min[p] = _mm_set1_pd(kInf);
      diag[p] = _mm_loadu_pd(prev + size_t(lo) * N + 2 * p);
    }
    for (uint32_t j = lo; j <= hi; ++j) {
      const double* dj = d + ((start + j) & rings.mask);  // window g's column is dj[g]
      const double* up_row = prev + size_t(j + 1) * N;
      double* out = cur + size_t(j + 1) * N;
      for (int p = 0; p < P; ++p) {
        const __m128d up = _mm_loadu_pd(up_row + 2 * p);
        const __m128d best = _mm_min_pd(left[p], _mm_min_pd(diag[p], up));
        left[p] = _mm_add_pd(_mm_loadu_pd(dj + 2 * p), best);
        _mm_storeu_pd(out + 2 * p, left[p]);
        row_min[p] = _mm_min_pd(left[p], row_min[p]);
        diag[p] = up;
      }
    }
    const __m128d bound = _mm_set1_pd(limit);
    for (int p = 0; p < P; ++p) {
      below |= unsigned(_mm_movemask_pd(_mm_cmplt_pd(row_min[p], bound))) << (2 * p);
    }
#else
    double left[N], row_min[N];
    std::fill_n(left, N, kInf);
    std::fill_n(row_min, N, kInf);
    for (uint32_t j = lo; j <= hi; ++j) {
      const double* dj = d + ((start + j) & rings.mask);
      for (int g = 0; g < N; ++g) {
        left[g] = dj[g] + std::min(std::min(prev[(j + 1) * N + g], prev[j * N + g]), left[g]);
        cur[(j + 1) * N + g] = left[g];
        row_min[g] = std::min(row_min[g], left[g]);
      }
    }
    for (int g = 0; g < N; ++g) below |= unsigned(row_min[g] < limit) << g;
#endif
    if (i == 0) std::fill_n(prev, N, kInf);
    alive &= below;
    std::swap(prev, cur);
  }
  for (int g = 0; g < N; ++g) cost[g] = (alive >> g) & 1 ? prev[size_t(n) * N + g] : kInf;
}

}  // namespace

int BandRadius(double fraction, uint32_t length) {
  if (length == 0) return 0;
  if (!(fraction < 1.0)) return int(length - 1);
  const double r = std::ceil(std::max(0.0, fraction) * double(length));
  return int(std::min<double>(r, double(length - 1)));
}

namespace {

template <int kDims>
WindowMatch MatchWindows(const DtwMatchJob& job) {
  const auto& [shorter, longer, dims, band, threshold, scratch, counters, hint, lb_keogh] = job;
  WindowMatch best;
  const uint32_t n = static_cast<uint32_t>(shorter.size() / size_t(dims));
  const uint32_t m = static_cast<uint32_t>(longer.size() / size_t(dims));
  if (n == 0 || m < n) return best;
  const int r = BandRadius(band, n);
  DtwScratch& s = *scratch;
  const size_t long_values = size_t(m) * dims, short_values = size_t(n) * dims;
  s.upper.resize(long_values + short_values);
  s.lower.resize(long_values + short_values);
  for (auto* row : {&s.row0, &s.row1}) row->resize(n + 1);
  s.group_rows.resize(size_t(16) * (n + 1));
  s.terms.resize(n);
  s.cumulative_short.resize(n + 1);
  s.cumulative_long.resize(n + 1);
  uint32_t ring_width = 1;
  while (ring_width < 2 * uint32_t(r) + 8) ring_width *= 2;  // eight windows' columns of a row
  const bool keep = size_t(n) * (ring_width + kRingMirror) <= kRingBudget;
  s.ring.resize((keep ? size_t(n) : 1) * (ring_width + kRingMirror));
  s.ring_next.resize(n);
  const DistanceRings rings{s.ring.data(), s.ring_next.data(), ring_width - 1, keep};
  rings.Reset(n);
  std::vector<uint32_t>& queue = s.queue;
  const float* a = shorter.data();
  float* upper_long = s.upper.data();
  float* lower_long = s.lower.data();
  float* upper_short = upper_long + long_values;
  float* lower_short = lower_long + long_values;
  bool envelopes = false;  // computed when a window first passes LB_Kim (often none does)

  DtwCounters local;
  DtwCounters& c = counters != nullptr ? *counters : local;
  double limit = threshold * double(n);  // in sums, not per frame
  // The hinted window first, whole: where the caller expects the match (the frame playing), its
  // cost bounds all the others from the start.
  const bool hinted = hint >= 0 && uint32_t(hint) + n <= m;
  std::fill(s.cumulative_short.begin(), s.cumulative_short.end(), 0.0);
  std::fill(s.cumulative_long.begin(), s.cumulative_long.end(), 0.0);
  if (hinted) {
    ++c.windows;
    const double cost = AbandoningDtw<kDims>(a, longer.data(), uint32_t(hint), n, dims, r, limit,
                                             s.cumulative_short.data(), s.cumulative_long.data(),
                                             rings, s.row0.data(), s.row1.data());
    rings.Reset(n);  // the windows below start from 0 again
    if (cost < limit) {
      ++c.completed;
      limit = cost;
      best = {cost / double(n), uint32_t(hint), n};
    } else {
      ++c.abandoned;
    }
  }
  // LB_Kim: every path holds the first and the last cell (one cell if n == 1); the first alone
  // often decides.
  const auto kim_of = [&, b = longer.data(), d = dims](uint32_t start) {
    const float* w = b + size_t(start) * d;
    const size_t last = size_t(n - 1) * d;
    double kim = detail::FrameDistanceT<kDims>(a, w, d);
    if (kim < limit && n > 1) kim += detail::FrameDistanceT<kDims>(a + last, w + last, d);
    return kim;
  };
  for (uint32_t start = 0; start + n <= m; ++start) {
    if (hinted && start == uint32_t(hint)) continue;
    ++c.windows;
    const float* w = longer.data() + size_t(start) * dims;
    if (kim_of(start) >= limit) {
      ++c.pruned_kim;
      continue;
    }
    if (lb_keogh) {
      if (!envelopes) {
        Envelope(longer.data(), m, dims, r, upper_long, lower_long, queue);
        Envelope(a, n, dims, r, upper_short, lower_short, queue);
        envelopes = true;
      }
      // LB_Keogh, window against the short curve's envelope: one term per column.
      if (KeoghTerms<kDims>(w, n, upper_short, lower_short, dims, limit, s.terms.data()) >= limit) {
        ++c.pruned_keogh;
        continue;
      }
      Cumulate(s.terms.data(), n, s.cumulative_long.data());
      // LB_Keogh, short curve against the long curve's envelope: one term per row.
      const size_t o = size_t(start) * dims;
      if (KeoghTerms<kDims>(a, n, upper_long + o, lower_long + o, dims, limit, s.terms.data()) >=
          limit) {
        ++c.pruned_keogh;
        continue;
      }
      Cumulate(s.terms.data(), n, s.cumulative_short.data());
    }  // else the bounds of the rows and columns left stay 0: the DTW abandons on its rows alone
    const auto record = [&](uint32_t window, double cost) {
      if (cost >= limit) {
        ++c.abandoned;
        return;
      }
      ++c.completed;
      limit = cost;
      best = {cost / double(n), window, n};
    };
    // The next windows too, as many of the next seven as pass LB_Kim in a row (against the limit
    // before this one's cost, which can only be higher: more work at worst, the same best
    // window): eight, four or two at once. The ring must hold all their columns of a row.
    uint32_t more = 0;
    while (!lb_keogh && more < 7 && rings.mask + 1 >= 2 * uint32_t(r) + 2 + more &&
           start + more + 1 + n <= m && !(hinted && start + more + 1 == uint32_t(hint)) &&
           kim_of(start + more + 1) < limit) {
      ++more;
    }
    if (more >= 1) {
      const int group = more == 7 ? 8 : more >= 3 ? 4 : 2;
      c.windows += uint64_t(group - 1);
      double cost[8];
      if (group == 8) {
        AbandoningDtwGroup<kDims, 8>(a, longer.data(), start, n, dims, r, limit, rings,
                                     s.group_rows.data(), cost);
      } else if (group == 4) {
        AbandoningDtwGroup<kDims, 4>(a, longer.data(), start, n, dims, r, limit, rings,
                                     s.group_rows.data(), cost);
      } else {
        AbandoningDtwGroup<kDims, 2>(a, longer.data(), start, n, dims, r, limit, rings,
                                     s.group_rows.data(), cost);
      }
      for (int g = 0; g < group; ++g) record(start + uint32_t(g), cost[g]);
      start += uint32_t(group - 1);
      continue;
    }
    record(start, AbandoningDtw<kDims>(a, longer.data(), start, n, dims, r, limit,
                                       s.cumulative_short.data(), s.cumulative_long.data(), rings,
                                       s.row0.data(), s.row1.data()));
  }
  return best;
}

}  // namespace

WindowMatch DtwMatchJob::Run() const {
  if (dims <= 0 || scratch == nullptr) return {};
  // The search's feature curves have 15 dimensions (motion_index.h): that count compiled in.
  return dims == 15 ? MatchWindows<15>(*this) : MatchWindows<0>(*this);
}

void CurveBox(std::span<const float> curve, int dims, float* upper, float* lower) {
  for (int k = 0; k < dims; ++k) {
    upper[k] = -std::numeric_limits<float>::infinity();
    lower[k] = std::numeric_limits<float>::infinity();
  }
  for (size_t i = 0; i + size_t(dims) <= curve.size(); i += size_t(dims)) {
    for (int k = 0; k < dims; ++k) {
      upper[k] = std::max(upper[k], curve[i + size_t(k)]);
      lower[k] = std::min(lower[k], curve[i + size_t(k)]);
    }
  }
}

namespace {
template <int kDims>
double BoxBoundT(std::span<const float> shorter, const float* upper, const float* lower, int dims,
                 uint32_t step) {
  double sum = 0;
  const size_t stride = size_t(dims) * std::max<uint32_t>(1, step);
  for (size_t i = 0; i + size_t(dims) <= shorter.size(); i += stride) {
    sum += detail::BoxDistanceT<kDims>(&shorter[i], upper, lower, dims);
  }
  return sum;
}
}  // namespace

double BoxBound(std::span<const float> shorter, const float* upper, const float* lower, int dims,
                uint32_t step) {
  // The search's 15 features with the count known at compile time: the same sums, unrolled.
  return dims == 15 ? BoxBoundT<15>(shorter, upper, lower, dims, step)
                    : BoxBoundT<0>(shorter, upper, lower, dims, step);
}

double DtwCost(std::span<const float> a, std::span<const float> b, int dims, int radius) {
  const size_t n = a.size() / size_t(dims);
  if (n == 0 || b.size() != a.size()) return kInf;
  std::vector<double> d((n + 1) * (n + 1), kInf);
  const auto at = [&](size_t i, size_t j) -> double& { return d[i * (n + 1) + j]; };
  at(0, 0) = 0;
  for (size_t i = 1; i <= n; ++i) {
    for (size_t j = 1; j <= n; ++j) {
      if ((i > j ? i - j : j - i) > size_t(radius)) continue;
      const double step = std::min({at(i - 1, j), at(i, j - 1), at(i - 1, j - 1)});
      at(i, j) = FrameDistance(&a[(i - 1) * dims], &b[(j - 1) * dims], dims) + step;
    }
  }
  return at(n, n);
}

}  // namespace mocapdb::runtime
