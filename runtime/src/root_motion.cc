#include "mocapdb/runtime/root_motion.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "mocapdb/runtime/sampling.h"

namespace mocapdb::runtime {

CharacterFrame ReferenceFrame(UpAxis up) {
  // The axes FeatureJob reads positions in (features.cc, PoseFeatures): x left, y up, z forward.
  const int y = int(up) % 3, x = (y + 2) % 3, z = (y + 1) % 3;
  const float sign = int(up) < 3 ? 1.0f : -1.0f;
  CharacterFrame f;
  f.left = sign * Eigen::Vector3f::Unit(x);
  f.up = sign * Eigen::Vector3f::Unit(y);
  f.forward = Eigen::Vector3f::Unit(z);
  return f;
}

CharacterFrame PoseCharacterFrame(std::span<const Eigen::Affine3f> globals,
                                  const FeatureJoints& joints) {
  CharacterFrame f = ReferenceFrame(joints.up);
  const Eigen::Vector3f root = globals[size_t(joints.root)].translation();
  f.position = root - root.dot(f.up) * f.up;
  Eigen::Vector3f left = globals[size_t(joints.left_hip)].translation() -
                         globals[size_t(joints.right_hip)].translation();
  left -= left.dot(f.up) * f.up;
  // The threshold FeatureJob uses: stacked hips keep the reference heading there too.
  const float norm = left.norm();
  if (norm >= 1e-6f && std::isfinite(norm)) {
    f.left = left / norm;
    f.forward = f.left.cross(f.up);
  }
  return f;
}

RootMotion RootMotionBetween(const CharacterFrame& from, const CharacterFrame& to) {
  const Eigen::Vector3f d = to.position - from.position;
  RootMotion m;
  m.forward = d.dot(from.forward);
  m.left = d.dot(from.left);
  m.turn = std::atan2(from.up.dot(from.left.cross(to.left)), from.left.dot(to.left));
  return m;
}

void MovePose(const Skeleton& skeleton, const CharacterFrame& from, const CharacterFrame& to,
              std::span<JointTransform> locals) {
  Eigen::Matrix3f a, b;  // each frame's axes as columns
  a << from.left, from.up, from.forward;
  b << to.left, to.up, to.forward;
  const Eigen::Matrix3f turn = b * a.transpose();
  const Eigen::Quaternionf q(turn);
  const size_t joints = std::min(locals.size(), size_t(skeleton.joint_count()));
  for (size_t j = 0; j < joints; ++j) {
    if (skeleton.parents[j] >= 0) continue;
    JointTransform& t = locals[j];
    t.translation = turn * (t.translation - from.position) + to.position;
    t.rotation = (q * t.rotation).normalized();
  }
}

Status SampleCharacterFrameJob::Run() const {
  if (db == nullptr || output == nullptr) return Status::Error("character frame: missing input");
  if (clip >= db->clips().size()) {
    return Status::Error("character frame: no clip " + std::to_string(clip));
  }
  const DatabaseClip& c = db->clips()[clip];
  const Skeleton& sk = db->skeletons()[c.skeleton];
  const FeatureJoints& joints = db->feature_joints()[c.skeleton];
  if (!joints.indexed() || !joints.fits(sk.joint_count())) {
    return Status::Error("character frame: clip '" + c.name +
                         "' has no feature joints (its skeleton has no hands, feet and head the "
                         "baker found), so no root motion");
  }
  if (globals.size() < size_t(sk.joint_count())) {
    return Status::Error("character frame: scratch holds " + std::to_string(globals.size()) +
                         " transforms, the skeleton has " + std::to_string(sk.joint_count()) +
                         " joints");
  }
  if (Status s = SampleClipJob{db, clip, time, locals}.Run(); !s.ok()) return s;
  if (Status s = LocalToModelJob{&sk, locals, globals}.Run(); !s.ok()) return s;
  const CharacterFrame f = PoseCharacterFrame(globals, joints);
  if (!f.position.allFinite() || !f.left.allFinite()) {
    return Status::Error("character frame: clip '" + c.name + "' has a non-finite pose at " +
                         std::to_string(time) + " s");
  }
  *output = f;
  return Status::Ok();
}

Status SampleRootMotionJob::Run() const {
  if (output == nullptr) return Status::Error("root motion: missing output");
  CharacterFrame from, to;
  if (Status s = SampleCharacterFrameJob{db, clip, from_time, locals, globals, &from}.Run();
      !s.ok()) {
    return s;
  }
  if (Status s = SampleCharacterFrameJob{db, clip, to_time, locals, globals, &to}.Run(); !s.ok()) {
    return s;
  }
  *output = RootMotionBetween(from, to);
  return Status::Ok();
}

}  // namespace mocapdb::runtime
