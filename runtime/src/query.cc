// Queries: a motion's features and motion index, as the baker computes a clip's, and the
// sampling at the database's reference rate that the search compares curves at (search.h).

#include <algorithm>
#include <cmath>
#include <utility>

#include "mocapdb/runtime/search.h"
#include "search_internal.h"

namespace mocapdb::runtime {

Status PrepareQuery(const Skeleton& skeleton, const FeatureJoints& joints,
                    std::span<const float> values, double frame_time, FrameRange range,
                    const DatabaseParameters& parameters, Query* out) {
  const size_t channels = skeleton.channel_count();
  if (channels == 0 || values.size() % channels != 0) {
    return Status::Error("query: values are not whole frames of the skeleton");
  }
  const uint32_t frames = uint32_t(values.size() / channels);
  const uint32_t end = range.end == FrameRange::kAllFrames ? frames : range.end;
  if (end > frames) {
    return Status::Error("query: frame range " + std::to_string(range.begin) + ":" +
                         std::to_string(end) + " ends past the clip's " + std::to_string(frames) +
                         " frames");
  }
  if (range.begin >= end) {
    return Status::Error("query: empty frame range " + std::to_string(range.begin) + ":" +
                         std::to_string(end));
  }
  if (end - range.begin < 2) return Status::Error("query: needs at least 2 frames");
  const auto slice =
      values.subspan(size_t(range.begin) * channels, size_t(end - range.begin) * channels);
  out->features.resize(size_t(end - range.begin) * kFeatureDims);
  std::vector<FeatureLanes> scratch(skeleton.joint_count());
  if (Status s = FeatureJob{&skeleton, &joints, slice, out->features, scratch, {}}.Run(); !s.ok()) {
    return s;
  }
  out->frame_time = frame_time;
  out->index =
      IndexFeatureCurve(out->features, parameters.simplify_ratio, parameters.acc_threshold);
  return Status::Ok();
}

Status QueryFeatureJoints(const Database& db, const Clip& clip,
                          const std::array<std::string, kEndEffectorCount>& end_effectors,
                          std::optional<UpAxis> up, FeatureJoints* out) {
  if (Status s = FindFeatureJoints(clip.skeleton, end_effectors, out); !s.ok()) {
    return s.Prefixed("the database cannot match this skeleton");
  }
  const std::vector<Skeleton>& skeletons = db.skeletons();
  const auto same = std::find(skeletons.begin(), skeletons.end(), clip.skeleton);
  if (same != skeletons.end()) {
    const FeatureJoints& stored = db.feature_joints()[size_t(same - skeletons.begin())];
    out->leg_length = stored.leg_length;
    if (!up) up = stored.up;
  } else if (!db.features_in_leg_lengths()) {
    out->leg_length = 1.0f;  // the database's features are in its skeletons' own units
  }
  if (!up) {
    UpEvidence evidence;
    if (Status s = MeasureUpEvidence(clip.skeleton, *out, clip.values, &evidence); !s.ok()) {
      return s;
    }
    up = DecideUpAxis(evidence);
  }
  if (!up) {  // the database's most common, as a motion that says nothing most likely has it
    std::array<size_t, kUpAxisCount> clips{};
    for (const DatabaseClip& c : db.clips()) ++clips[size_t(db.feature_joints()[c.skeleton].up)];
    UpAxis most = UpAxis::kPosY;
    for (int k = 0; k < kUpAxisCount; ++k) {
      if (clips[size_t(k)] > clips[size_t(most)]) most = UpAxis(k);
    }
    up = most;
  }
  out->up = *up;
  return Status::Ok();
}

Status PrepareQuery(const Database& db, const Clip& clip,
                    const std::array<std::string, kEndEffectorCount>& end_effectors,
                    FrameRange range, Query* out, std::optional<UpAxis> up, FeatureJoints* joints) {
  FeatureJoints measured;
  if (Status s = QueryFeatureJoints(db, clip, end_effectors, up, &measured); !s.ok()) return s;
  if (joints != nullptr) *joints = measured;
  return PrepareQuery(clip.skeleton, measured, clip.values, clip.frame_time, range, db.parameters(),
                      out);
}

Status PrepareQuery(const Database& db, uint32_t clip, FrameRange range, Query* out) {
  if (clip >= db.clips().size()) return Status::Error("query: no clip " + std::to_string(clip));
  if (!db.indexed(clip)) {
    return Status::Error("query: clip '" + db.clips()[clip].name +
                         "' has no motion index (its skeleton's hands, feet and head were not "
                         "found when it was baked)");
  }
  const DatabaseClip& c = db.clips()[clip];
  const Skeleton& skeleton = db.skeletons()[c.skeleton];
  const FeatureJoints& joints = db.feature_joints()[c.skeleton];
  const uint32_t end = range.end == FrameRange::kAllFrames ? c.frame_count : range.end;
  if (range.begin < end && end <= c.frame_count &&
      size_t{end - range.begin} * Searcher::kPartsFrom <= c.frame_count) {
    // A short part of a long clip (a second of a take), which a search matches in parts too: only
    // the restart blocks that hold it are decoded. Else the whole clip goes through the cache,
    // where the search finds it again; bad ranges take that path, whose errors name them.
    const uint32_t count = end - range.begin;
    std::vector<float> part(size_t{count} * size_t(skeleton.channel_count()));
    if (Status s = db.DecodeFeatureFrames(clip, range.begin, count, part); !s.ok()) return s;
    return PrepareQuery(skeleton, joints, part, c.frame_time, {0, count}, db.parameters(), out);
  }
  std::shared_ptr<const std::vector<float>> values;
  if (Status s = db.DecodedFeatureChannels(clip, &values); !s.ok()) return s;
  return PrepareQuery(skeleton, joints, *values, c.frame_time, range, db.parameters(), out);
}

namespace search_detail {
// A query with a NaN or an infinity would not fail: its windows through that frame would cost NaN
// and quietly drop out, and different methods would return different hits. It is refused.
Status CheckQueryFinite(const Query& query) {
  if (const int64_t f = FirstNonFiniteFrame(query.features); f >= 0) {
    return Status::Error("search: the query's features are not finite at its frame " +
                         std::to_string(f) +
                         " (the motion has a NaN or an infinity there, or a position too large)");
  }
  if (!IsFinite(query.index))
    return Status::Error("search: the query's motion index is not finite");
  return Status::Ok();
}
}  // namespace search_detail

double ReferenceFrameTime(const Database& db) { return db.reference_frame_time(); }

double ReferenceFrameTime(std::span<const double> frame_times) {
  std::vector<std::pair<double, int>> counts;  // few distinct rates: a linear scan is fine
  for (const double t : frame_times) {
    auto it =
        std::find_if(counts.begin(), counts.end(), [&](const auto& p) { return p.first == t; });
    if (it == counts.end()) {
      counts.push_back({t, 1});
    } else {
      ++it->second;
    }
  }
  double best = 1.0 / 30, best_count = 0;
  for (const auto& [t, n] : counts) {
    if (t > 0 && (n > best_count || (n == best_count && t < best))) best = t, best_count = n;
  }
  // At most about 30 samples a second: DTW and the bounds cost grow with the square of the
  // samples a second (a 120 Hz copy of bandai1 searched 26 times slower than the original) and
  // a 120 Hz take's features move no more between two of them than between two frames of a 30 Hz
  // one. A whole multiple of the frame time keeps every sample on a frame; rates up to 1% under
  // a multiple of 30 Hz (59.94, 119.88) count as that multiple.
  const double multiple = std::floor(1.01 / (30.0 * best));
  return multiple > 1 ? best * multiple : best;
}

Status CheckSampling(size_t frames, double frame_time, double period) {
  const double samples = double(frames) * frame_time / period;
  if (!(period > 0) || !(samples <= double(CodecLimits::kMaxFrames)) ||
      !(frame_time <= kMaxSamplesPerFrame * period)) {
    return Status::Error("features: " + std::to_string(frames) + " frames " +
                         std::to_string(frame_time) + " s apart sampled every " +
                         std::to_string(period) + " s exceed the limits of " +
                         std::to_string(CodecLimits::kMaxFrames) + " samples and " +
                         std::to_string(int(kMaxSamplesPerFrame)) + " samples a frame");
  }
  return Status::Ok();
}

Status ResampleCurve(std::span<const float> curve, double frame_time, double period,
                     std::vector<float>* out) {
  out->clear();
  const size_t frames = curve.size() / kFeatureDims;
  if (Status s = CheckSampling(frames, frame_time, period); !s.ok()) return s;
  uint32_t samples = 0;  // counted first: one allocation of the exact size, not doublings
  while (SampleFrame(samples, period, frame_time) < frames) ++samples;
  out->resize(size_t(samples) * kFeatureDims);
  for (uint32_t k = 0; k < samples; ++k) {
    const size_t f = SampleFrame(k, period, frame_time);
    std::copy_n(curve.begin() + std::ptrdiff_t(f * kFeatureDims), kFeatureDims,
                out->begin() + std::ptrdiff_t(size_t(k) * kFeatureDims));
  }
  return Status::Ok();
}

Status SampledFeatures(const Skeleton& skeleton, const FeatureJoints& joints,
                       std::span<const float> values, double frame_time, double period,
                       std::span<FeatureLanes> scratch, std::vector<float>* out, uint32_t step,
                       SampleSpan samples) {
  const size_t channels = skeleton.channel_count();
  if (channels == 0 || values.size() % channels != 0 || !(period > 0)) {
    return Status::Error("features: values are not whole frames");
  }
  const size_t frames = values.size() / channels;
  out->clear();
  if (Status s = CheckSampling(frames, frame_time, period); !s.ok()) return s;
  // The sampled frames in chunks on the stack: one FeatureJob (one joint plan) per chunk.
  constexpr uint32_t kChunk = 256;
  uint32_t picked[kChunk];
  step = std::max<uint32_t>(1, step);
  size_t total = 0;  // counted first: one allocation of the exact size, not doublings
  for (uint64_t k = samples.begin;
       k < samples.end && SampleFrame(uint32_t(k), period, frame_time) < frames; k += step)
    ++total;
  out->reserve(total * kFeatureDims);
  for (uint32_t k = samples.begin, done = 0; !done;) {
    uint32_t n = 0;
    for (; n < kChunk; ++n, k += step) {
      const size_t f = SampleFrame(k, period, frame_time);
      if (k >= samples.end || f >= frames) {
        done = 1;
        break;
      }
      picked[n] = uint32_t(f);
    }
    out->resize(out->size() + size_t{n} * kFeatureDims);
    const FeatureJob job{&skeleton, &joints,
                         values,    std::span<float>(*out).last(size_t{n} * kFeatureDims),
                         scratch,   std::span<const uint32_t>(picked, n)};
    if (n > 0) {
      if (Status s = job.Run(); !s.ok()) return s;
    }
  }
  return Status::Ok();
}

}  // namespace mocapdb::runtime
