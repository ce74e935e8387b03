#include "mocapdb/runtime/kinematics.h"

#include <numbers>

namespace mocapdb::runtime {
namespace {

constexpr float kDegToRad = std::numbers::pi_v<float> / 180.0f;

const Eigen::Vector3f& Axis(int component) {
  static const Eigen::Vector3f kAxes[3] = {Eigen::Vector3f::UnitX(), Eigen::Vector3f::UnitY(),
                                           Eigen::Vector3f::UnitZ()};
  return kAxes[component];
}

Status CheckSizes(const Skeleton* skeleton, size_t values, size_t outputs, const char* job) {
  if (skeleton == nullptr) return Status::Error(std::string(job) + ": no skeleton");
  const size_t channels = skeleton->channel_count();
  const size_t joints = skeleton->joint_count();
  if (channels == 0 ? values != 0 : values % channels != 0) {
    return Status::Error(std::string(job) + ": " + std::to_string(values) +
                         " values is not a whole number of frames of " + std::to_string(channels) +
                         " channels");
  }
  const size_t frames = channels == 0 ? 0 : values / channels;
  if (outputs < frames * joints) {
    return Status::Error(std::string(job) + ": output holds " + std::to_string(outputs) +
                         " transforms, needs " + std::to_string(frames * joints));
  }
  return Status::Ok();
}

}  // namespace

JointTransform LocalTransform(const Skeleton& skeleton, int joint, std::span<const float> frame) {
  JointTransform out;
  out.translation = skeleton.rest_translations[joint];
  out.scale = skeleton.rest_scales[joint];
  Eigen::Quaternionf euler = Eigen::Quaternionf::Identity();
  Eigen::Vector4f quaternion(0, 0, 0, 1);
  bool has_euler = false, has_quaternion = false;
  const uint32_t begin = skeleton.channel_begin[joint];
  const uint32_t end = skeleton.channel_begin[joint + 1];
  for (uint32_t c = begin; c < end; ++c) {
    const ChannelType type = skeleton.channels[c];
    const float v = frame[c];
    const int k = ChannelComponent(type);
    if (IsTranslation(type)) {
      out.translation[k] = v;
    } else if (IsEulerRotation(type)) {
      euler = euler * Eigen::Quaternionf(Eigen::AngleAxisf(v * kDegToRad, Axis(k)));
      has_euler = true;
    } else if (IsQuaternion(type)) {
      quaternion[k] = v;
      has_quaternion = true;
    } else {
      out.scale[k] = v;
    }
  }
  if (has_quaternion) {
    // Stored quaternions need not be unit length (interpolated or quantized sources).
    Eigen::Quaternionf q(quaternion[3], quaternion[0], quaternion[1], quaternion[2]);
    const float norm = q.norm();
    out.rotation =
        norm > 0 ? Eigen::Quaternionf(q.coeffs() / norm) : Eigen::Quaternionf::Identity();
  } else if (has_euler) {
    out.rotation = euler;
  } else {
    out.rotation = skeleton.rest_rotations[joint];
  }
  return out;
}

// Checks a job's spans, then calls fn(frame_index, frame_values) for each frame.
namespace {
template <typename Fn>
Status ForEachFrame(const Skeleton* skeleton, std::span<const float> values, size_t outputs,
                    const char* job, Fn&& fn) {
  if (Status s = CheckSizes(skeleton, values.size(), outputs, job); !s.ok()) return s;
  const size_t channels = skeleton->channel_count();
  const size_t frames = channels == 0 ? 0 : values.size() / channels;
  for (size_t f = 0; f < frames; ++f) fn(f, values.subspan(f * channels, channels));
  return Status::Ok();
}
}  // namespace

Status LocalTransformsJob::Run() const {
  return ForEachFrame(skeleton, values, output.size(), "LocalTransformsJob",
                      [this](size_t f, std::span<const float> frame) {
                        const int joints = skeleton->joint_count();
                        for (int j = 0; j < joints; ++j) {
                          output[f * joints + j] = LocalTransform(*skeleton, j, frame);
                        }
                      });
}

Eigen::Affine3f ToMatrix(const JointTransform& t) {
  Eigen::Affine3f m = Eigen::Affine3f::Identity();
  m.fromPositionOrientationScale(t.translation, t.rotation, t.scale);
  return m;
}

Status LocalToModelJob::Run() const {
  if (skeleton == nullptr) return Status::Error("LocalToModelJob: no skeleton");
  const size_t joints = skeleton->joint_count();
  if (input.size() < joints || output.size() < joints) {
    return Status::Error("LocalToModelJob: " + std::to_string(joints) + " joints, input holds " +
                         std::to_string(input.size()) + ", output " +
                         std::to_string(output.size()));
  }
  for (size_t j = 0; j < joints; ++j) {
    const Eigen::Affine3f m = ToMatrix(input[j]);
    const int parent = skeleton->parents[j];
    output[j] = parent < 0 ? m : output[parent] * m;
  }
  return Status::Ok();
}

Status GlobalTransformsJob::Run() const {
  return ForEachFrame(skeleton, values, output.size(), "GlobalTransformsJob",
                      [this](size_t f, std::span<const float> frame) {
                        const int joints = skeleton->joint_count();
                        Eigen::Affine3f* globals = &output[f * joints];
                        for (int j = 0; j < joints; ++j) {
                          const Eigen::Affine3f m = ToMatrix(LocalTransform(*skeleton, j, frame));
                          const int parent = skeleton->parents[j];
                          globals[j] = parent < 0 ? m : globals[parent] * m;
                        }
                      });
}

}  // namespace mocapdb::runtime
