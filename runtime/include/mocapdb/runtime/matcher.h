// Motion matching during gameplay: the character's recent poses as a query, looked up with the
// three-step search against feature curves held in memory (docs/integration.md).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <span>
#include <thread>
#include <vector>

#include "mocapdb/runtime/kinematics.h"
#include "mocapdb/runtime/search.h"

namespace mocapdb::runtime {

struct MatcherOptions {
  uint32_t skeleton = 0;           // the database skeleton the poses are on
  double window_seconds = 1.0;     // how much recent motion the query holds
  double max_pose_rate = 240.0;    // poses per second the history is sized for
  double current_clip_bias = 0.9;  // cost factor for the clip playing (1: no bias)
  SearchOptions search;            // thresholds, K, band, DTW step
};

struct MatchResult {
  bool found = false;
  uint32_t clip = 0;
  uint32_t frame = 0;  // the clip frame matching the newest pose: continue from here
  double cost = 0;     // DTW cost per compared frame (after the bias)
  double search_ms = 0;
  uint64_t sequence = 0;  // counts lookups; a polled result with a new number is new
};

// Feed it the character's pose every frame; Lookup finds the best continuation for the recent
// window. Steady state (history full, search memory grown) allocates nothing. One thread drives a
// Matcher; with StartWorker, lookups run on a thread the matcher owns and are polled.
class Matcher {
 public:
  Matcher(const Database& db, const FeatureStore& store, const MatcherOptions& options);
  ~Matcher();
  Matcher(const Matcher&) = delete;
  Matcher& operator=(const Matcher&) = delete;
  Status Validate() const;

  // Local transforms of the skeleton's joints, `dt` seconds after the previous pose.
  Status PushPose(std::span<const JointTransform> locals, double dt);
  // The same pose as a character on a rig of its own sees it, with no retargeting: the
  // model-space positions of its five end effectors (EndEffector order), its pelvis (the
  // features' origin) and its left and right hips (their line gives its heading), its leg length
  // in the same units (pelvis to foot along the bones) and its up axis (non-finite points are an
  // error). The features are in leg lengths, so the rig, its size and its units need not be the
  // database's.
  static constexpr int kFeaturePoints = kEndEffectorCount + 3;
  Status PushPoints(std::span<const Eigen::Vector3f> points, float leg_length, UpAxis up,
                    double dt);
  // The clip playing and, if known, its frame now (-1: unknown): the bias goes to the clip, and
  // the window ending at that frame is matched first.
  void SetCurrent(int clip, int64_t frame = -1) { current_clip_ = clip, current_frame_ = frame; }
  // Only clips with a non-zero entry are returned (empty: all). The span must outlive the
  // synchronous lookups that read it; RequestLookup copies it for the worker, so the caller may
  // change it while a lookup runs there.
  void SetEligible(std::span<const uint8_t> eligible) { options_.search.eligible = eligible; }
  size_t pose_count() const { return count_; }
  // The recent window resampled at the database's frame rate, as a query.
  Status WindowQuery(Query* out);

  // Synchronous lookup on the current window.
  Status Lookup(MatchResult* out);
  // The most continuations one lookup returns (a game steers among a few; a search for many
  // more is a search, not a lookup).
  static constexpr size_t kMaxCandidates = 64;
  // The same with the best continuations, best first, one per clip (each its best window): at
  // most out.size() (up to kMaxCandidates) of them, `*count` found, and with a `cost_factor` (>= 1;
  // 0: the options' search.cost_factor) only those costing at most that many times the best one
  // (SearchOptions::cost_factor: that cap prunes as soon as a close match is known). For a game
  // that chooses among the close
  // ones by a goal of its own, such as where each one goes (its root motion after `frame`:
  // SampleCharacterFrameJob, RootMotionBetween). They share one `sequence`.
  Status LookupCandidates(std::span<MatchResult> out, size_t* count, double cost_factor = 0);
  // Asynchronous: the worker thread (started on first use) looks up a snapshot of the window,
  // the best `count` continuations as LookupCandidates finds them (1: Lookup's one); Poll returns
  // the best of the latest finished lookup (its `sequence` tells whether it is new), and
  // PollCandidates all of them (at most out.size()).
  Status RequestLookup(size_t count = 1, double cost_factor = 0);
  Status Poll(MatchResult* out);
  Status PollCandidates(std::span<MatchResult> out, size_t* count);

 private:
  Status CheckSkeleton() const;  // the poses' skeleton exists and has feature joints
  // Up to out.size() best matches into `out` (`*count` of them).
  Status Run(const Query& query, const SearchOptions& options, int current, int64_t frame,
             Searcher* searcher, std::vector<SearchHit>* hits, std::span<MatchResult> out,
             size_t* count) const;
  void WorkerLoop();
  // Appends one pose's features, computed from its joints' model-space transforms.
  Status Push(std::span<const Eigen::Affine3f> globals, const FeatureJoints& joints, double dt);

  const Database& db_;
  const FeatureStore& store_;
  MatcherOptions options_;
  int current_clip_ = -1;
  int64_t current_frame_ = -1;
  double frame_time_ = 1.0 / 30;  // the query's sampling: ReferenceFrameTime
  // History: newest at head_, `count_` valid entries, each kFeatureDims features and a time.
  std::vector<float> features_;
  std::vector<double> times_;
  size_t head_ = 0, count_ = 0;
  double now_ = 0;
  std::vector<Eigen::Affine3f> globals_;
  Query query_;
  CurveIndexScratch index_scratch_;
  Searcher searcher_;
  std::vector<SearchHit> hits_;
  uint64_t sequence_ = 0;

  // Worker state (guarded by mutex_).
  std::mutex mutex_;
  std::condition_variable wake_;
  std::thread worker_;
  bool stop_ = false, pending_ = false;
  Query worker_query_;
  SearchOptions worker_options_;
  std::vector<uint8_t> worker_eligible_;  // the request's copy of the eligible clips
  bool worker_masked_ = false;            // whether the request had any
  int worker_current_ = -1;
  int64_t worker_frame_ = -1;
  size_t worker_count_ = 1;                                                // the request's
  std::vector<MatchResult> worker_results_ = std::vector<MatchResult>(1);  // the latest finished
  size_t worker_found_ = 0;
  Searcher worker_searcher_;
  std::vector<SearchHit> worker_hits_;
  Status worker_status_;
};

}  // namespace mocapdb::runtime
