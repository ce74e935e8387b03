#pragma once

#include <Eigen/Geometry>
#include <span>

#include "mocapdb/runtime/skeleton.h"
#include "mocapdb/runtime/status.h"

namespace mocapdb::runtime {

// A joint's local transform, decomposed: M = T * R * S.
struct JointTransform {
  Eigen::Vector3f translation = Eigen::Vector3f::Zero();
  Eigen::Quaternionf rotation = Eigen::Quaternionf::Identity();
  Eigen::Vector3f scale = Eigen::Vector3f::Ones();
};

// Local transforms of every joint for a range of frames.
// Inputs: skeleton and frame-major values (frame_count * channel_count floats).
// Output: frame_count * joint_count transforms, frame-major.
struct LocalTransformsJob {
  const Skeleton* skeleton = nullptr;
  std::span<const float> values;
  std::span<JointTransform> output;
  Status Run() const;
};

// Model-space (global) transforms of every joint for a range of frames, parents first.
// Inputs as LocalTransformsJob; output: frame_count * joint_count affine matrices.
struct GlobalTransformsJob {
  const Skeleton* skeleton = nullptr;
  std::span<const float> values;
  std::span<Eigen::Affine3f> output;
  Status Run() const;
};

// Model-space transforms from local ones (one pose, parents first), as ozz's LocalToModelJob:
// what drawing a sampled pose needs. Input: joint_count local transforms; output as many.
struct LocalToModelJob {
  const Skeleton* skeleton = nullptr;
  std::span<const JointTransform> input;
  std::span<Eigen::Affine3f> output;
  Status Run() const;
};

// The matrix T * R * S of a local transform.
Eigen::Affine3f ToMatrix(const JointTransform& t);

// Local transform of one joint from one frame's channel values (no checks; hot path).
JointTransform LocalTransform(const Skeleton& skeleton, int joint, std::span<const float> frame);

}  // namespace mocapdb::runtime
