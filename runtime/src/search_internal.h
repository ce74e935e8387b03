// What the search's sources share (search.cc, search_bounds.cc, search_parts.cc, query.cc): step
// timing, strided copies, the candidates' order and the query's check.
#pragma once

#include <chrono>
#include <cstdint>
#include <span>
#include <vector>

#include "mocapdb/runtime/motion_index.h"
#include "mocapdb/runtime/search.h"

namespace mocapdb::runtime::search_detail {

using Clock = std::chrono::steady_clock;
inline double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// Every stride-th frame of a curve (frames x kFeatureDims) from `phase` on, into *out.
inline std::span<const float> Strided(std::span<const float> curve, uint32_t stride, uint32_t phase,
                                      std::vector<float>* out) {
  out->clear();
  for (size_t f = phase; f < curve.size() / kFeatureDims; f += stride) {
    const auto frame = curve.subspan(f * kFeatureDims, kFeatureDims);
    out->insert(out->end(), frame.begin(), frame.end());
  }
  return *out;
}

// Lowest bound first, then clip: a total order (the candidates' heap).
inline bool ByBound(const Searcher::Candidate& a, const Searcher::Candidate& b) {
  return a.bound != b.bound ? a.bound < b.bound : a.clip < b.clip;
}

// A query with a NaN or an infinity in its features or its index is an error (query.cc).
Status CheckQueryFinite(const Query& query);

}  // namespace mocapdb::runtime::search_detail
