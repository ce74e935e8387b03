// Streaming playback: a clip's pose at any time, decoding only the restart blocks that hold it.
#pragma once

#include <cstdint>
#include <span>

#include "mocapdb/runtime/database.h"
#include "mocapdb/runtime/kinematics.h"

namespace mocapdb::runtime {

// Local transforms of every joint of the clip's skeleton at `time` seconds (clamped to the
// clip's first and last frame): the two frames around it, each from its restart block through
// the database's cache (Database::DecodedBlock), blended by the fraction between them
// (translation and scale linearly, rotation by slerp). Once the blocks are cached the job
// allocates nothing.
struct SampleClipJob {
  const Database* db = nullptr;
  uint32_t clip = 0;
  double time = 0;
  std::span<JointTransform> output;  // at least the skeleton's joint count
  Status Run() const;
};

// The same sampling of frame-major values held in memory (a clip from an importer, a query):
// values holds frame_count x channel_count floats, frame_time seconds apart.
struct SampleValuesJob {
  const Skeleton* skeleton = nullptr;
  std::span<const float> values;
  double frame_time = 0;
  double time = 0;
  std::span<JointTransform> output;  // at least the skeleton's joint count
  Status Run() const;
};

// Decodes the blocks covering [time, time + seconds] into the cache ahead of playback.
Status PrefetchClip(const Database& db, uint32_t clip, double time, double seconds);

}  // namespace mocapdb::runtime
