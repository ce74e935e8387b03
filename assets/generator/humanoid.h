#pragma once

#include <cstdint>
#include <string>

#include "mocapdb/runtime/clip.h"

namespace mocapdb::assets {

enum class Motion { kWalk, kRun, kJump, kWave, kKick, kTurn };
const char* MotionName(Motion motion);

// Variation of one take: tempo, size of the movement, and smooth per-joint noise.
struct TakeStyle {
  double speed = 1.0;      // tempo multiplier
  double amplitude = 1.0;  // joint angle multiplier
  double noise_degrees = 0.3;
  double duration = 2.0;  // seconds
  double fps = 30.0;
  uint64_t seed = 1;
};

// A 21-joint humanoid (plus 5 end sites) in centimetres, Y up, facing +Z; the root has
// position and ZXY rotation channels, every other joint ZXY rotation channels, as BVH writes them.
runtime::Skeleton MakeHumanoidSkeleton();

// A procedural take of a motion on that skeleton, frames sampled at style.fps.
runtime::Clip MakeHumanoidClip(Motion motion, const TakeStyle& style, const std::string& name);

// The same clip on a glTF-style skeleton: root translation + quaternion, others quaternions.
runtime::Clip ToQuaternionClip(const runtime::Clip& euler_clip);

}  // namespace mocapdb::assets
