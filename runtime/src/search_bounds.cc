// The stored feature bounds in the search (docs/search.md, "Stored bounds: candidates skipped
// without decoding"): each candidate's coarse bound, its banded bound when the heap asks for it.

#include <algorithm>

#include "mocapdb/runtime/search.h"
#include "search_internal.h"

namespace mocapdb::runtime {

using search_detail::Clock;
using search_detail::Ms;

bool Searcher::DecodeBoxes(uint32_t clip, const SearchOptions& options, uint32_t whole_box_from) {
  std::span<const uint8_t> bytes;
  uint32_t samples = 0;
  // The clip playing gets no bound: its cost is scaled by first_clip_factor.
  return int64_t(clip) != options.first_clip && db_.FeatureBoundsOf(clip, &bytes, &samples) &&
         DecodeFeatureBoxes(bytes, samples, db_.bound_segment(), &boxes_,
                            samples >= whole_box_from);
}

double Searcher::CandidateBound(std::span<const float> query_curve, uint32_t clip,
                                const SearchOptions& options, double limit,
                                std::vector<double>* groups) {
  const auto t0 = Clock::now();
  double bound = 0;
  if (groups != nullptr) groups->clear();
  if (DecodeBoxes(clip, options)) {
    bound = BoxBoundJob{query_curve,  &boxes_,         uint32_t(std::max(1, options.dtw_step)),
                        options.band, &bound_scratch_, limit,
                        groups}
                .Run();
    // A hair below (the bound's sums run in another order than DTW's), unless it stopped at the
    // limit: Run stops there only with its float margin, and lowering it could put it under the
    // threshold it reached, so that its candidate would be decoded for nothing.
    if (bound < limit) bound *= 1.0 - 1e-9;
  }
  bounds_ms_ += Ms(t0, Clock::now());
  return bound;
}

bool Searcher::BoundsApply(const SearchOptions& options) const {
  return options.use_bounds && feature_store_ == nullptr &&
         options.method != SearchMethod::kNoFilter && db_.bound_period() == reference_frame_time_;
}

bool Searcher::BoundCandidates(std::span<const float> query_curve, const SearchOptions& options) {
  bounds_ms_ = 0;
  // With at most K candidates every one is matched: no bound could skip any.
  if (!BoundsApply(options) || candidates_.size() <= size_t(std::max(0, options.top_k))) {
    return false;
  }
  const auto t0 = Clock::now();
  for (Candidate& cand : candidates_) {
    cand.bound = 0;
    // Where the clip is the longer curve, the coarse bound reads only the box of all samples.
    if (DecodeBoxes(cand.clip, options, uint32_t(query_curve.size() / kFeatureDims))) {
      BoxBoundJob job{query_curve, &boxes_, uint32_t(std::max(1, options.dtw_step)), options.band};
      job.query_box = query_box_;
      cand.bound = job.Coarse() * (1.0 - 1e-9);
    }
  }
  bounds_ms_ = Ms(t0, Clock::now());
  return true;
}

}  // namespace mocapdb::runtime
