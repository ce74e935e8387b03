// What the viewport shows: tracks (a database clip or in-memory values) playing side by side on
// one clock, and their poses as joint positions. No OpenGL here.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mocapdb/runtime/database.h"
#include "mocapdb/runtime/kinematics.h"
#include "mocapdb/runtime/root_motion.h"

namespace mocapdb::sample {

struct Color {
  float r = 1, g = 1, b = 1;
};
// The paper's Figure 3: the query in red, the best three matches in blue, the others in green.
inline constexpr Color kQueryColor{0.92f, 0.16f, 0.14f};
inline constexpr Color kBestColor{0.18f, 0.36f, 0.96f};
inline constexpr Color kOtherColor{0.16f, 0.78f, 0.24f};
inline constexpr Color kClipColor{0.85f, 0.85f, 0.80f};

// How results follow the query's clock.
enum class SyncMode {
  kMatchedRange,  // the matched frames stretched over the query's duration (DTW's window)
  kPlainTime,     // the same seconds from the start of the matched frames
};

// A pose moved from the character frame `from` onto `to`.
struct Alignment {
  runtime::CharacterFrame from, to;
};

struct Track {
  std::string name;
  const runtime::Skeleton* skeleton = nullptr;
  int clip = -1;                  // a database clip, or -1 for `values`
  std::span<const float> values;  // frame-major, when clip < 0 (the caller keeps them alive)
  double frame_time = 1.0 / 30.0;
  double start = 0, end = 0;  // seconds of the source that play
  Color color;
  // The skeleton's up axis (the database's, or found from a file's motion): drawn as the
  // viewer's +Y, its reference forward as +Z, so a Z-up take stands up as a Y-up one does.
  runtime::UpAxis up = runtime::UpAxis::kPosY;
  // Each pose moved from one character frame onto another (runtime::MovePose): the clip a
  // motion-matching transition goes to continues the heading of the one it leaves.
  std::optional<Alignment> aligned;
};

// A joint-position pose of one track, ready to draw: a bone joins joint j to its parent where
// bones[j] is set.
struct Pose {
  std::vector<Eigen::Vector3f> joints;
  const std::vector<int32_t>* parents = nullptr;
  const std::vector<uint8_t>* bones = nullptr;
  Color color;
};

// The rotation from a skeleton's model space with `up` to the viewer's (Y up, facing +Z): the
// axes of runtime::ReferenceFrame(up) as rows. The identity for +Y.
Eigen::Matrix3f ViewRotation(runtime::UpAxis up);
// A character frame turned by `rotation` (about the origin).
runtime::CharacterFrame Rotated(const runtime::CharacterFrame& frame,
                                const Eigen::Matrix3f& rotation);

class Scene {
 public:
  // Replaces the tracks; lays them out side by side (each starts at its own lane, root motion
  // kept) and rewinds. The first track sets the duration; the others follow by `sync`.
  runtime::Status Set(const runtime::Database* db, std::vector<Track> tracks, SyncMode sync);
  void Clear();

  // Advances the clock by dt seconds times speed, wrapping (loop) or stopping at the end.
  void Advance(double dt, double speed, bool loop);
  double time() const { return time_; }
  void set_time(double t);
  double duration() const { return duration_; }
  void set_sync(SyncMode sync) { sync_ = sync; }
  // In place: each figure's root motion over the ground is taken out, so figures that walk
  // stay in their lanes side by side.
  bool in_place = true;
  const std::vector<Track>& tracks() const { return tracks_; }
  // Changes whenever the tracks do (the window re-frames its camera then).
  uint64_t generation() const { return generation_; }

  // Each track's pose at the current time, placed in its lane.
  runtime::Status Evaluate(std::vector<Pose>* poses);
  // Where track i's figure stands and faces now, in the viewer's space (Y up; before its lane
  // offset).
  runtime::Status CharacterFrameOf(size_t i, const runtime::FeatureJoints& joints,
                                   runtime::CharacterFrame* out);
  // Box around every pose at the start (for framing the camera): min, max.
  const Eigen::AlignedBox3f& bounds() const { return bounds_; }

 private:
  // The source time of track i at scene time t.
  double TrackTime(size_t i, double t) const;
  runtime::Status TrackPose(size_t i, double t, std::vector<Eigen::Vector3f>* joints);
  // Marks the joints whose distance to their parent stays fixed while the track plays: bones.
  // A child that moves freely (the Bandai files' hips under a static ground root) is not one.
  runtime::Status FindBones(size_t i);

  const runtime::Database* db_ = nullptr;
  std::vector<Track> tracks_;
  // Where each track's figure stands.
  struct Placement {
    std::vector<uint8_t> bones;  // per joint: drawn as a bone to its parent
    size_t anchor = 0;           // the first joint with a bone: its hips or pelvis
    Eigen::Vector3f offset = Eigen::Vector3f::Zero();  // its lane minus its start centre
    Eigen::Vector3f start = Eigen::Vector3f::Zero();   // where the anchor stands at the start
  };
  std::vector<Placement> placements_;
  SyncMode sync_ = SyncMode::kMatchedRange;
  double time_ = 0, duration_ = 0;
  uint64_t generation_ = 0;
  Eigen::AlignedBox3f bounds_;
  std::vector<runtime::JointTransform> locals_;
  std::vector<Eigen::Affine3f> models_;
};

}  // namespace mocapdb::sample
