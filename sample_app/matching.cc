#include "matching.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "mocapdb/runtime/kinematics.h"
#include "mocapdb/runtime/root_motion.h"
#include "mocapdb/runtime/sampling.h"

namespace mocapdb::sample {

using runtime::Status;

namespace {
constexpr size_t kTransitionsKept = 64;  // the UI lists the latest
}  // namespace

Status MotionMatching::Start(const runtime::Database& db) {
  Stop();
  if (db_ != &db || store_ == nullptr) {
    auto store = std::make_unique<runtime::FeatureStore>();
    if (Status s = runtime::FeatureStore::Build(db, store.get()); !s.ok()) return s;
    db_ = &db;
    store_ = std::move(store);
  }
  transitions_.clear();
  last_ = {};
  MakeMatcher();
  if (Status s = matcher_->Validate(); !s.ok()) {
    matcher_.reset();
    return s;
  }
  return Status::Ok();
}

void MotionMatching::Stop() { matcher_.reset(); }

void MotionMatching::Restart() {
  if (active()) MakeMatcher();
}

void MotionMatching::MakeMatcher() {
  runtime::MatcherOptions options;
  // Lookups need an indexed skeleton to stand for the poses; they come in as feature points, so
  // which one does not matter.
  while (options.skeleton + 1 < db_->skeletons().size() &&
         !db_->feature_joints()[options.skeleton].indexed()) {
    ++options.skeleton;
  }
  matcher_ = std::make_unique<runtime::Matcher>(*db_, *store_, options);
}

Status MotionMatching::Step(uint32_t clip, double time, double dt,
                            std::optional<Transition>* next) {
  next->reset();
  if (!active()) return Status::Error("motion matching is not started");
  if (clip >= db_->clips().size()) return Status::Error("no clip " + std::to_string(clip));
  const runtime::DatabaseClip& c = db_->clips()[clip];
  const runtime::FeatureJoints& joints = db_->feature_joints()[c.skeleton];
  if (!db_->indexed(clip)) {
    return Status::Error("clip '" + c.name + "' has no hands, feet and head to match");
  }
  const runtime::Skeleton& skeleton = db_->skeletons()[c.skeleton];
  locals_.resize(size_t(skeleton.joint_count()));
  models_.resize(locals_.size());
  if (Status s = runtime::SampleClipJob{db_, clip, time, locals_}.Run(); !s.ok()) return s;
  if (Status s = runtime::LocalToModelJob{&skeleton, locals_, models_}.Run(); !s.ok()) return s;
  // Effectors, pelvis, left and right hip: what Matcher::PushPoints takes.
  std::array<Eigen::Vector3f, runtime::Matcher::kFeaturePoints> points;
  for (int e = 0; e < runtime::kEndEffectorCount; ++e) {
    points[size_t(e)] = models_[size_t(joints.effectors[size_t(e)])].translation();
  }
  points[runtime::kEndEffectorCount] = models_[size_t(joints.root)].translation();
  points[runtime::kEndEffectorCount + 1] = models_[size_t(joints.left_hip)].translation();
  points[runtime::kEndEffectorCount + 2] = models_[size_t(joints.right_hip)].translation();
  if (Status s = matcher_->PushPoints(points, joints.leg_length, joints.up, dt); !s.ok()) {
    return s;
  }
  const double end = double(c.frame_count - 1) * c.frame_time;
  if (end - time > lead) return Status::Ok();
  const uint32_t frame =
      uint32_t(std::min<double>(c.frame_count - 1, std::round(time / c.frame_time)));
  Transition t;
  if (Status s = Choose(clip, frame, &t); !s.ok()) return s;
  if (transitions_.size() == kTransitionsKept) transitions_.erase(transitions_.begin());
  transitions_.push_back(t);
  *next = t;
  return Status::Ok();
}

Status MotionMatching::Choose(uint32_t clip, uint32_t frame, Transition* out) {
  eligible_.assign(db_->clips().size(), 0);
  for (uint32_t k = 0; k < eligible_.size(); ++k) {
    eligible_[k] = k != clip && db_->indexed(k) && LongEnough(k, 0);
  }
  // The clip playing is left out: its own best window is the one playing, with nothing after.
  matcher_->SetCurrent(-1);
  if (steer && matcher_->pose_count() >= 2) {
    bool chosen = false;
    if (Status s = Steer(clip, frame, out, &chosen); !s.ok() || chosen) return s;
  }
  for (size_t attempt = 0; attempt < eligible_.size() && matcher_->pose_count() >= 2; ++attempt) {
    matcher_->SetEligible(eligible_);
    runtime::MatchResult r;
    if (Status s = matcher_->Lookup(&r); !s.ok()) return s;
    last_ = r;
    if (!r.found) break;
    if (LongEnough(r.clip, r.frame + 1)) {
      *out = {clip, frame, r.clip, r.frame + 1, r.cost, r.search_ms, 0};
      return TurnRate(r.clip, r.frame + 1, &out->turn);
    }
    eligible_[r.clip] = 0;  // its match leaves too little: the next best
  }
  // Nothing to go on with: the clip again from its start, as plain playback loops.
  *out = {clip, frame, clip, 0, std::numeric_limits<double>::infinity(), last_.search_ms, 0};
  return TurnRate(clip, 0, &out->turn);
}

bool MotionMatching::LongEnough(uint32_t k, uint32_t from) const {
  // Where a clip goes on, it must play at least `lead` seconds before the next choice.
  const runtime::DatabaseClip& c = db_->clips()[k];
  if (from >= c.frame_count) return false;
  return double(c.frame_count - 1 - from) * c.frame_time > 2 * lead;
}

Status MotionMatching::Steer(uint32_t clip, uint32_t frame, Transition* out, bool* chosen) {
  *chosen = false;
  matcher_->SetEligible(eligible_);
  size_t count = 0;
  if (Status s = matcher_->LookupCandidates(candidates_, &count, kSteerSlack); !s.ok()) return s;
  if (count == 0) return Status::Ok();
  last_ = candidates_[0];
  double best_miss = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < count; ++i) {
    const runtime::MatchResult& r = candidates_[i];
    if (!LongEnough(r.clip, r.frame + 1)) continue;  // too little left to play
    double rate = 0;
    if (Status s = TurnRate(r.clip, r.frame + 1, &rate); !s.ok()) return s;
    if (std::fabs(rate - steer_turn) < best_miss) {
      best_miss = std::fabs(rate - steer_turn);
      *out = {clip, frame, r.clip, r.frame + 1, r.cost, r.search_ms, rate};
      *chosen = true;
    }
  }
  return Status::Ok();
}

Status MotionMatching::TurnRate(uint32_t k, uint32_t frame, double* degrees_per_second) {
  const runtime::DatabaseClip& c = db_->clips()[k];
  const double from = frame * c.frame_time;
  const double to = std::min(from + 1.0, double(c.frame_count - 1) * c.frame_time);
  *degrees_per_second = 0;
  if (!(to > from)) return Status::Ok();
  locals_.resize(size_t(db_->skeletons()[c.skeleton].joint_count()));
  models_.resize(locals_.size());
  runtime::RootMotion m;
  if (Status s = runtime::SampleRootMotionJob{db_, k, from, to, locals_, models_, &m}.Run();
      !s.ok()) {
    return s;
  }
  *degrees_per_second = m.turn * (180 / std::numbers::pi) / (to - from);
  return Status::Ok();
}

}  // namespace mocapdb::sample
