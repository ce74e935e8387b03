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

}  // namespace

Status SampleClipJob::Run() const {
  if (db == nullptr) return Status::Error("sample: no database");
  if (clip >= db->clips().size()) return Status::Error("sample: no clip " + std::to_string(clip));
  const DatabaseClip& c = db->clips()[clip];
  const Skeleton& skeleton = db->skeletons()[c.skeleton];
  if (output.size() < size_t(skeleton.joint_count())) {
    return Status::Error("sample: output holds " + std::to_string(output.size()) +
                         " transforms, the skeleton has " + std::to_string(skeleton.joint_count()) +
                         " joints");
  }
  if (std::isnan(time)) return Status::Error("sample: time is NaN");
  if (c.frame_count == 0) return Status::Error("sample: clip '" + c.name + "' has no frames");
  const double position =
      std::clamp(c.frame_time > 0 ? time / c.frame_time : 0.0, 0.0, double(c.frame_count - 1));
  const uint32_t f0 = uint32_t(position);
  const uint32_t f1 = std::min(f0 + 1, c.frame_count - 1);
  const float w = float(position - f0);
  std::shared_ptr<const std::vector<float>> b0, b1;
  std::span<const float> v0, v1;
  if (Status s = Frame(*db, clip, f0, &b0, &v0); !s.ok()) return s;
  if (Status s = Frame(*db, clip, f1, &b1, &v1); !s.ok()) return s;
  for (int j = 0; j < skeleton.joint_count(); ++j) {
    const JointTransform a = LocalTransform(skeleton, j, v0);
    if (f1 == f0 || w == 0.0f) {
      output[j] = a;
      continue;
    }
    const JointTransform b = LocalTransform(skeleton, j, v1);
    output[j].translation = a.translation + w * (b.translation - a.translation);
    output[j].scale = a.scale + w * (b.scale - a.scale);
    output[j].rotation = a.rotation.slerp(w, b.rotation);  // takes the shorter arc
  }
  return Status::Ok();
}

Status PrefetchClip(const Database& db, uint32_t clip, double time, double seconds) {
  if (clip >= db.clips().size()) return Status::Error("prefetch: no clip " + std::to_string(clip));
  const DatabaseClip& c = db.clips()[clip];
  if (c.frame_count == 0 || !(c.frame_time > 0) || std::isnan(time) || std::isnan(seconds)) {
    return Status::Ok();
  }
  const double last = double(c.frame_count - 1);
  const uint32_t from = uint32_t(std::clamp(time / c.frame_time, 0.0, last));
  const uint32_t to =
      uint32_t(std::clamp((time + std::max(seconds, 0.0)) / c.frame_time, 0.0, last));
  std::shared_ptr<const std::vector<float>> block;
  uint32_t first = 0;
  for (uint32_t f = from; f <= to;) {
    if (Status s = db.DecodedBlock(clip, f, &block, &first); !s.ok()) return s;
    f = first + uint32_t(block->size() / db.skeletons()[c.skeleton].channel_count());
  }
  return Status::Ok();
}

}  // namespace mocapdb::runtime
