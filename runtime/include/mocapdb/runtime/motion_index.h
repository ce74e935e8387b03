#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mocapdb/runtime/skeleton.h"
#include "mocapdb/runtime/status.h"

namespace mocapdb::runtime {

// The paper's features (after Krüger et al.): positions of both hands, both feet and the head.
enum EndEffector : int { kLeftHand, kRightHand, kLeftFoot, kRightFoot, kHead, kEndEffectorCount };
constexpr int kFeatureDims = 3 * kEndEffectorCount;  // d = 15

// The world's up direction in a skeleton's model space. BVH and glTF say +Y; some tools write
// +Z (docs/motion_index.md, "Up").
enum class UpAxis : uint8_t { kPosX, kPosY, kPosZ, kNegX, kNegY, kNegZ };
constexpr int kUpAxisCount = 6;
const char* UpAxisName(UpAxis up);                      // "+x", "+y", ...
bool ParseUpAxis(const std::string& text, UpAxis* up);  // "+z", "z", "-Y", ... (any case)

// The joints the features are measured on, and the frame they are expressed in.
struct FeatureJoints {
  std::array<int, kEndEffectorCount> effectors{};
  int root = -1;              // lowest common ancestor of the five: the origin of the feature frame
  int left_hip = -1;          // the feet chains' first joints below their common ancestor: their
  int right_hip = -1;         // difference gives the body's left direction, hence its heading
  UpAxis up = UpAxis::kPosY;  // heights are measured along it, headings about it
  // The unit of the features: the legs' length (root to foot, in the rest pose), so motions of
  // skeletons of other sizes or units (cm, m, inches) compare by their shape. 1 keeps the
  // skeleton's own units: where the rest pose has no legs, and in databases before version 4.
  float leg_length = 1.0f;
  // False for a skeleton whose hands, feet and head were not found (a prop, a camera, a tail):
  // its clips are stored and streamed, but have no motion index and are never searched.
  bool indexed() const { return effectors[0] >= 0; }
  // Whether all eight joints are joints of a skeleton of `joint_count` (None's are not).
  bool fits(int joint_count) const {
    const auto in = [&](int j) { return j >= 0 && j < joint_count; };
    for (const int e : effectors) {
      if (!in(e)) return false;
    }
    return in(root) && in(left_hip) && in(right_hip);
  }
  static FeatureJoints None() {
    FeatureJoints f;
    f.effectors.fill(-1);
    return f;
  }
};

// Finds the joints from their names (case-insensitive): hand or wrist, foot or ankle (toe as a
// fallback), head; a side from "left"/"right" or an l/r marker ("Hand_L", "l_hand", "LHand"). Among
// several candidates the one closest to the root wins (so "LeftHand" beats "LeftHandIndex1").
// Where the names do not give all five, the skeleton's shape gives them (a humanoid's tree splits
// at the hips and at the chest; docs/motion_index.md), from the skeleton alone, so every clip of
// one skeleton gets the same joints. Non-empty override names replace either joint by joint. A
// joint that neither finds is an error that names it. `leg_length` is measured too (RestLegLength).
Status FindFeatureJoints(const Skeleton& skeleton,
                         const std::array<std::string, kEndEffectorCount>& overrides,
                         FeatureJoints* out);

// The mean length of the two leg chains, from the feature root to each foot, in the skeleton's
// rest pose (a sum of the model-space distances between consecutive joints: no posture changes
// it); 1 where that is not a positive finite length with a finite inverse (every offset zero).
float RestLegLength(const Skeleton& skeleton, const FeatureJoints& joints);
// What a leg length must be to divide features by: positive and finite, with a finite inverse.
inline bool ValidLegLength(float length) {
  return length > 0 && length <= std::numeric_limits<float>::max() &&
         1.0f / length <= std::numeric_limits<float>::max();
}

// What a motion says about its up axis: the feature root's offset from the feet's midpoint (the
// pelvis stands above the feet, a quadruped's too, whose head is as much ahead), over frames
// spread evenly through it (at most kUpEvidenceFrames per call; non-finite poses are skipped).
// Sums, so the evidence of many clips of one skeleton adds up (in a fixed order: the same bits).
struct UpEvidence {
  double sum[3] = {0, 0, 0};  // the offsets, summed
  double length_sum = 0;      // their lengths, summed
  uint64_t frames = 0;
  void Add(const UpEvidence& other);
};
constexpr uint32_t kUpEvidenceFrames = 64;
Status MeasureUpEvidence(const Skeleton& skeleton, const FeatureJoints& joints,
                         std::span<const float> values, UpEvidence* out);
// The signed axis nearest the mean offset, if the evidence is decisive: the mean offset at least
// half as long as the offsets are on average (the pelvis stays on one side of the feet) and within
// about 18 degrees of that axis (its component at least three times the other two together).
// Standing, walking and most of what mocap records decide it; lying, crawling and handstands
// alone may not, or may decide it wrong, hence evidence summed over a skeleton's clips.
std::optional<UpAxis> DecideUpAxis(const UpEvidence& evidence);

// FeatureJob's working memory for one joint: its model-space transform in kFeatureLanes frames
// at once, one array per matrix entry (rotation[3 * column + row], translation[row]), so that
// the kinematics run as loops over frames (SIMD).
constexpr int kFeatureLanes = 8;
struct FeatureLanes {
  float rotation[9][kFeatureLanes];
  float translation[3][kFeatureLanes];
};

// sin and cos of kFeatureLanes angles in degrees, as FeatureJob computes its rotations: reduced
// exactly by quarter turns, then polynomials, within a few ulp of the exact values and the same
// bits on every build (IEEE operations only); angles of 2^22 degrees and more, and non-finite
// ones, as std::sin and std::cos of their radians.
void SinCosDegrees(const float* degrees, float* sines, float* cosines);

// Features of a range of frames: for each frame, the five positions relative to the root joint,
// in a frame whose y is up (`joints->up`) and whose x points to the body's left (from right hip
// to left hip, projected on the ground), in leg lengths (`joints->leg_length`), so a motion has
// the same features wherever it happens, whichever way it faces and whatever the body's size.
// Output: 15 floats per frame computed. Scratch: joint_count FeatureLanes.
struct FeatureJob {
  const Skeleton* skeleton = nullptr;
  const FeatureJoints* joints = nullptr;
  std::span<const float> values;  // frame-major channel values
  std::span<float> output;
  std::span<FeatureLanes> scratch;
  std::span<const uint32_t> frames;  // the frames of `values` to compute, in order; empty: all
  Status Run() const;
};

// Per channel of the skeleton, 1 where FeatureJob reads it (every channel of the joints above
// the feature joints, the translation channels of those), else 0: the baker codes these first
// (ChannelLinks::lead), so a search decodes only them. Empty (no split) for joints that are not
// the skeleton's, such as FeatureJoints::None.
std::vector<uint8_t> FeatureChannels(const Skeleton& skeleton, const FeatureJoints& joints);

// The features of one pose from its joints' global transforms (kFeatureDims floats to `out`).
void FrameFeatures(std::span<const Eigen::Affine3f> globals, const FeatureJoints& joints,
                   float* out);

// The first frame of a feature curve (frames x kFeatureDims) holding a NaN or an infinity, or -1.
// Such a motion (a non-finite value where the features read it, which a glTF file can hold, or
// positions too large for float) cannot be searched: its windows through that frame cost NaN.
int64_t FirstNonFiniteFrame(std::span<const float> features);

// Error-driven curve simplification: starting from the first and last frame, repeatedly keeps the
// frame farthest from the linear interpolation of its kept neighbours, until `ratio` of the frames
// (at least 2) are kept. Returns the kept frame numbers, ascending.
std::vector<uint32_t> SimplifyCurve(std::span<const float> curve, int dims, double ratio);
// The same into caller-owned memory (no allocation once the vectors have grown).
struct SimplifySegment {
  double error;
  uint32_t a, b, split;
};
void SimplifyCurve(std::span<const float> curve, int dims, double ratio,
                   std::vector<uint32_t>* kept, std::vector<SimplifySegment>* heap);

// A clip's motion index (paper eq. 1-3): the leading eigenvalues of the features' covariance,
// kept until their accumulated weight exceeds acc_threshold, with their eigenvectors.
struct MotionIndex {
  std::vector<float> eigenvalues;   // m, descending
  std::vector<float> eigenvectors;  // m vectors of kFeatureDims floats, one after another
  int length() const { return static_cast<int>(eigenvalues.size()); }
  std::span<const float> vector(int i) const {
    return std::span<const float>(eigenvectors).subspan(size_t(i) * kFeatureDims, kFeatureDims);
  }
};
// Whether every eigenvalue and eigenvector entry is finite: one that is not would pass every
// EigenDis filter (no score compares below a threshold). The baker writes only such indexes, the
// reader and the search refuse others.
bool IsFinite(const MotionIndex& index);
constexpr double kAccThreshold = 0.9;

// Covariance (1/n, about the mean) of frames x kFeatureDims features. Fixed size: computing an
// index never touches the heap (beyond the index's own vectors).
using FeatureMatrix = Eigen::Matrix<double, kFeatureDims, kFeatureDims>;
FeatureMatrix FeatureCovariance(std::span<const float> features);
MotionIndex MotionIndexFromCovariance(const FeatureMatrix& covariance,
                                      double acc_threshold = kAccThreshold);
// In place: reuses `out`'s vectors.
void MotionIndexFromCovariance(const FeatureMatrix& covariance, double acc_threshold,
                               MotionIndex* out);
MotionIndex ComputeMotionIndex(std::span<const float> features,
                               double acc_threshold = kAccThreshold);

// A clip's index as the baker computes it (and a query must, to be comparable): on the feature
// curve simplified to `simplify_ratio` of its frames (SimplifyCurve). Optionally returns the
// simplified curve's covariance and frame count (the clustering pools them).
MotionIndex IndexFeatureCurve(std::span<const float> features, double simplify_ratio,
                              double acc_threshold, FeatureMatrix* covariance = nullptr,
                              uint32_t* kept_frames = nullptr);
// The same in place, with reusable working memory: allocation-free once warm.
struct CurveIndexScratch {
  std::vector<uint32_t> kept;
  std::vector<float> simplified;
  std::vector<SimplifySegment> heap;
};
void IndexFeatureCurve(std::span<const float> features, double simplify_ratio, double acc_threshold,
                       CurveIndexScratch* scratch, MotionIndex* out);

// EigenDis (paper eq. 4): sum over i of w_i * |corr(q_i, t_i)|, w_i the query's eigenvalues
// normalized over its index. |.| because an eigenvector's sign is arbitrary. Terms past the
// target's length count 0 (the target lacks that direction of motion). In [0, 1]; 1 for an index
// against itself; 0 for an empty query. Not symmetric (the query's weights), as in the paper.
double EigenDis(const MotionIndex& query, const MotionIndex& target);

}  // namespace mocapdb::runtime
