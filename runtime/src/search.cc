#include "mocapdb/runtime/search.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "search_internal.h"

namespace mocapdb::runtime {

using search_detail::ByBound;
using search_detail::CheckQueryFinite;
using search_detail::Clock;
using search_detail::Ms;
using search_detail::Strided;

namespace {

constexpr const char* kMethodNames[] = {"proposed", "nofilter", "nodtw", "nocompress"};

// Keeps the best `k` hits sorted by (dtw, clip); returns the cost a new hit must beat.
double Admit(std::vector<SearchHit>* hits, const SearchHit& hit, size_t k) {
  const auto better = [](const SearchHit& a, const SearchHit& b) {
    return a.dtw != b.dtw ? a.dtw < b.dtw : a.clip < b.clip;
  };
  if (hits->size() < k || better(hit, hits->back())) {
    if (hits->size() == k) hits->pop_back();
    hits->insert(std::upper_bound(hits->begin(), hits->end(), hit, better), hit);
  }
  return hits->size() < k ? std::numeric_limits<double>::infinity() : hits->back().dtw;
}

// The query's own frame time (0 in a Query means the database's reference rate).
double QueryFrameTime(const Query& query, double reference_frame_time) {
  return query.frame_time > 0 ? query.frame_time : reference_frame_time;
}

}  // namespace

const char* SearchMethodName(SearchMethod method) { return kMethodNames[static_cast<int>(method)]; }

bool ParseSearchMethod(const std::string& name, SearchMethod* method) {
  for (int i = 0; i < 4; ++i) {
    if (name == kMethodNames[i]) {
      *method = static_cast<SearchMethod>(i);
      return true;
    }
  }
  return false;
}

Status DecodedStore::Load(const Database& db, DecodedStore* out) {
  out->values_.clear();
  out->values_.resize(db.clips().size());
  for (uint32_t c = 0; c < db.clips().size(); ++c) {
    if (Status s = db.DecodeUncached(c, &out->values_[c]); !s.ok()) return s;
  }
  return Status::Ok();
}

size_t DecodedStore::bytes() const {
  size_t n = 0;
  for (const auto& v : values_) n += v.size() * sizeof(float);
  return n;
}

Status Searcher::Search(const Query& query, const SearchOptions& options,
                        std::vector<SearchHit>* hits, SearchStats* stats) {
  const auto t0 = Clock::now();
  *stats = SearchStats();
  hits->clear();
  if (options.top_k <= 0) return Status::Error("search: top K must be at least 1");
  if (!(options.max_cost > 0)) return Status::Error("search: the cost cap must be above 0");
  if (!ValidCostFactor(options.cost_factor)) {
    return Status::Error("search: the cost factor must be 0 (none) or finite and at least 1");
  }
  if (query.frame_count() < 2) return Status::Error("search: the query has fewer than 2 frames");
  if (Status s = CheckQueryFinite(query); !s.ok()) return s;
  const size_t clip_count = db_.clips().size();
  if (!options.eligible.empty() && options.eligible.size() != clip_count) {
    return Status::Error("search: the eligible-clip mask has " +
                         std::to_string(options.eligible.size()) + " entries, the database " +
                         std::to_string(clip_count) + " clips");
  }
  if (options.method == SearchMethod::kNoCompress &&
      (store_ == nullptr || store_->clip_count() != clip_count)) {
    return Status::Error("search: method nocompress needs the clips loaded (DecodedStore)");
  }
  const auto wanted = [&](uint32_t c) {
    return db_.indexed(c) && int64_t(c) != options.exclude_clip &&
           (options.eligible.empty() || options.eligible[c] != 0);
  };

  candidates_.clear();
  if (options.method == SearchMethod::kNoFilter) {
    for (uint32_t c = 0; c < clip_count; ++c) {
      if (wanted(c)) candidates_.push_back({c, std::numeric_limits<double>::quiet_NaN()});
    }
    stats->clips_passed = uint32_t(candidates_.size());
  } else {
    // Step 1: groups whose centre scores at least FilterThrLel1.
    const auto& groups = db_.groups();
    stats->groups = uint32_t(groups.size());
    const auto t1 = Clock::now();
    for (const DatabaseGroup& g : groups) {
      if (EigenDis(query.index, g.center) < options.group_threshold) continue;
      ++stats->groups_passed;
      // Step 2: the group's clips scoring at least FilterThrLel2.
      for (uint32_t c : g.members) {
        if (!wanted(c)) continue;
        ++stats->clips_scored;
        const double score = EigenDis(query.index, db_.clip_indexes()[c]);
        if (score >= options.clip_threshold) candidates_.push_back({c, score});
      }
    }
    const auto t2 = Clock::now();
    // The step-2 work was interleaved with step 1; split the time by the work done.
    const double work = double(stats->groups) + double(stats->clips_scored);
    const double total = Ms(t1, t2);
    stats->group_filter_ms = work > 0 ? total * double(stats->groups) / work : 0;
    stats->clip_filter_ms = total - stats->group_filter_ms;
    // Best scores first: likely matches come first and tighten the DTW threshold early.
    std::sort(candidates_.begin(), candidates_.end(), [](const Candidate& a, const Candidate& b) {
      return a.score != b.score ? a.score > b.score : a.clip < b.clip;
    });
    if (options.max_candidates > 0 && candidates_.size() > size_t(options.max_candidates)) {
      candidates_.resize(size_t(options.max_candidates));
    }
    stats->clips_passed = uint32_t(candidates_.size());
  }
  // The clip playing first, whatever the filters said of it: its cost bounds every later DTW.
  if (options.first_clip >= 0 && size_t(options.first_clip) < clip_count &&
      wanted(uint32_t(options.first_clip)) && options.method != SearchMethod::kNoDtw) {
    const auto first =
        std::find_if(candidates_.begin(), candidates_.end(),
                     [&](const Candidate& c) { return int64_t(c.clip) == options.first_clip; });
    if (first != candidates_.end()) {
      std::rotate(candidates_.begin(), first, first + 1);
    } else {
      const uint32_t c = uint32_t(options.first_clip);
      candidates_.insert(candidates_.begin(), {c, EigenDis(query.index, db_.clip_indexes()[c])});
    }
  }

  if (options.method == SearchMethod::kNoDtw) {
    for (const Candidate& c : candidates_) {
      if (hits->size() == size_t(options.top_k)) break;
      hits->push_back({c.clip, c.score, std::numeric_limits<double>::quiet_NaN(), 0,
                       db_.clips()[c.clip].frame_count});
    }
  } else if (Status s = MatchCandidates(query, options, hits, stats); !s.ok()) {
    return s;
  }
  stats->total_ms = Ms(t0, Clock::now());
  return Status::Ok();
}

Status Searcher::CandidateCurve(uint32_t clip_id, const SearchOptions& options, uint32_t step,
                                std::span<const float>* curve, const float** box,
                                SearchStats* stats) {
  if (feature_store_ != nullptr && options.method != SearchMethod::kNoCompress) {
    *curve = feature_store_->curve(clip_id);
    if (step > 1) *curve = Strided(*curve, step, 0, &features_);
    *box = feature_store_->box(clip_id);
    return Status::Ok();
  }
  const DatabaseClip& clip = db_.clips()[clip_id];
  const auto t0 = Clock::now();
  std::span<const float> values;
  if (options.method == SearchMethod::kNoCompress) {
    values = store_->values(clip_id);
  } else {
    if (Status s = db_.DecodedFeatureChannels(clip_id, &decoded_); !s.ok()) return s;
    values = *decoded_;
  }
  const auto t1 = Clock::now();
  const Skeleton& skeleton = db_.skeletons()[clip.skeleton];
  transforms_.resize(size_t(skeleton.joint_count()));
  if (Status s =
          SampledFeatures(skeleton, db_.feature_joints()[clip.skeleton], values, clip.frame_time,
                          reference_frame_time_, transforms_, &features_, step);
      !s.ok()) {
    return s.Prefixed(clip.name);
  }
  *curve = features_;
  CurveBox(features_, kFeatureDims, box_, box_ + kFeatureDims);
  *box = box_;
  stats->decode_ms += Ms(t0, t1);
  stats->features_ms += Ms(t1, Clock::now());
  return Status::Ok();
}

WindowMatch Searcher::MatchPhases(std::span<const float> shorter, std::span<const float> longer,
                                  const float* longer_box, uint32_t first_phase, int64_t hint,
                                  const SearchOptions& options, double threshold,
                                  SearchStats* stats, uint32_t* phase) {
  const uint32_t stride = uint32_t(std::max(1, options.dtw_step));
  const uint32_t samples = uint32_t(shorter.size() / kFeatureDims);
  WindowMatch best;
  if (threshold < std::numeric_limits<double>::infinity() &&
      BoxBound(shorter, longer_box, longer_box + kFeatureDims, kFeatureDims) >=
          threshold * double(samples)) {
    ++stats->dtw.pruned_clips;  // no window of it can enter the results
    return best;
  }
  for (uint32_t p = 0; p < stride; ++p) {
    DtwMatchJob match;
    match.hint = p == 0 ? hint : -1;
    match.shorter = shorter;
    match.longer = Strided(longer, stride, (first_phase + p) % stride, &longer_);
    match.dims = kFeatureDims;
    match.band = options.band;
    match.lb_keogh = options.lb_keogh;
    match.threshold = std::min(threshold, best.cost);
    match.scratch = &dtw_;
    match.counters = &stats->dtw;
    if (const WindowMatch m = match.Run(); m.found()) best = m, *phase = (first_phase + p) % stride;
  }
  return best;
}

Status Searcher::MatchCandidate(const Query& query, std::span<const float> query_curve,
                                const Candidate& cand, const SearchOptions& options,
                                std::vector<SearchHit>* hits, SearchStats* stats,
                                double* threshold) {
  const uint32_t stride = uint32_t(std::max(1, options.dtw_step));
  const DatabaseClip& clip = db_.clips()[cand.clip];
  // The shorter curve, at every stride-th frame, is matched whole against windows of the
  // longer one at every phase: a window may start at any frame (a stride of 2 halves the
  // frames compared, not the places a match can be). The clip has at least as many samples as
  // the query when its sample there is still one of its frames (samples never go back).
  const size_t query_samples = query_curve.size() / kFeatureDims;
  const bool clip_is_longer =
      query_samples == 0 || SampleFrame(uint32_t(query_samples - 1), reference_frame_time_,
                                        clip.frame_time) < clip.frame_count;
  WindowMatch best;
  uint32_t best_first = 0;  // the best window's first sample in the clip (clip_is_longer)
  PartsResult parts = PartsResult::kWhole;
  // The clip playing competes with its cost times first_clip_factor: its own limit is the
  // threshold before that factor.
  const bool biased = int64_t(cand.clip) == options.first_clip && options.first_clip_factor > 0;
  const double limit = biased ? *threshold / options.first_clip_factor : *threshold;
  if (clip_is_longer) {
    // A clip much longer than the query: matched part by part, only where windows can win.
    const std::vector<double>* known =
        cand.groups >= 0 && !kept_groups_[size_t(cand.groups)].empty()
            ? &kept_groups_[size_t(cand.groups)]
            : nullptr;
    if (Status s = MatchParts(query_curve, cand.clip, options, limit, known, &best, &best_first,
                              stats, &parts);
        !s.ok()) {
      return s;
    }
    if (parts == PartsResult::kBounded) {
      ++stats->clips_bounded;
      return Status::Ok();
    }
  }
  if (parts == PartsResult::kWhole) {
    // A shorter clip is compared at every stride-th sample only: only those get features.
    std::span<const float> curve;
    const float* box = nullptr;
    if (Status s =
            CandidateCurve(cand.clip, options, clip_is_longer ? 1 : stride, &curve, &box, stats);
        !s.ok()) {
      return s;
    }
    const auto t0 = Clock::now();
    // The expected window of the clip playing: its phase goes first, with it as the hint.
    int64_t hint = -1;
    uint32_t first_phase = 0;
    if (int64_t(cand.clip) == options.first_clip && options.first_clip_frame >= 0 &&
        clip_is_longer) {
      const int64_t end =
          std::llround(double(options.first_clip_frame) * clip.frame_time / reference_frame_time_);
      const int64_t start = end + 1 - int64_t(query_samples);
      if (start >= 0) first_phase = uint32_t(start % stride), hint = start / stride;
    }
    uint32_t phase = 0;
    best = clip_is_longer ? MatchPhases(Strided(query_curve, stride, 0, &shorter_), curve, box,
                                        first_phase, hint, options, limit, stats, &phase)
                          : MatchPhases(curve, query_curve, query_box_, first_phase, hint, options,
                                        limit, stats, &phase);
    best_first = phase + best.start * stride;
    stats->dtw_ms += Ms(t0, Clock::now());
  }
  ++stats->clips_matched;
  if (best.found()) {
    SearchHit hit{cand.clip, cand.score, best.cost, 0, clip.frame_count};
    if (clip_is_longer) {
      // The range is as long as the query, in the clip's frames: from the window's first sample
      // for the query's own duration (it used to end at the frame of the sample after the
      // window's last: 3 frames late for a clip at four times the reference rate, and a
      // matcher's frame, the last of the range, with it).
      const double duration =
          double(query.frame_count() - 1) * QueryFrameTime(query, reference_frame_time_);
      hit.start_frame = std::min(clip.frame_count,
                                 SampleFrame(best_first, reference_frame_time_, clip.frame_time));
      const double frames = std::round(duration / clip.frame_time);  // frame times are > 0
      hit.end_frame = uint32_t(
          std::min(double(clip.frame_count), double(hit.start_frame) + frames + 1));  // NaN: all
    }
    if (std::isnan(hit.score)) hit.score = EigenDis(query.index, db_.clip_indexes()[cand.clip]);
    if (int64_t(cand.clip) == options.first_clip) hit.dtw *= options.first_clip_factor;
    *threshold = std::min(std::nextafter(options.max_cost, std::numeric_limits<double>::infinity()),
                          Admit(hits, hit, size_t(options.top_k)));
    if (options.cost_factor > 0) {  // at most cost_factor times the best so far (it only falls)
      *threshold = std::min(*threshold, std::nextafter(hits->front().dtw * options.cost_factor,
                                                       std::numeric_limits<double>::infinity()));
    }
  }
  return Status::Ok();
}

Status Searcher::MatchCandidates(const Query& query, const SearchOptions& options,
                                 std::vector<SearchHit>* hits, SearchStats* stats) {
  kept_used_ = 0;
  // Pruning runs a rounding step above the caps; the hits are cut to them at the end.
  double threshold = std::nextafter(options.max_cost, std::numeric_limits<double>::infinity());
  // The query at the reference rate, as the candidates' curves are.
  if (Status s = ResampleCurve(query.features, QueryFrameTime(query, reference_frame_time_),
                               reference_frame_time_, &query_features_);
      !s.ok()) {
    return s;
  }
  const std::span<const float> query_curve = query_features_;
  CurveBox(query_curve, kFeatureDims, query_box_, query_box_ + kFeatureDims);
  const bool bounded = BoundCandidates(query_curve, options);
  if (!bounded) {  // in score order, all of them
    for (const Candidate& cand : candidates_) {
      if (Status s = MatchCandidate(query, query_curve, cand, options, hits, stats, &threshold);
          !s.ok()) {
        return s;
      }
    }
    candidates_.clear();
  }
  // Lowest bound first, from a heap: a candidate's banded bound is computed when its coarse bound
  // comes up (RefineBound), and it is matched when its banded bound comes up again. The
  // candidates are matched in the order of their banded bounds, as if all were computed first
  // (the first K too, so the K-th cost is low from the start); the ones whose coarse bound
  // reaches the final threshold never need theirs.
  least_bounds_.clear();
  double ratio = 0;  // the largest cost / bound of the hits so far, until K are in
  const auto after = [](const Candidate& a, const Candidate& b) { return ByBound(b, a); };
  const auto heap = candidates_.begin();
  std::make_heap(heap, candidates_.end(), after);
  while (heap != candidates_.end()) {
    std::pop_heap(heap, candidates_.end(), after);
    Candidate& top = candidates_.back();
    if (top.bound >= threshold) {
      // Neither this candidate nor any left can enter the results.
      stats->clips_bounded += uint32_t(candidates_.end() - heap);
      break;
    }
    if (!top.refined) {
      RefineBound(query_curve, options, threshold, ratio, &top);
      std::push_heap(heap, candidates_.end(), after);
      continue;
    }
    const Candidate cand = top;
    candidates_.pop_back();
    if (Status s = MatchCandidate(query, query_curve, cand, options, hits, stats, &threshold);
        !s.ok()) {
      return s;
    }
    if (threshold == std::numeric_limits<double>::infinity() && cand.bound > 0) {
      for (const SearchHit& h : *hits) {
        if (h.clip == cand.clip) ratio = std::max(ratio, h.dtw / cand.bound);
      }
    }
  }
  decoded_.reset();  // the cache decides what stays decoded
  stats->bounds_ms = bounds_ms_;
  // Below max_cost, and at most cost_factor times the best (hits admitted before it was known).
  const double cap = options.cost_factor > 0 && !hits->empty()
                         ? hits->front().dtw * options.cost_factor
                         : std::numeric_limits<double>::infinity();
  while (!hits->empty() && (hits->back().dtw >= options.max_cost || hits->back().dtw > cap)) {
    hits->pop_back();
  }
  return Status::Ok();
}

Status FeatureStore::Build(const Database& db, FeatureStore* out) {
  out->period_ = ReferenceFrameTime(db);
  out->curves_.assign(db.clips().size(), {});
  out->boxes_.assign(db.clips().size() * 2 * kFeatureDims, 0.0f);
  std::vector<float> values;
  std::vector<FeatureLanes> scratch;
  for (uint32_t c = 0; c < db.clips().size(); ++c) {
    const DatabaseClip& clip = db.clips()[c];
    if (!db.indexed(c)) continue;  // never searched: no curve
    if (Status s = db.DecodeUncached(c, &values, /*lead_only=*/true); !s.ok()) return s;
    const Skeleton& skeleton = db.skeletons()[clip.skeleton];
    scratch.resize(size_t(skeleton.joint_count()));
    if (Status s = SampledFeatures(skeleton, db.feature_joints()[clip.skeleton], values,
                                   clip.frame_time, out->period_, scratch, &out->curves_[c]);
        !s.ok()) {
      return s.Prefixed(clip.name);
    }
    float* box = &out->boxes_[size_t(c) * 2 * kFeatureDims];
    CurveBox(out->curves_[c], kFeatureDims, box, box + kFeatureDims);
  }
  return Status::Ok();
}

size_t FeatureStore::bytes() const {
  size_t n = boxes_.size() * sizeof(float);
  for (const auto& c : curves_) n += c.size() * sizeof(float);
  return n;
}

}  // namespace mocapdb::runtime
