// Motion matching as a game runs it (docs/integration.md), on the clip the app plays: every frame
// the pose playing goes into a runtime::Matcher; when less than `lead` seconds of the clip are
// left, the best continuation among the other clips is looked up and played from the frame after
// its match, so the figure goes on moving from clip to clip. No OpenGL here.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <vector>

#include "mocapdb/runtime/matcher.h"

namespace mocapdb::sample {

struct Transition {
  uint32_t from_clip = 0, from_frame = 0;  // the frame playing when the next clip was chosen
  uint32_t to_clip = 0, to_frame = 0;      // where playback goes on
  double cost = 0;                         // the match's DTW cost (infinity: no match, a loop)
  double search_ms = 0;
  double turn = 0;  // degrees a second the next clip turns over its next second (left: positive)
};

class MotionMatching {
 public:
  // Builds the database's feature store (once per database) and a matcher; the history starts
  // empty. Errors leave it stopped.
  runtime::Status Start(const runtime::Database& db);
  void Stop();
  bool active() const { return matcher_ != nullptr; }
  // The history starts again (the clip playing was changed by hand); nothing when stopped.
  void Restart();

  // The pose of `clip` at `time`, `dt` seconds after the previous one, goes into the history;
  // near the clip's end *next is where playback goes on (else it is left empty).
  runtime::Status Step(uint32_t clip, double time, double dt, std::optional<Transition>* next);

  double lead = 0.5;  // seconds before a clip's end when the next one is chosen
  // Steering, as a game steers with its stick: among the best few continuations close to the
  // best (kSteerCandidates, cost at most kSteerSlack times the best one's: LookupCandidates'
  // cost factor), the one whose root motion over its next second turns closest to `steer_turn`
  // degrees a second (left: positive).
  static constexpr size_t kSteerCandidates = 8;
  static constexpr double kSteerSlack = 2.0;
  bool steer = false;
  double steer_turn = 0;
  const std::vector<Transition>& transitions() const { return transitions_; }
  const runtime::MatchResult& last_match() const { return last_; }

 private:
  // The next clip: the best continuation of the window among clips with at least `lead` seconds
  // after the match (a clip whose match leaves less is passed over and the lookup repeated).
  runtime::Status Choose(uint32_t clip, uint32_t frame, Transition* out);
  void MakeMatcher();  // a matcher with an empty history on the database's feature store
  // The steered choice among the candidates (false: none fits; Choose then looks up as without).
  runtime::Status Steer(uint32_t clip, uint32_t frame, Transition* out, bool* chosen);
  // Whether clip `k` played from `frame` lasts past the next choice (twice `lead`).
  bool LongEnough(uint32_t k, uint32_t from) const;
  // Degrees a second clip `k` turns over the second after `frame` (or what is left of it).
  runtime::Status TurnRate(uint32_t k, uint32_t frame, double* degrees_per_second);

  const runtime::Database* db_ = nullptr;
  std::unique_ptr<runtime::FeatureStore> store_;
  std::unique_ptr<runtime::Matcher> matcher_;
  // Poses are handed in as feature points, as a rig of its own would give them, so one history
  // runs on across clips of other skeletons.
  std::vector<runtime::JointTransform> locals_;
  std::vector<Eigen::Affine3f> models_;
  std::vector<uint8_t> eligible_;
  std::vector<Transition> transitions_;
  runtime::MatchResult last_;
  std::array<runtime::MatchResult, kSteerCandidates> candidates_;
};

}  // namespace mocapdb::sample
