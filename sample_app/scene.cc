#include "scene.h"

#include <algorithm>
#include <cmath>

#include "mocapdb/runtime/sampling.h"

namespace mocapdb::sample {

using runtime::Status;

Eigen::Matrix3f ViewRotation(runtime::UpAxis up) {
  const runtime::CharacterFrame f = runtime::ReferenceFrame(up);
  Eigen::Matrix3f r;
  r << f.left.transpose(), f.up.transpose(), f.forward.transpose();
  return r;
}

runtime::CharacterFrame Rotated(const runtime::CharacterFrame& frame,
                                const Eigen::Matrix3f& rotation) {
  runtime::CharacterFrame out;
  out.position = rotation * frame.position;
  out.left = rotation * frame.left;
  out.up = rotation * frame.up;
  out.forward = rotation * frame.forward;
  return out;
}

void Scene::Clear() {
  tracks_.clear();
  placements_.clear();
  time_ = duration_ = 0;
  bounds_.setEmpty();
  ++generation_;
}

Status Scene::Set(const runtime::Database* db, std::vector<Track> tracks, SyncMode sync) {
  Clear();
  db_ = db;
  tracks_ = std::move(tracks);
  sync_ = sync;
  duration_ = tracks_.empty() ? 0.0 : std::max(0.0, tracks_[0].end - tracks_[0].start);
  placements_.assign(tracks_.size(), {});
  // Lanes along x, as wide as the tallest skeleton, centred on the first track.
  std::vector<Eigen::AlignedBox3f> boxes(tracks_.size());
  float lane = 0;
  std::vector<Eigen::Vector3f> joints;
  for (size_t i = 0; i < tracks_.size(); ++i) {
    if (Status s = FindBones(i); !s.ok()) return s;
    if (Status s = TrackPose(i, 0.0, &joints); !s.ok()) return s;
    Placement& place = placements_[i];
    place.start = joints[place.anchor];
    // The figure is what its bones join (a static root far from the body is left out).
    const std::vector<int32_t>& parents = tracks_[i].skeleton->parents;
    for (size_t j = 0; j < joints.size(); ++j) {
      if (!place.bones[j]) continue;
      boxes[i].extend(joints[j]);
      boxes[i].extend(joints[size_t(parents[j])]);
    }
    if (boxes[i].isEmpty()) {
      for (const Eigen::Vector3f& p : joints) boxes[i].extend(p);
    }
    lane = std::max(lane, boxes[i].sizes().maxCoeff());
  }
  lane = lane > 0 ? lane * 0.9f : 1.0f;
  for (size_t i = 0; i < tracks_.size(); ++i) {
    const Eigen::Vector3f centre = boxes[i].center();
    // Query in the middle, results alternating right and left of it.
    const float slot = i == 0 ? 0.0f : float((i + 1) / 2) * (i % 2 ? 1.0f : -1.0f);
    Placement& place = placements_[i];
    place.offset = Eigen::Vector3f(slot * lane - centre.x(), 0.0f, -centre.z());
    place.start += place.offset;
    bounds_.extend(boxes[i].min() + place.offset);
    bounds_.extend(boxes[i].max() + place.offset);
  }
  return Status::Ok();
}

void Scene::set_time(double t) { time_ = std::clamp(t, 0.0, duration_); }

void Scene::Advance(double dt, double speed, bool loop) {
  if (duration_ <= 0) return;
  time_ += dt * speed;
  if (loop) {
    time_ = std::fmod(time_, duration_);
    if (time_ < 0) time_ += duration_;
  } else {
    time_ = std::clamp(time_, 0.0, duration_);
  }
}

double Scene::TrackTime(size_t i, double t) const {
  const Track& k = tracks_[i];
  if (i == 0 || duration_ <= 0) return k.start + t;
  if (sync_ == SyncMode::kMatchedRange) return k.start + t * (k.end - k.start) / duration_;
  return std::min(k.start + t, k.end);
}

Status Scene::TrackPose(size_t i, double t, std::vector<Eigen::Vector3f>* joints) {
  const Track& k = tracks_[i];
  const size_t n = size_t(k.skeleton->joint_count());
  locals_.resize(n);
  models_.resize(n);
  const double at = TrackTime(i, t);
  if (k.clip >= 0) {
    const runtime::SampleClipJob job{db_, uint32_t(k.clip), at, locals_};
    if (Status s = job.Run(); !s.ok()) return s;
  } else {
    const runtime::SampleValuesJob job{k.skeleton, k.values, k.frame_time, at, locals_};
    if (Status s = job.Run(); !s.ok()) return s;
  }
  if (k.aligned) runtime::MovePose(*k.skeleton, k.aligned->from, k.aligned->to, locals_);
  const runtime::LocalToModelJob to_model{k.skeleton, locals_, models_};
  if (Status s = to_model.Run(); !s.ok()) return s;
  joints->resize(n);
  const Eigen::Matrix3f view = ViewRotation(k.up);
  for (size_t j = 0; j < n; ++j) (*joints)[j] = view * models_[j].translation();
  return Status::Ok();
}

Status Scene::FindBones(size_t i) {
  const Track& k = tracks_[i];
  const std::vector<int32_t>& parents = k.skeleton->parents;
  const size_t n = parents.size();
  std::vector<float> shortest(n, 1e30f), longest(n, 0.0f);
  std::vector<Eigen::Vector3f> joints;
  constexpr int kSamples = 9;
  for (int s = 0; s < kSamples; ++s) {
    if (Status st = TrackPose(i, duration_ * s / (kSamples - 1), &joints); !st.ok()) return st;
    for (size_t j = 0; j < n; ++j) {
      if (parents[j] < 0) continue;
      const float d = (joints[j] - joints[size_t(parents[j])]).norm();
      shortest[j] = std::min(shortest[j], d);
      longest[j] = std::max(longest[j], d);
    }
  }
  // Joints without channels above every animated one are scene nodes (a glTF Armature, Z_UP):
  // they place the figure, no bone joins them to it.
  const runtime::Skeleton& sk = *k.skeleton;
  std::vector<uint8_t> scene_node(n, 0);
  for (size_t j = 0; j < n; ++j) {
    scene_node[j] = sk.channel_begin[j] == sk.channel_begin[j + 1] &&
                    (parents[j] < 0 || scene_node[size_t(parents[j])]);
  }
  Placement& place = placements_[i];
  place.bones.assign(n, 0);
  place.anchor = n;
  for (size_t j = 0; j < n; ++j) {
    place.bones[j] = parents[j] >= 0 && !scene_node[size_t(parents[j])] &&
                     longest[j] - shortest[j] <= 0.01f * longest[j];
    if (place.bones[j]) place.anchor = std::min(place.anchor, size_t(parents[j]));
  }
  if (place.anchor == n) place.anchor = 0;
  return Status::Ok();
}

Status Scene::CharacterFrameOf(size_t i, const runtime::FeatureJoints& joints,
                               runtime::CharacterFrame* out) {
  if (i >= tracks_.size() || !joints.fits(tracks_[i].skeleton->joint_count())) {
    return Status::Error("no track " + std::to_string(i) + " with these feature joints");
  }
  std::vector<Eigen::Vector3f> positions;
  if (Status s = TrackPose(i, time_, &positions); !s.ok()) return s;
  *out = Rotated(runtime::PoseCharacterFrame(models_, joints), ViewRotation(tracks_[i].up));
  return Status::Ok();
}

Status Scene::Evaluate(std::vector<Pose>* poses) {
  poses->resize(tracks_.size());
  for (size_t i = 0; i < tracks_.size(); ++i) {
    Pose& p = (*poses)[i];
    if (Status s = TrackPose(i, time_, &p.joints); !s.ok()) return s;
    const Placement& place = placements_[i];
    Eigen::Vector3f offset = place.offset;
    if (in_place && !p.joints.empty()) {
      // The anchor stays where it stood at the start, over the ground.
      offset.x() = place.start.x() - p.joints[place.anchor].x();
      offset.z() = place.start.z() - p.joints[place.anchor].z();
    }
    for (Eigen::Vector3f& j : p.joints) j += offset;
    p.parents = &tracks_[i].skeleton->parents;
    p.bones = &place.bones;
    p.color = tracks_[i].color;
  }
  return Status::Ok();
}

}  // namespace mocapdb::sample
