// The world's up axis of a motion (UpAxis): named, parsed, and decided from where the pelvis is
// relative to the feet.

#include <algorithm>
#include <cctype>
#include <cmath>
#include <vector>

#include "mocapdb/runtime/kinematics.h"
#include "mocapdb/runtime/motion_index.h"

namespace mocapdb::runtime {

const char* UpAxisName(UpAxis up) {
  static const char* kNames[kUpAxisCount] = {"+x", "+y", "+z", "-x", "-y", "-z"};
  const int k = int(up);
  return k >= 0 && k < kUpAxisCount ? kNames[k] : "?";
}

bool ParseUpAxis(const std::string& text, UpAxis* up) {
  std::string t;
  for (char c : text) t += char(std::tolower(static_cast<unsigned char>(c)));
  if (t.size() == 1) t = "+" + t;
  for (int k = 0; k < kUpAxisCount; ++k) {
    if (t == UpAxisName(UpAxis(k))) {
      *up = UpAxis(k);
      return true;
    }
  }
  return false;
}

void UpEvidence::Add(const UpEvidence& other) {
  for (int k = 0; k < 3; ++k) sum[k] += other.sum[k];
  length_sum += other.length_sum;
  frames += other.frames;
}

Status MeasureUpEvidence(const Skeleton& skeleton, const FeatureJoints& joints,
                         std::span<const float> values, UpEvidence* out) {
  *out = UpEvidence();
  const size_t channels = skeleton.channel_count();
  if (channels == 0 || values.size() % channels != 0) {
    return Status::Error("up axis: values are not whole frames of the skeleton");
  }
  const size_t frames = values.size() / channels;
  const size_t measured = std::min<size_t>(frames, kUpEvidenceFrames);
  std::vector<Eigen::Affine3f> globals(size_t(skeleton.joint_count()));
  for (size_t i = 0; i < measured; ++i) {
    const size_t f = measured == 1 ? 0 : i * (frames - 1) / (measured - 1);
    const GlobalTransformsJob job{&skeleton, values.subspan(f * channels, channels), globals};
    if (Status s = job.Run(); !s.ok()) return s;
    // The feature root (the pelvis) stands above the feet, bipeds and quadrupeds alike; the
    // head does not (a quadruped's is ahead of its feet as much as above them).
    const Eigen::Vector3d root = globals[joints.root].translation().cast<double>();
    const Eigen::Vector3d feet = 0.5 * (globals[joints.effectors[kLeftFoot]].translation() +
                                        globals[joints.effectors[kRightFoot]].translation())
                                           .cast<double>();
    const Eigen::Vector3d d = root - feet;
    if (!d.allFinite()) continue;
    for (int k = 0; k < 3; ++k) out->sum[k] += d[k];
    out->length_sum += d.norm();
    ++out->frames;
  }
  return Status::Ok();
}

std::optional<UpAxis> DecideUpAxis(const UpEvidence& e) {
  if (e.frames == 0 || !(e.length_sum > 0)) return std::nullopt;
  int k = 0;
  for (int i = 1; i < 3; ++i) {
    if (std::fabs(e.sum[i]) > std::fabs(e.sum[k])) k = i;
  }
  const double along = std::fabs(e.sum[k]);
  const double across = std::hypot(e.sum[(k + 1) % 3], e.sum[(k + 2) % 3]);
  if (!(along >= 0.5 * e.length_sum) || !(along >= 3.0 * across)) return std::nullopt;
  return UpAxis(e.sum[k] > 0 ? k : k + 3);
}

}  // namespace mocapdb::runtime
