// The paper's three-step retrieval (section 5) over an open database: group filtering and clip
// filtering by EigenDis on the two-level index, then decoding only the remaining candidates and
// ranking them by DTW on the feature curves. docs/search.md has the details and the measurements.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mocapdb/runtime/database.h"
#include "mocapdb/runtime/dtw.h"
#include "mocapdb/runtime/feature_bounds.h"
#include "mocapdb/runtime/motion_index.h"
#include "mocapdb/runtime/status.h"

namespace mocapdb::runtime {

// A motion prepared for search: its feature curve and its motion index, computed exactly as the
// baker computes a clip's (same features, same simplification, same AccThr).
struct Query {
  std::vector<float> features;  // frames x kFeatureDims
  double frame_time = 0;        // seconds between its frames (0: the database's)
  MotionIndex index;
  uint32_t frame_count() const { return uint32_t(features.size() / kFeatureDims); }
};

// Samples [begin, end) of a curve at the reference rate (end kAllSamples: to its end).
constexpr uint32_t kAllSamples = UINT32_MAX;
struct SampleSpan {
  uint32_t begin = 0, end = kAllSamples;
};

// Frames [begin, end) of a clip; end = kAllFrames means to the clip's end.
struct FrameRange {
  static constexpr uint32_t kAllFrames = UINT32_MAX;
  uint32_t begin = 0;
  uint32_t end = kAllFrames;
};

// From frame-major values on any skeleton whose feature joints are known (FindFeatureJoints);
// the database's parameters give the simplification ratio and AccThr. At least 2 frames.
Status PrepareQuery(const Skeleton& skeleton, const FeatureJoints& joints,
                    std::span<const float> values, double frame_time, FrameRange range,
                    const DatabaseParameters& parameters, Query* out);
// The feature joints of a clip from any importer, for a search of `db`: found by
// FindFeatureJoints (a non-empty name in end_effectors overrides the heuristic), and its up axis:
// `up` if given; else that of the database's skeleton if the clip's skeleton is one of them; else
// the clip's own motion's (DecideUpAxis) if decisive; else the one most of the database's clips
// have. Its unit is its own leg length (the database skeleton's if it is one; 1 for a database
// of a version before the unit). The error says so when the clip's skeleton lacks what the
// features need (the database cannot match it).
Status QueryFeatureJoints(const Database& db, const Clip& clip,
                          const std::array<std::string, kEndEffectorCount>& end_effectors,
                          std::optional<UpAxis> up, FeatureJoints* out);
// From a clip of any importer: its joints from QueryFeatureJoints, then as above; `joints`, if
// given, gets them (which up axis and unit the query was measured with).
Status PrepareQuery(const Database& db, const Clip& clip,
                    const std::array<std::string, kEndEffectorCount>& end_effectors,
                    FrameRange range, Query* out, std::optional<UpAxis> up = std::nullopt,
                    FeatureJoints* joints = nullptr);
// From a clip of the database: the whole clip decoded through its cache, or for a part that a
// search would match in parts (a clip at least Searcher::kPartsFrom times as long) only the
// restart blocks that hold it (Database::DecodeFeatureFrames).
Status PrepareQuery(const Database& db, uint32_t clip, FrameRange range, Query* out);

// DTW compares curves sampled at the database's reference frame time, whatever each clip's own
// rate: the frame time most of its clips share, times the whole number that brings it closest to
// 1/30 s from below (120 Hz clips are compared every fourth frame, 60 Hz every second, 50 Hz and
// 30 Hz at every frame). The database's is found once, at open, from its indexed clips.
double ReferenceFrameTime(const Database& db);
double ReferenceFrameTime(std::span<const double> frame_times);  // the baker's, before a database
// The frame of a clip nearest sample k, for samples `period` seconds apart. Past the last frame
// number (frames far shorter than the period) it saturates: wrapping round would bring later
// samples back onto the clip's frames, and a loop over them would never end.
inline uint32_t SampleFrame(uint32_t k, double period, double frame_time) {
  if (!(frame_time > 0)) return k;
  const double frame = std::round(double(k) * period / frame_time);
  return frame >= 0 && frame < double(UINT32_MAX) ? uint32_t(frame) : UINT32_MAX;  // NaN too
}
// A frame time of more than this many periods is not sampled (a frame every 2 s against a 30 Hz
// reference): no motion capture is that slow, and a few frames become millions of samples.
inline constexpr double kMaxSamplesPerFrame = 64;
// Whether `frames` frames `frame_time` apart can be sampled every `period` seconds: refused past
// the codec's frame limit, or past kMaxSamplesPerFrame samples of each frame (a damaged
// database, or clips whose frame times differ by orders of magnitude, would otherwise ask for
// billions of samples, or for millions of samples of a few frames, which DTW then compares with
// each other for hours). The baker refuses a clip that fails it at the database's reference
// rate, and the reader a database that holds one.
Status CheckSampling(size_t frames, double frame_time, double period);
// The frames of a feature curve (frames x kFeatureDims, `frame_time` apart) nearest every
// `period` seconds, into *out: how a query's curve, or the baker's, meets the reference rate.
// Sampling that CheckSampling refuses is an error.
Status ResampleCurve(std::span<const float> curve, double frame_time, double period,
                     std::vector<float>* out);
// The features of the frames nearest every `period` seconds of frame-major values, of every
// step-th of those samples (0, step, 2 step, ...); with `samples`, of samples.begin,
// samples.begin + step, ... below samples.end only.
Status SampledFeatures(const Skeleton& skeleton, const FeatureJoints& joints,
                       std::span<const float> values, double frame_time, double period,
                       std::span<FeatureLanes> scratch, std::vector<float>* out, uint32_t step = 1,
                       SampleSpan samples = {});

enum class SearchMethod : uint8_t {
  kProposed,    // group filter, clip filter, decode the candidates, DTW
  kNoFilter,    // decode every clip, DTW against all (the paper's "non-filtering")
  kNoDtw,       // the two filters alone, ranked by EigenDis ("non-DTW")
  kNoCompress,  // kProposed on clips held decoded in memory (a DecodedStore)
};
const char* SearchMethodName(SearchMethod method);
bool ParseSearchMethod(const std::string& name, SearchMethod* method);

// A cost factor searches take (SearchOptions::cost_factor): 0, none, or finite and at least 1
// (below 1 even the best hit would be cut).
inline bool ValidCostFactor(double factor) {
  return factor == 0 || (factor >= 1 && std::isfinite(factor));
}

struct SearchOptions {
  SearchMethod method = SearchMethod::kProposed;
  double group_threshold = 0.2;  // FilterThrLel1: groups scoring below are dropped
  double clip_threshold = 0.45;  // FilterThrLel2: clips scoring below are dropped
  int top_k = 5;
  // At most this many candidates (the best EigenDis scores) reach step 3; 0: all that pass.
  int max_candidates = 0;
  double band = 0.1;  // Sakoe-Chiba radius, fraction of the matched length (>= 1: no band)
  // DTW compares every dtw_step-th frame of the shorter curve with windows of the longer one
  // that start at any frame (1: every frame). The cost of one DTW is quadratic in the frames,
  // so 2 at 30 Hz makes step 3 about twice as cheap.
  int dtw_step = 2;
  // LB_Keogh before each window's DTW (DtwMatchJob::lb_keogh): the same hits; off by default,
  // where it measured slower (docs/search.md).
  bool lb_keogh = false;
  int exclude_clip = -1;  // leave one clip out (evaluation, or "find others like it")
  // Matched first (even when the filters drop it), its DTW cost multiplied by
  // first_clip_factor: the clip playing, with a bias toward it (< 1), whose cost then bounds
  // every later DTW.
  int first_clip = -1;
  double first_clip_factor = 1.0;
  // Where in first_clip the match is expected to end (the frame playing; -1: unknown): that
  // window is evaluated first.
  int64_t first_clip_frame = -1;
  std::span<const uint8_t> eligible;  // per clip, 0 = never returned; empty = every clip
  // Only hits whose DTW cost (per compared frame, after first_clip_factor) is below max_cost
  // and at most cost_factor times the best hit's (at least 1; 0: no such cap): the bounds and DTW
  // prune against the caps as soon as they are known, far more than against the K-th best cost
  // where most of the K are not close to the best (Matcher::LookupCandidates). Not for kNoDtw.
  double max_cost = std::numeric_limits<double>::infinity();
  double cost_factor = 0;  // ValidCostFactor
  // kProposed and kNoCompress: bound each candidate's cost from the database's feature boxes
  // (feature_bounds.h) before decoding it, match in the order of the bounds, and stop decoding
  // when the bound reaches the K-th best cost. The hits are the same; off: every candidate is
  // decoded (also when the database has no bounds).
  bool use_bounds = true;
  // With the bounds, a candidate at least 16 windows long (Searcher::kPartsFrom; a window: the
  // samples one alignment with the query spans) is decoded and matched in parts,
  // lowest stored bound first, and only where a window can still beat the best: a short query
  // against long clips decodes a part of each (docs/search.md). The same hits (among windows of
  // exactly equal cost another may be reported); off: whole candidates.
  bool decode_parts = true;
};

struct SearchHit {
  uint32_t clip = 0;
  double score = 0;                         // EigenDis of the query against the clip's index
  double dtw = 0;                           // DTW cost per matched frame (NaN for kNoDtw)
  uint32_t start_frame = 0, end_frame = 0;  // matched frames [start, end) of the clip
};

struct SearchStats {
  double group_filter_ms = 0, clip_filter_ms = 0, bounds_ms = 0, decode_ms = 0, features_ms = 0,
         dtw_ms = 0, total_ms = 0;
  uint32_t groups = 0, groups_passed = 0;       // step 1
  uint32_t clips_scored = 0, clips_passed = 0;  // step 2 (clips of the passing groups)
  uint32_t clips_matched = 0;                   // step 3: decoded and matched by DTW
  uint32_t clips_bounded = 0;  // step 3: skipped by their stored bounds, never decoded
  uint32_t clips_partial = 0;  // of clips_matched: matched in parts (decode_parts)
  DtwCounters dtw;
};

// Clips decoded once and held in memory, for kNoCompress. Read-only once loaded: any number of
// searchers may share one.
class DecodedStore {
 public:
  static Status Load(const Database& db, DecodedStore* out);
  std::span<const float> values(uint32_t clip) const { return values_[clip]; }
  size_t clip_count() const { return values_.size(); }
  size_t bytes() const;

 private:
  std::vector<std::vector<float>> values_;
};

// The feature curve of every clip at the reference rate, computed once (each clip's feature
// channels decoded once): what a game keeps in memory to match against, 15 floats a frame (1/9
// of the decoded Bandai clips). Read-only once built; any number of searchers may share one.
class FeatureStore {
 public:
  static Status Build(const Database& db, FeatureStore* out);
  double period() const { return period_; }
  size_t clip_count() const { return curves_.size(); }
  std::span<const float> curve(uint32_t clip) const { return curves_[clip]; }
  // The curve's per-dimension range (CurveBox): upper, then lower, kFeatureDims floats each.
  const float* box(uint32_t clip) const { return &boxes_[size_t(clip) * 2 * kFeatureDims]; }
  size_t bytes() const;

 private:
  double period_ = 0;
  std::vector<std::vector<float>> curves_;
  std::vector<float> boxes_;
};

// Runs searches on one database. A Searcher holds the working memory of one search at a time:
// use one per thread. The Database (and the DecodedStore) are shared: any number of Searchers
// on any threads may use the same ones at once (the database's decoded-clip cache is the only
// shared mutable state, behind its mutex). After the first searches no heap allocation is made
// per search, except what the database does when it reads and decodes a clip (and a long
// candidate's frames past kPartBufferKept bytes, which are not kept).
class Searcher {
 public:
  // A candidate at least this many of the query's windows long is matched in parts
  // (SearchOptions::decode_parts).
  static constexpr uint32_t kPartsFrom = 16;
  // With a FeatureStore, step 3 matches the stored curves (nothing decoded, nothing computed):
  // the motion-matching setting.
  explicit Searcher(const Database& db, const DecodedStore* store = nullptr,
                    const FeatureStore* features = nullptr)
      : db_(db),
        store_(store),
        feature_store_(features),
        reference_frame_time_(ReferenceFrameTime(db)) {}
  // Hits best first (lowest DTW cost; kNoDtw: highest EigenDis), at most top_k.
  Status Search(const Query& query, const SearchOptions& options, std::vector<SearchHit>* hits,
                SearchStats* stats);

  // A clip reaching step 3 (working data of Search).
  struct Candidate {
    uint32_t clip;
    double score;
    double bound = 0;  // lower bound on its DTW cost: coarse, then banded (0: none)
    // `bound` is the banded one (else coarse, or where the banded one was stopped early)
    bool refined = false;
    // A clip matched in parts: its window groups' bounds from the banded bound, in
    // kept_groups_[groups] (-1: none), so that MatchParts does not compute them again.
    int32_t groups = -1;
  };

 private:
  // Fills each candidate's coarse bound from its stored feature boxes; false when the bounds are
  // not used (option, method, database without them) or could skip nothing (at most K
  // candidates).
  bool BoundCandidates(std::span<const float> query_curve, const SearchOptions& options);
  // The candidate's banded bound, or one step toward it (search_bounds.cc): `ratio` is the
  // largest cost / bound of the hits so far while fewer than K are in.
  void RefineBound(std::span<const float> query_curve, const SearchOptions& options,
                   double threshold, double ratio, Candidate* cand);
  // Whether the stored bounds are used (option, method, database, rate).
  bool BoundsApply(const SearchOptions& options) const;
  // The candidate's boxes into boxes_ (false: none, or the clip playing). Only the box of all
  // samples where the clip has at least `whole_box_from` samples (BoxBoundJob::Coarse's need).
  bool DecodeBoxes(uint32_t clip, const SearchOptions& options,
                   uint32_t whole_box_from = UINT32_MAX);
  // Its banded bound (BoxBoundJob::Run), abandoned at `limit`.
  // With `groups`, also the bound of each group of window starts (BoxBoundJob::group_bounds).
  double CandidateBound(std::span<const float> query_curve, uint32_t clip,
                        const SearchOptions& options, double limit,
                        std::vector<double>* groups = nullptr);
  // Decodes one candidate, matches it by DTW and admits its hit; *threshold is the cost a hit
  // must beat, lowered as hits come in.
  Status MatchCandidate(const Query& query, std::span<const float> query_curve,
                        const Candidate& cand, const SearchOptions& options,
                        std::vector<SearchHit>* hits, SearchStats* stats, double* threshold);
  Status MatchCandidates(const Query& query, const SearchOptions& options,
                         std::vector<SearchHit>* hits, SearchStats* stats);
  // The candidate's curve at every step-th sample, from the feature store or decoded and
  // computed, and its box (of every sample when step is 1: the only case that reads it).
  Status CandidateCurve(uint32_t clip, const SearchOptions& options, uint32_t step,
                        std::span<const float>* curve, const float** box, SearchStats* stats);
  // Samples `part` of a clip matched in parts (MatchParts): the restart blocks and features it
  // needs that are not in part_values_ and part_features_ yet decoded and computed.
  Status PartCurve(uint32_t clip, const SearchOptions& options, SampleSpan part,
                   std::span<const float>* curve, SearchStats* stats);
  // The best window of `longer` (all samples, its box given) for `shorter` (every stride-th
  // sample) through every phase, `first_phase` first with `hint`: not found() unless below
  // `threshold`; *phase gets its phase.
  WindowMatch MatchPhases(std::span<const float> shorter, std::span<const float> longer,
                          const float* longer_box, uint32_t first_phase, int64_t hint,
                          const SearchOptions& options, double threshold, SearchStats* stats,
                          uint32_t* phase);
  // A clip at least kPartsFrom windows long (SearchOptions::decode_parts): its windows in groups
  // by their stored bounds, each part decoded and matched lowest bound first until the bound
  // reaches the threshold or the clip's best so far. kWhole where it does not apply (the caller
  // matches the clip whole); kBounded where every group's bound reaches `threshold` (nothing
  // decoded); else kMatched, with *best (below `threshold`, or not found) and *best_first, the
  // window's first sample.
  enum class PartsResult : uint8_t { kWhole, kMatched, kBounded };
  // `known_groups`: the clip's group bounds from the candidate's banded bound (each a bound of
  // its group, whatever the limit that bound stopped at), or null.
  Status MatchParts(std::span<const float> query_curve, uint32_t clip, const SearchOptions& options,
                    double threshold, const std::vector<double>* known_groups, WindowMatch* best,
                    uint32_t* best_first, SearchStats* stats, PartsResult* result);
  // The samples of `clip`'s stored bounds when MatchParts matches it in parts (it is at least
  // kPartsFrom of the query's windows long), else 0.
  uint32_t PartsSamples(uint32_t clip, size_t query_samples, const SearchOptions& options) const;
  static constexpr size_t kPartBufferKept = size_t{16} << 20;  // bytes of part_values_ kept

  const Database& db_;
  const DecodedStore* store_;
  const FeatureStore* feature_store_;
  double reference_frame_time_;
  std::vector<Candidate> candidates_;
  std::vector<float> features_, query_features_, shorter_, longer_;
  std::vector<FeatureLanes> transforms_;
  std::shared_ptr<const std::vector<float>> decoded_;
  // A clip matched in parts: its feature channels and features where decoded and computed. The
  // channels' floats are left unset when allocated (only decoded blocks are read): a long take's
  // buffer, which is not kept, then costs the pages its parts touch, not a clip's worth of zeros.
  std::unique_ptr<float[]> part_values_;
  size_t part_values_size_ = 0;
  std::vector<float> part_features_;
  std::vector<uint8_t> block_done_, sample_done_;
  std::vector<double> group_bounds_;  // per group of window starts (BoxBoundJob)
  // Candidates' group bounds (Candidate::groups), kept_used_ of them this search; kept
  // between searches, so that a steady state allocates nothing.
  std::vector<std::vector<double>> kept_groups_;
  size_t kept_used_ = 0;
  // Until K hits are in: the K least banded bounds so far (a max-heap), whose largest sets how far
  // a banded bound is computed (MatchCandidates).
  std::vector<double> least_bounds_;
  std::vector<uint32_t> group_order_;
  std::vector<uint8_t> covered_;
  float box_[2 * kFeatureDims], query_box_[2 * kFeatureDims];
  DtwScratch dtw_;
  FeatureBoxes boxes_;
  BoxBoundScratch bound_scratch_;
  double bounds_ms_ = 0;
};

}  // namespace mocapdb::runtime
