// Long candidates matched in parts (docs/search.md, "Long candidates: matched in parts"): a short
// query against a long take decodes and matches only where a window can still win.

#include <algorithm>
#include <limits>

#include "mocapdb/runtime/search.h"
#include "search_internal.h"

namespace mocapdb::runtime {

using search_detail::Clock;
using search_detail::Ms;
using search_detail::Strided;

namespace {
// Calls f(b, e) for every run [b, e) of entries in [begin, end) that are not done yet, marking
// them done first: the restart blocks, or the samples, that a part still needs.
template <typename F>
Status ForEachMissingRun(std::vector<uint8_t>* done, uint32_t begin, uint32_t end, F f) {
  for (uint32_t b = begin; b < end;) {
    if ((*done)[b]) {
      ++b;
      continue;
    }
    uint32_t e = b;
    while (e < end && !(*done)[e]) (*done)[e++] = 1;
    if (Status s = f(b, e); !s.ok()) return s;
    b = e;
  }
  return Status::Ok();
}
}  // namespace

Status Searcher::PartCurve(uint32_t clip_id, const SearchOptions& options, SampleSpan part,
                           std::span<const float>* curve, SearchStats* stats) {
  const DatabaseClip& clip = db_.clips()[clip_id];
  const Skeleton& skeleton = db_.skeletons()[clip.skeleton];
  const size_t channels = size_t(skeleton.channel_count());
  const auto t0 = Clock::now();
  std::span<const float> values;
  if (options.method == SearchMethod::kNoCompress) {
    values = store_->values(clip_id);
  } else {
    // The restart blocks that hold the part's frames, those not decoded yet in runs.
    const uint32_t block = std::max<uint32_t>(1, db_.parameters().codec.block_frames());
    const uint32_t first = SampleFrame(part.begin, reference_frame_time_, clip.frame_time);
    const uint32_t last = std::min(
        clip.frame_count - 1, SampleFrame(part.end - 1, reference_frame_time_, clip.frame_time));
    if (Status s = ForEachMissingRun(
            &block_done_, first / block, last / block + 1,
            [&](uint32_t b, uint32_t e) {
              const uint32_t f0 = b * block, f1 = std::min(clip.frame_count, e * block);
              return db_.DecodeFeatureFrames(
                  clip_id, f0, f1 - f0,
                  std::span<float>(part_values_.get(), part_values_size_)
                      .subspan(size_t{f0} * channels, size_t{f1 - f0} * channels));
            });
        !s.ok()) {
      return s;
    }
    values = std::span<const float>(part_values_.get(), size_t{clip.frame_count} * channels);
  }
  const auto t1 = Clock::now();
  // The part's samples that have no features yet, in runs.
  transforms_.resize(size_t(skeleton.joint_count()));
  if (Status s = ForEachMissingRun(
          &sample_done_, part.begin, part.end,
          [&](uint32_t k, uint32_t e) {
            if (Status f = SampledFeatures(skeleton, db_.feature_joints()[clip.skeleton], values,
                                           clip.frame_time, reference_frame_time_, transforms_,
                                           &features_, 1, {k, e});
                !f.ok()) {
              return f.Prefixed(clip.name);
            }
            if (features_.size() != size_t{e - k} * kFeatureDims) {
              return Status::Error(clip.name +
                                   ": its stored bounds do not fit its frames (damaged)");
            }
            std::copy(features_.begin(), features_.end(),
                      part_features_.begin() + long(size_t{k} * kFeatureDims));
            return Status::Ok();
          });
      !s.ok()) {
    return s;
  }
  *curve =
      std::span<const float>(part_features_)
          .subspan(size_t{part.begin} * kFeatureDims, size_t{part.end - part.begin} * kFeatureDims);
  stats->decode_ms += Ms(t0, t1);
  stats->features_ms += Ms(t1, Clock::now());
  return Status::Ok();
}

uint32_t Searcher::PartsSamples(uint32_t clip, size_t query_samples,
                                const SearchOptions& options) const {
  const uint32_t stride = uint32_t(std::max(1, options.dtw_step));
  const uint32_t n = uint32_t((query_samples + stride - 1) / stride);
  std::span<const uint8_t> bytes;
  uint32_t samples = 0;
  // The clip playing gets no bound (DecodeBoxes), so it is matched whole; so are curves held in
  // memory (a FeatureStore), which have nothing to decode.
  if (n == 0 || !options.decode_parts || !BoundsApply(options) || feature_store_ != nullptr ||
      int64_t(clip) == options.first_clip || !db_.FeatureBoundsOf(clip, &bytes, &samples)) {
    return 0;
  }
  const uint32_t span = stride * (n - 1) + 1;  // the samples one window compares with
  return samples >= kPartsFrom * span ? samples : 0;
}

Status Searcher::MatchParts(std::span<const float> query_curve, uint32_t clip_id,
                            const SearchOptions& options, double threshold,
                            const std::vector<double>* known_groups, WindowMatch* best,
                            uint32_t* best_first, SearchStats* stats, PartsResult* result) {
  *result = PartsResult::kWhole;
  const uint32_t stride = uint32_t(std::max(1, options.dtw_step));
  const uint32_t n = uint32_t((query_curve.size() / kFeatureDims + stride - 1) / stride);
  const uint32_t span = stride * (n - 1) + 1;  // the samples one window compares with
  const uint32_t samples = PartsSamples(clip_id, query_curve.size() / kFeatureDims, options);
  if (samples == 0) return Status::Ok();
  const auto t0 = Clock::now();
  double bound = 0;
  if (known_groups != nullptr) {
    // The candidate's banded bound kept them: at its threshold, so at this lower one too.
    group_bounds_.assign(known_groups->begin(), known_groups->end());
    bound = *std::min_element(group_bounds_.begin(), group_bounds_.end());
  } else {
    if (!DecodeBoxes(clip_id, options)) return Status::Ok();
    // Abandoned at the threshold: the groups that reach it are never matched, and where all do
    // (it may have fallen since the candidate's bound was taken) nothing is decoded.
    bound = BoxBoundJob{query_curve,     &boxes_,   stride,        options.band,
                        &bound_scratch_, threshold, &group_bounds_}
                .Run();
  }
  bounds_ms_ += Ms(t0, Clock::now());
  if (threshold < std::numeric_limits<double>::infinity() && bound >= threshold) {
    *result = PartsResult::kBounded;
    return Status::Ok();
  }
  // Groups of GS window starts, as the bound took them.
  const uint32_t GS = BoundGroupStarts(db_.bound_segment());
  const uint32_t max_start = samples - span;
  const uint32_t groups = uint32_t(group_bounds_.size());
  if (groups != max_start / GS + 1) return Status::Ok();  // not the layout the parts assume
  *result = PartsResult::kMatched;
  ++stats->clips_partial;
  const DatabaseClip& clip = db_.clips()[clip_id];
  const size_t channels = size_t(db_.skeletons()[clip.skeleton].channel_count());
  const uint32_t block = std::max<uint32_t>(1, db_.parameters().codec.block_frames());
  // What is decoded and computed is kept while the clip is matched: parts that meet share it.
  // Grown, never shrunk; block_done_ says which frames hold values.
  if (part_values_size_ < size_t{clip.frame_count} * channels) {
    part_values_.reset();
    part_values_size_ = size_t{clip.frame_count} * channels;
    part_values_.reset(new float[part_values_size_]);
  }
  part_features_.resize(size_t{samples} * kFeatureDims);
  block_done_.assign((clip.frame_count + block - 1) / block, 0);
  sample_done_.assign(samples, 0);
  // Groups lowest bound first; a part is a group and the uncovered ones after it, up to about
  // two windows' worth of starts.
  group_order_.resize(groups);
  for (uint32_t g = 0; g < groups; ++g) group_order_[g] = g;
  std::sort(group_order_.begin(), group_order_.end(), [&](uint32_t a, uint32_t b) {
    return group_bounds_[a] != group_bounds_[b] ? group_bounds_[a] < group_bounds_[b] : a < b;
  });
  covered_.assign(groups, 0);
  const uint32_t per_part = std::max<uint32_t>(1, (2 * span + GS - 1) / GS);
  const std::span<const float> shorter = Strided(query_curve, stride, 0, &shorter_);
  for (const uint32_t g : group_order_) {
    // A hair below, as CandidateBound's: the bound's sums run in another order than DTW's.
    const double limit = std::min(threshold, best->cost);
    if (!(group_bounds_[g] * (1.0 - 1e-9) < limit)) break;  // nor any group after it
    if (covered_[g]) continue;
    uint32_t end = g;
    for (; end < groups && end - g < per_part && !covered_[end]; ++end) covered_[end] = 1;
    // From a multiple of the stride, so that the phases are those of the whole curve.
    const uint32_t first = g * GS - g * GS % stride;
    const SampleSpan part{first, std::min(max_start, end * GS - 1) + span};
    std::span<const float> curve;
    if (Status s = PartCurve(clip_id, options, part, &curve, stats); !s.ok()) return s;
    const auto t1 = Clock::now();
    CurveBox(curve, kFeatureDims, box_, box_ + kFeatureDims);
    uint32_t phase = 0;
    const WindowMatch m = MatchPhases(shorter, curve, box_, 0, -1, options, limit, stats, &phase);
    if (m.found()) *best = m, *best_first = first + phase + m.start * stride;
    stats->dtw_ms += Ms(t1, Clock::now());
  }
  // The buffer stays for the next long candidate, unless it is large (a long take of a big
  // skeleton): then it goes, as a whole clip's decode leaves the cache under its budget.
  if (part_values_size_ * sizeof(float) > kPartBufferKept) {
    part_values_.reset();
    part_values_size_ = 0;
  }
  return Status::Ok();
}

}  // namespace mocapdb::runtime
