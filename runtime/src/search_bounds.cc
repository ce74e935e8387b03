// The stored feature bounds in the search (docs/search.md, "Stored bounds: candidates skipped
// without decoding"): each candidate's coarse bound, its banded bound when the heap asks for it.

#include <algorithm>
#include <limits>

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

void Searcher::RefineBound(std::span<const float> query_curve, const SearchOptions& options,
                           double threshold, double ratio, Candidate* cand) {
  // A clip matched in parts keeps its group bounds for MatchParts: each is a bound of its group
  // whatever the limit (BoxBoundJob::group_bounds), so they hold at any threshold.
  std::vector<double>* groups = nullptr;
  if (PartsSamples(cand->clip, query_curve.size() / kFeatureDims, options) > 0) {
    if (cand->groups < 0) {
      if (kept_used_ == kept_groups_.size()) kept_groups_.emplace_back();
      cand->groups = int32_t(kept_used_++);
    }
    groups = &kept_groups_[size_t(cand->groups)];
  }
  // The bound stops at the threshold (which only falls). Until K hits are in there is none, and
  // it stops at a guess at the K-th cost: the K-th least banded bound so far times the largest
  // ratio of cost to bound among the hits so far (at least 1.25, at most 3; 1.5 before the
  // first hit), or 1.25 times the candidate's bound if that is more, so that each computation
  // raises it. A bound stopped there is a lower bound still, computed again if it comes up.
  const bool no_cost = threshold == std::numeric_limits<double>::infinity();
  const bool guess = no_cost && least_bounds_.size() == size_t(options.top_k);
  const double factor = ratio > 0 ? std::clamp(ratio, 1.25, 3.0) : 1.5;
  const double limit =
      guess ? std::max(least_bounds_.front() * factor, cand->bound * 1.25 + 1e-300) : threshold;
  const double bound = CandidateBound(query_curve, cand->clip, options, limit, groups);
  if (bound < limit) {
    cand->bound = std::max(cand->bound, bound);
    cand->refined = true;
    if (no_cost) {  // the K least banded bounds so far, in a max-heap
      if (least_bounds_.size() < size_t(options.top_k)) {
        least_bounds_.push_back(cand->bound);
      } else if (cand->bound < least_bounds_.front()) {
        std::pop_heap(least_bounds_.begin(), least_bounds_.end());
        least_bounds_.back() = cand->bound;
      } else {
        return;
      }
      std::push_heap(least_bounds_.begin(), least_bounds_.end());
    }
  } else if (guess) {
    cand->bound = std::max(cand->bound, limit * (1.0 - 1e-9));  // a hair below, as a finished one
  } else {
    cand->bound = std::max(cand->bound, bound);  // at the threshold: never matched
    cand->refined = true;
  }
}

bool Searcher::BoundsApply(const SearchOptions& options) const {
  // On curves held in memory (a matcher's) a clip playing matched first already bounds every
  // other match from its first DTW, and the bounds cost more than they skip there (lookup_bench:
  // p50 0.12 against 0.08 ms); without one (where to go on after it) they pay (p99 1.5 against
  // 2.2 ms). Decoding, they always pay.
  return options.use_bounds && options.method != SearchMethod::kNoFilter &&
         db_.bound_period() == reference_frame_time_ &&
         (feature_store_ == nullptr || options.first_clip < 0);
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
