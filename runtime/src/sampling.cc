#include "mocapdb/runtime/sampling.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

namespace mocapdb::runtime {

namespace {

// Frame `frame` of the clip, through the block cache; `block` keeps the block alive.
Status Frame(const Database& db, uint32_t clip, uint32_t frame,
             std::shared_ptr<const std::vector<float>>* block, std::span<const float>* values) {
  uint32_t first = 0;
  if (Status s = db.DecodedBlock(clip, frame, block, &first); !s.ok()) return s;
  const size_t channels = db.skeletons()[db.clips()[clip].skeleton].channel_count();
  *values = std::span<const float>(**block).subspan(size_t(frame - first) * channels, channels);
  return Status::Ok();
}

// The two frames around `time` and the blend weight between them (time clamped to the clip).
struct FramePair {
  uint32_t f0 = 0, f1 = 0;
  float w = 0;
};
FramePair FramesAt(double time, double frame_time, uint32_t frame_count) {
  const double position =
      std::clamp(frame_time > 0 ? time / frame_time : 0.0, 0.0, double(frame_count - 1));
  FramePair p;
  p.f0 = uint32_t(position);
  p.f1 = std::min(p.f0 + 1, frame_count - 1);
  p.w = float(position - p.f0);
  return p;
}

// Translation and scale linearly, rotation by slerp (the shorter arc).
void Blend(const Skeleton& skeleton, std::span<const float> v0, std::span<const float> v1,
           const FramePair& p, std::span<JointTransform> output) {
  for (int j = 0; j < skeleton.joint_count(); ++j) {
    const JointTransform a = LocalTransform(skeleton, j, v0);
    if (p.f1 == p.f0 || p.w == 0.0f) {
      output[j] = a;
      continue;
    }
    const JointTransform b = LocalTransform(skeleton, j, v1);
    output[j].translation = a.translation + p.w * (b.translation - a.translation);
    output[j].scale = a.scale + p.w * (b.scale - a.scale);
    output[j].rotation = a.rotation.slerp(p.w, b.rotation);
  }
}

Status CheckOutput(const Skeleton& skeleton, size_t outputs, double time) {
  if (outputs < size_t(skeleton.joint_count())) {
    return Status::Error("sample: output holds " + std::to_string(outputs) +
                         " transforms, the skeleton has " + std::to_string(skeleton.joint_count()) +
                         " joints");
  }
  if (std::isnan(time)) return Status::Error("sample: time is NaN");
  return Status::Ok();
}

}  // namespace

Status SampleClipJob::Run() const {
  if (db == nullptr) return Status::Error("sample: no database");
  if (clip >= db->clips().size()) return Status::Error("sample: no clip " + std::to_string(clip));
  const DatabaseClip& c = db->clips()[clip];
  const Skeleton& skeleton = db->skeletons()[c.skeleton];
  if (Status s = CheckOutput(skeleton, output.size(), time); !s.ok()) return s;
  if (c.frame_count == 0) return Status::Error("sample: clip '" + c.name + "' has no frames");
  const FramePair p = FramesAt(time, c.frame_time, c.frame_count);
  std::shared_ptr<const std::vector<float>> b0, b1;
  std::span<const float> v0, v1;
  if (Status s = Frame(*db, clip, p.f0, &b0, &v0); !s.ok()) return s;
  if (Status s = Frame(*db, clip, p.f1, &b1, &v1); !s.ok()) return s;
  Blend(skeleton, v0, v1, p, output);
  return Status::Ok();
}

Status SampleValuesJob::Run() const {
  if (skeleton == nullptr) return Status::Error("sample: no skeleton");
  if (Status s = CheckOutput(*skeleton, output.size(), time); !s.ok()) return s;
  const size_t channels = skeleton->channel_count();
  if (channels == 0 || values.empty() || values.size() % channels != 0) {
    return Status::Error("sample: " + std::to_string(values.size()) +
                         " values is not a whole, non-zero number of frames of " +
                         std::to_string(channels) + " channels");
  }
  const FramePair p = FramesAt(time, frame_time, uint32_t(values.size() / channels));
  Blend(*skeleton, values.subspan(p.f0 * channels, channels),
        values.subspan(p.f1 * channels, channels), p, output);
  return Status::Ok();
}

Status PrefetchClip(const Database& db, uint32_t clip, double time, double seconds) {
  if (clip >= db.clips().size()) return Status::Error("prefetch: no clip " + std::to_string(clip));
  const DatabaseClip& c = db.clips()[clip];
  if (c.frame_count == 0 || !(c.frame_time > 0) || std::isnan(time) || std::isnan(seconds)) {
    return Status::Ok();
  }
  const size_t channels = db.skeletons()[c.skeleton].channel_count();
  if (channels == 0) return Status::Ok();  // frames without values: no block to hold
  const double last = double(c.frame_count - 1);
  const uint32_t from = uint32_t(std::clamp(time / c.frame_time, 0.0, last));
  const uint32_t to =
      uint32_t(std::clamp((time + std::max(seconds, 0.0)) / c.frame_time, 0.0, last));
  std::shared_ptr<const std::vector<float>> block;
  uint32_t first = 0;
  for (uint32_t f = from; f <= to;) {
    if (Status s = db.DecodedBlock(clip, f, &block, &first); !s.ok()) return s;
    f = first + uint32_t(block->size() / channels);
  }
  return Status::Ok();
}

}  // namespace mocapdb::runtime
