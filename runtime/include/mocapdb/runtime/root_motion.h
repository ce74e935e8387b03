// Root motion: where a character stands and which way it faces in a pose, so that an engine can
// move its character (a capsule, an entity) by the motion and play the pose in place, and line a
// clip up with the one it follows at a transition (docs/integration.md, "Root motion").
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <span>

#include "mocapdb/runtime/database.h"
#include "mocapdb/runtime/kinematics.h"
#include "mocapdb/runtime/motion_index.h"
#include "mocapdb/runtime/status.h"

namespace mocapdb::runtime {

// The character's place on the ground in model space, as the features see it (FeatureJob): the
// feature root (the pelvis) with its height along the up axis taken out, and its heading, `left`
// from the right hip to the left one across the ground (where the hips stand one above the other,
// the reference frame's left), `forward` = left x up.
struct CharacterFrame {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
  Eigen::Vector3f left = Eigen::Vector3f::UnitX();
  Eigen::Vector3f up = Eigen::Vector3f::UnitY();
  Eigen::Vector3f forward = Eigen::Vector3f::UnitZ();
};

// At the origin, facing the features' forward for `up`: forward is the axis after the up axis in
// cyclic order (+Z for +Y up, glTF's convention; +X for +Z up), left the one before the up axis
// (+X for +Y up), turned around for a downward axis as FeatureJob turns it.
CharacterFrame ReferenceFrame(UpAxis up);

// The frame of a pose from its joints' model-space transforms (`joints` must fit them:
// FeatureJoints::fits).
CharacterFrame PoseCharacterFrame(std::span<const Eigen::Affine3f> globals,
                                  const FeatureJoints& joints);

// How a character moves from one frame to another, in the first one's terms: over the ground
// `forward` and `left` (the skeleton's units), and `turn` radians about up, counterclockwise seen
// from above (positive turns left), in (-pi, pi].
struct RootMotion {
  float forward = 0;
  float left = 0;
  float turn = 0;
};
RootMotion RootMotionBetween(const CharacterFrame& from, const CharacterFrame& to);

// Moves a pose, given as local transforms, so that its character frame `from` lands on `to`: a
// turn and a shift applied to the root joints (parent -1), whose local transforms are in model
// space. With to = ReferenceFrame(up) the pose is in place; with `to` the frame of the pose being
// left, a transition continues from where the character stands.
void MovePose(const Skeleton& skeleton, const CharacterFrame& from, const CharacterFrame& to,
              std::span<JointTransform> locals);

// The character frame of a database clip at `time` (seconds, clamped to the clip), from the pose
// SampleClipJob gives there (left in `locals`). The clip's skeleton must have feature joints
// (Database::feature_joints; an unindexed skeleton is an error). Scratch: `locals` and `globals`
// hold at least the skeleton's joint count. Allocates nothing once the blocks are cached.
struct SampleCharacterFrameJob {
  const Database* db = nullptr;
  uint32_t clip = 0;
  double time = 0;
  std::span<JointTransform> locals;
  std::span<Eigen::Affine3f> globals;
  CharacterFrame* output = nullptr;
  Status Run() const;
};

// The root motion of a database clip from `from_time` to `to_time`: RootMotionBetween of the
// frames SampleCharacterFrameJob gives at the two times (what a game adds to its character each
// tick). Scratch as SampleCharacterFrameJob's.
struct SampleRootMotionJob {
  const Database* db = nullptr;
  uint32_t clip = 0;
  double from_time = 0, to_time = 0;
  std::span<JointTransform> locals;
  std::span<Eigen::Affine3f> globals;
  RootMotion* output = nullptr;
  Status Run() const;
};

}  // namespace mocapdb::runtime
