#include "mocapdb/runtime/matcher.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

namespace mocapdb::runtime {

Matcher::Matcher(const Database& db, const FeatureStore& store, const MatcherOptions& options)
    : db_(db),
      store_(store),
      options_(options),
      searcher_(db, nullptr, &store),
      worker_searcher_(db, nullptr, &store) {
  // The query is sampled at the database's reference rate (the search compares in seconds).
  frame_time_ = ReferenceFrameTime(db);
  const size_t capacity = size_t(std::ceil(std::max(options_.window_seconds, 0.0) *
                                           std::max(options_.max_pose_rate, 1.0))) +
                          2;
  features_.resize(capacity * kFeatureDims);
  times_.resize(capacity);
  if (options_.skeleton < db.skeletons().size()) {
    globals_.resize(size_t(db.skeletons()[options_.skeleton].joint_count()));
  }
  const size_t samples = size_t(std::lround(options_.window_seconds / frame_time_)) + 1;
  query_.features.reserve(samples * kFeatureDims);
  worker_query_.features.reserve(samples * kFeatureDims);
}

Matcher::~Matcher() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (worker_.joinable()) worker_.join();
}

// The poses' skeleton must be the database's and have feature joints.
Status Matcher::CheckSkeleton() const {
  if (options_.skeleton >= db_.skeletons().size()) {
    return Status::Error("matcher: the database has no skeleton " +
                         std::to_string(options_.skeleton));
  }
  if (!db_.feature_joints()[options_.skeleton].indexed()) {
    return Status::Error("matcher: skeleton " + std::to_string(options_.skeleton) +
                         " has no feature joints (no hands, feet and head were found on it)");
  }
  return Status::Ok();
}

Status Matcher::Validate() const {
  if (Status s = CheckSkeleton(); !s.ok()) return s;
  if (!(options_.window_seconds > 0) || !std::isfinite(options_.window_seconds)) {
    return Status::Error("matcher: the window must be a positive number of seconds");
  }
  if (store_.clip_count() != db_.clips().size()) {
    return Status::Error("matcher: the feature store is not the database's");
  }
  if (options_.search.method != SearchMethod::kProposed &&
      options_.search.method != SearchMethod::kNoFilter) {
    return Status::Error("matcher: only the proposed and nofilter methods rank by DTW");
  }
  return Status::Ok();
}

Status Matcher::PushPose(std::span<const JointTransform> locals, double dt) {
  if (Status s = CheckSkeleton(); !s.ok()) return s;
  const Skeleton& skeleton = db_.skeletons()[options_.skeleton];
  if (locals.size() != size_t(skeleton.joint_count()) || globals_.size() != locals.size()) {
    return Status::Error("matcher: a pose has " + std::to_string(locals.size()) +
                         " joints, the skeleton " + std::to_string(skeleton.joint_count()));
  }
  for (size_t j = 0; j < locals.size(); ++j) {
    const JointTransform& t = locals[j];
    Eigen::Affine3f local =
        Eigen::Translation3f(t.translation) * t.rotation.normalized() * Eigen::Scaling(t.scale);
    const int parent = skeleton.parents[j];
    globals_[j] = parent < 0 ? local : globals_[size_t(parent)] * local;
  }
  return Push(globals_, db_.feature_joints()[options_.skeleton], dt);
}

Status Matcher::PushPoints(std::span<const Eigen::Vector3f> points, float leg_length, UpAxis up,
                           double dt) {
  if (points.size() != size_t(kFeaturePoints)) {
    return Status::Error("matcher: " + std::to_string(points.size()) + " feature points, not " +
                         std::to_string(kFeaturePoints));
  }
  if (!ValidLegLength(leg_length)) {
    return Status::Error("matcher: the leg length must be positive and finite");
  }
  if (uint8_t(up) >= kUpAxisCount) return Status::Error("matcher: no such up axis");
  for (const Eigen::Vector3f& p : points) {
    if (!p.allFinite()) return Status::Error("matcher: a feature point is not finite");
  }
  // The points as the joints of a rig of their own: effectors 0-4, pelvis 5, hips 6 and 7.
  FeatureJoints joints;
  for (int e = 0; e < kEndEffectorCount; ++e) joints.effectors[size_t(e)] = e;
  joints.root = kEndEffectorCount, joints.left_hip = kEndEffectorCount + 1;
  joints.right_hip = kEndEffectorCount + 2;
  joints.up = up;
  joints.leg_length = leg_length;
  std::array<Eigen::Affine3f, kFeaturePoints> globals;
  for (size_t k = 0; k < globals.size(); ++k) {
    globals[k] = Eigen::Affine3f(Eigen::Translation3f(points[k]));
  }
  return Push(globals, joints, dt);
}

Status Matcher::Push(std::span<const Eigen::Affine3f> globals, const FeatureJoints& joints,
                     double dt) {
  if (!(dt >= 0) || !std::isfinite(dt)) return Status::Error("matcher: dt must be >= 0");
  const double now = now_ + (count_ == 0 ? 0 : dt);
  if (!std::isfinite(now)) return Status::Error("matcher: the poses' time is not finite");
  // A pose whose features are not finite (a NaN from a physics step, a position too large
  // for float) is refused before it enters the history, where it would spoil every lookup of the
  // window.
  std::array<float, kFeatureDims> f;
  FrameFeatures(globals, joints, f.data());
  if (FirstNonFiniteFrame(f) >= 0) {
    return Status::Error("matcher: the pose's features are not finite");
  }
  const size_t capacity = times_.size();
  const size_t slot = count_ == 0 ? 0 : (head_ + 1) % capacity;
  std::copy(f.begin(), f.end(), features_.begin() + ptrdiff_t(slot * kFeatureDims));
  now_ = now;
  times_[slot] = now_;
  head_ = slot;
  count_ = std::min(count_ + 1, capacity);
  return Status::Ok();
}

Status Matcher::WindowQuery(Query* query) {
  if (count_ < 2) return Status::Error("matcher: needs at least 2 poses");
  const size_t capacity = times_.size();
  const size_t oldest = (head_ + capacity - (count_ - 1)) % capacity;
  const double span = std::min(options_.window_seconds, now_ - times_[oldest]);
  const size_t samples = size_t(std::floor(span / frame_time_ + 1e-9)) + 1;
  if (samples < 2) return Status::Error("matcher: the poses span less than one frame");
  query->features.resize(samples * kFeatureDims);
  query->frame_time = frame_time_;
  // Resample the history at the database's frame rate, newest last, linearly between poses.
  size_t i = oldest;  // the pose at or before the sample time
  for (size_t k = 0; k < samples; ++k) {
    const double t = now_ - double(samples - 1 - k) * frame_time_;
    size_t next = (i + 1) % capacity;
    while (i != head_ && times_[next] <= t) i = next, next = (i + 1) % capacity;
    float* out = &query->features[k * kFeatureDims];
    const float* a = &features_[i * kFeatureDims];
    if (i == head_ || times_[next] <= times_[i]) {
      std::copy(a, a + kFeatureDims, out);
      continue;
    }
    const float* b = &features_[next * kFeatureDims];
    const float w = float(std::clamp((t - times_[i]) / (times_[next] - times_[i]), 0.0, 1.0));
    for (int d = 0; d < kFeatureDims; ++d) out[d] = a[d] + w * (b[d] - a[d]);
  }
  IndexFeatureCurve(query->features, db_.parameters().simplify_ratio,
                    db_.parameters().acc_threshold, &index_scratch_, &query->index);
  return Status::Ok();
}

Status Matcher::Run(const Query& query, const SearchOptions& options, int current, int64_t frame,
                    Searcher* searcher, std::vector<SearchHit>* hits, std::span<MatchResult> out,
                    size_t* count) const {
  const auto t0 = std::chrono::steady_clock::now();
  // The best matches only; the clip playing is matched first with its bias, so its cost bounds
  // the others from the start.
  SearchOptions o = options;
  o.top_k = int(std::max<size_t>(out.size(), 1));
  o.first_clip = current;
  o.first_clip_factor = options_.current_clip_bias;
  o.first_clip_frame = frame;
  SearchStats stats;
  if (Status s = searcher->Search(query, o, hits, &stats); !s.ok()) return s;
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  *count = std::min(hits->size(), out.size());
  for (size_t i = 0; i < out.size(); ++i) {
    MatchResult r;
    if (i < *count) {
      const SearchHit& h = (*hits)[i];
      r.found = true;
      r.clip = h.clip;
      r.cost = h.dtw;
      r.frame = h.end_frame > 0 ? h.end_frame - 1 : 0;
    }
    r.search_ms = ms;
    out[i] = r;
  }
  return Status::Ok();
}

Status Matcher::Lookup(MatchResult* out) {
  size_t count = 0;
  return LookupCandidates(std::span<MatchResult>(out, 1), &count);
}

namespace {
Status CheckCandidates(size_t count, double cost_factor) {
  if (count == 0) return Status::Error("matcher: no room for a result");
  if (count > Matcher::kMaxCandidates) {
    return Status::Error("matcher: " + std::to_string(count) + " candidates asked for, at most " +
                         std::to_string(Matcher::kMaxCandidates));
  }
  if (!ValidCostFactor(cost_factor)) {  // the search says the same; this says it now
    return Status::Error("matcher: the cost factor must be 0 (the options') or at least 1");
  }
  return Status::Ok();
}
}  // namespace

Status Matcher::LookupCandidates(std::span<MatchResult> out, size_t* count, double cost_factor) {
  *count = 0;
  if (Status s = CheckCandidates(out.size(), cost_factor); !s.ok()) return s;
  if (Status s = Validate(); !s.ok()) return s;
  if (Status s = WindowQuery(&query_); !s.ok()) return s;
  SearchOptions o = options_.search;
  if (cost_factor != 0) o.cost_factor = cost_factor;
  if (Status s = Run(query_, o, current_clip_, current_frame_, &searcher_, &hits_, out, count);
      !s.ok()) {
    return s;
  }
  std::lock_guard<std::mutex> lock(mutex_);  // the worker counts too
  ++sequence_;
  for (MatchResult& r : out) r.sequence = sequence_;
  return Status::Ok();
}

Status Matcher::RequestLookup(size_t count, double cost_factor) {
  if (Status s = CheckCandidates(count, cost_factor); !s.ok()) return s;
  if (Status s = Validate(); !s.ok()) return s;
  if (Status s = WindowQuery(&query_); !s.ok()) return s;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    worker_query_.features.assign(query_.features.begin(), query_.features.end());
    worker_query_.index.eigenvalues.assign(query_.index.eigenvalues.begin(),
                                           query_.index.eigenvalues.end());
    worker_query_.index.eigenvectors.assign(query_.index.eigenvectors.begin(),
                                            query_.index.eigenvectors.end());
    worker_options_ = options_.search;  // the caller may change its own meanwhile
    if (cost_factor != 0) worker_options_.cost_factor = cost_factor;
    worker_count_ = count;
    // The eligible clips too: the span is the caller's, who may change it during the lookup.
    worker_masked_ = !options_.search.eligible.empty();
    worker_eligible_.assign(options_.search.eligible.begin(), options_.search.eligible.end());
    worker_current_ = current_clip_;
    worker_frame_ = current_frame_;
    pending_ = true;
    if (!worker_.joinable()) worker_ = std::thread([this] { WorkerLoop(); });
  }
  wake_.notify_one();
  return Status::Ok();
}

Status Matcher::Poll(MatchResult* out) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!worker_status_.ok()) return worker_status_;
  *out = worker_results_[0];
  return Status::Ok();
}

Status Matcher::PollCandidates(std::span<MatchResult> out, size_t* count) {
  std::lock_guard<std::mutex> lock(mutex_);
  *count = 0;
  if (!worker_status_.ok()) return worker_status_;
  *count = std::min(worker_found_, out.size());
  std::copy_n(worker_results_.begin(), *count, out.begin());
  return Status::Ok();
}

void Matcher::WorkerLoop() {
  Query query;
  std::vector<uint8_t> eligible;     // swapped with the request's, as the query is
  std::vector<MatchResult> results;  // swapped with the latest finished
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return stop_ || pending_; });
    if (stop_) return;
    pending_ = false;
    std::swap(query, worker_query_);  // the next request fills the other one
    std::swap(eligible, worker_eligible_);
    SearchOptions options = worker_options_;
    options.eligible =
        worker_masked_ ? std::span<const uint8_t>(eligible) : std::span<const uint8_t>();
    const int current = worker_current_;
    const int64_t frame = worker_frame_;
    results.resize(worker_count_);  // grows to the largest request, then allocates no more
    lock.unlock();
    size_t found = 0;
    Status status =
        Run(query, options, current, frame, &worker_searcher_, &worker_hits_, results, &found);
    lock.lock();
    worker_status_ = status;
    if (status.ok()) {
      ++sequence_;
      for (MatchResult& r : results) r.sequence = sequence_;
      std::swap(results, worker_results_);
      worker_found_ = found;
    }
  }
}

}  // namespace mocapdb::runtime
