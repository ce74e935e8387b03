// The features of poses (FeatureJob): forward kinematics on the joints the five feature joints
// need, kFeatureLanes frames at a time, one float array per matrix entry, so that each step is a
// plain loop over frames that the compiler turns into SIMD.

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>

#include "mocapdb/runtime/kinematics.h"
#include "mocapdb/runtime/motion_index.h"

namespace mocapdb::runtime {
namespace {

constexpr int L = kFeatureLanes;

// The features of one pose, `position(joint, k)` giving component k of a joint's model-space
// position: one order of float operations, shared by FrameFeatures and FeatureJob. Positions are
// read into a frame whose y is the up axis, the two other axes following it in cyclic order (x, y,
// z for +Y; y, z, x for +Z) so that the frame stays right-handed, x and y turned around for a
// downward axis; multiplying by 1 is exact, so a +Y skeleton gets the bits it got before the axis
// (and a leg length of 1, the skeleton's own units, those it got before the unit).
template <class Position>
void PoseFeatures(const FeatureJoints& f, Position position, float* out) {
  const int y = int(f.up) % 3, x = (y + 2) % 3, z = (y + 1) % 3;
  const float sign = int(f.up) < 3 ? 1.0f : -1.0f;
  const float unit = 1.0f / f.leg_length;
  const auto at = [&](int joint, float* q) {
    q[0] = sign * position(joint, x), q[1] = sign * position(joint, y), q[2] = position(joint, z);
  };
  float origin[3], left_hip[3], right_hip[3];
  at(f.root, origin), at(f.left_hip, left_hip), at(f.right_hip, right_hip);
  float lx = left_hip[0] - right_hip[0], lz = left_hip[2] - right_hip[2];
  const float norm = std::sqrt(lx * lx + lz * lz);
  if (norm < 1e-6f) {  // hips stacked: keep world axes
    lx = 1, lz = 0;
  } else {
    lx /= norm, lz /= norm;
  }
  // x: the body's left (hips projected on the ground), y up, z = x cross y forward.
  for (int e = 0; e < kEndEffectorCount; ++e) {
    float effector[3];
    at(f.effectors[e], effector);
    const float dx = effector[0] - origin[0], dy = effector[1] - origin[1],
                dz = effector[2] - origin[2];
    out[3 * e + 0] = (dx * lx + dy * 0.0f + dz * lz) * unit;
    out[3 * e + 1] = dy * unit;
    out[3 * e + 2] = (dx * -lz + dy * 0.0f + dz * lx) * unit;
  }
}

// The angle is reduced exactly in degrees (a multiple of 90 off, exact below 2^22), then
// minimax polynomials on [-pi/4, pi/4] (Cephes' sinf and cosf), in a loop that vectorizes.
// Inlined into the kinematics: the angles gathered from the frames then stay in registers (a
// call would store them one by one and load them as vectors, which stalls).
[[gnu::always_inline]] inline void SinCosLanes(const float* __restrict degrees,
                                               float* __restrict sines, float* __restrict cosines) {
  constexpr float kRadians = std::numbers::pi_v<float> / 180.0f;
  constexpr float kExact = 4194304.0f;  // 2^22: q * 90 and d - q * 90 are exact below it
  for (int l = 0; l < L; ++l) {
    // 0 for the angles left to libm (NaN too), by a mask: a select would stop the SIMD.
    const uint32_t keep = 0u - uint32_t(std::fabs(degrees[l]) < kExact);
    const float d = std::bit_cast<float>(std::bit_cast<uint32_t>(degrees[l]) & keep);
    const int q = int(d * (1.0f / 90.0f) + std::copysign(0.5f, d));  // nearest quarter turn
    const float x = (d - float(q) * 90.0f) * kRadians;
    const float z = x * x;
    const float s = x + x * z * ((-1.9515295891e-4f * z + 8.3321608736e-3f) * z - 1.6666654611e-1f);
    const float c =
        1.0f - 0.5f * z +
        z * z * ((2.443315711809948e-5f * z - 1.388731625493765e-3f) * z + 4.166664568298827e-2f);
    // Quadrant q: odd ones swap sine and cosine, the sine is negated in quadrants 2 and 3, the
    // cosine in 1 and 2 (bit operations, not branches: the loop stays SIMD).
    const uint32_t swap = 0u - uint32_t(q & 1);
    const uint32_t sb = std::bit_cast<uint32_t>(s), cb = std::bit_cast<uint32_t>(c);
    sines[l] = std::bit_cast<float>(((cb & swap) | (sb & ~swap)) ^ (uint32_t(q & 2) << 30));
    cosines[l] = std::bit_cast<float>(((sb & swap) | (cb & ~swap)) ^ (uint32_t((q + 1) & 2) << 30));
  }
  bool any_large = false;
  for (int l = 0; l < L; ++l) any_large |= !(std::fabs(degrees[l]) < kExact);
  if (!any_large) return;
  for (int l = 0; l < L; ++l) {
    if (!(std::fabs(degrees[l]) < kExact)) {
      const float a = degrees[l] * kRadians;
      sines[l] = std::sin(a), cosines[l] = std::cos(a);
    }
  }
}

// What a frame's features need of each joint: nothing, its position (the eight joints the
// features read), or its whole transform (their ancestors).
enum : uint8_t { kUnused = 0, kPosition = 1, kTransform = 2 };
constexpr int kMaxPlannedJoints = 512;  // the plan lives on the stack

void PlanJoints(const Skeleton& sk, const FeatureJoints& f, uint8_t* need) {
  std::fill(need, need + sk.joint_count(), kUnused);
  const auto mark = [&](int j) {
    need[j] = std::max<uint8_t>(need[j], kPosition);
    for (int p = sk.parents[j]; p >= 0 && need[p] != kTransform; p = sk.parents[p]) {
      need[p] = kTransform;
    }
  };
  for (int e : f.effectors) mark(e);
  mark(f.root), mark(f.left_hip), mark(f.right_hip);
}

// How one joint's local transform is read from a frame, worked out once per job rather than per
// frame (scanning the channels was most of the features' time beside the sines).
struct JointRecipe {
  int32_t joint;
  uint8_t what;           // kPosition or kTransform (PlanJoints)
  uint8_t rotations;      // Euler channels in order, or kGeneral
  uint8_t columns[3][2];  // of each Euler channel: the two columns its rotation changes
  uint32_t rotation_channel[3];
  int32_t translation_channel[3];           // -1: the rest offset
  static constexpr uint8_t kGeneral = 255;  // quaternions, scales, none or over 3 Euler channels
};

JointRecipe MakeRecipe(const Skeleton& sk, int joint, uint8_t what) {
  JointRecipe r{joint, what, 0, {}, {0, 0, 0}, {-1, -1, -1}};
  bool general = sk.rest_scales[joint] != Eigen::Vector3f::Ones();
  for (uint32_t c = sk.channel_begin[joint]; c < sk.channel_begin[joint + 1]; ++c) {
    const ChannelType type = sk.channels[c];
    const int k = ChannelComponent(type);
    if (IsTranslation(type)) {
      r.translation_channel[k] = int32_t(c);
    } else if (IsEulerRotation(type) && r.rotations < 3) {
      r.columns[r.rotations][0] = uint8_t((k + 1) % 3);
      r.columns[r.rotations][1] = uint8_t((k + 2) % 3);
      r.rotation_channel[r.rotations++] = c;
    } else {
      general = true;
    }
  }
  // Without rotation channels the rest rotation applies: LocalTransform's path.
  if (general || r.rotations == 0) r.rotations = JointRecipe::kGeneral;
  return r;
}

// One joint's model-space transforms, for the lanes' frames, from its parent's (scratch is indexed
// by joint). Only the translation of a kPosition joint is written (the features read nothing
// else of it). Euler rotations multiply the parent's rotation by each elementary rotation in
// channel order (two columns change per rotation, no 3x3 product), the rotation that
// LocalTransform composes as quaternions.
void ApplyRecipe(const Skeleton& sk, const JointRecipe& r, const float* const* frames,
                 std::span<FeatureLanes> scratch) {
  const int parent = sk.parents[r.joint];
  FeatureLanes& g = scratch[size_t(r.joint)];
  const FeatureLanes* p = parent < 0 ? nullptr : &scratch[size_t(parent)];
  if (r.what == kTransform && r.rotations == JointRecipe::kGeneral) {
    // The local matrices frame by frame (quaternions, scales), then the parent's times them
    // across the lanes.
    float local[12][L];  // rotation-scale 3 x 3 column-major, then translation
    for (int l = 0; l < L; ++l) {
      const Eigen::Affine3f m =
          ToMatrix(LocalTransform(sk, r.joint, {frames[l], size_t(sk.channel_count())}));
      for (int k = 0; k < 9; ++k) local[k][l] = m.linear()(k % 3, k / 3);
      for (int k = 0; k < 3; ++k) local[9 + k][l] = m.translation()[k];
    }
    if (p == nullptr) {
      for (int k = 0; k < 9; ++k) std::copy_n(local[k], L, g.rotation[k]);
      for (int k = 0; k < 3; ++k) std::copy_n(local[9 + k], L, g.translation[k]);
      return;
    }
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 4; ++col) {  // column 3: the translation
        const float* x = local[3 * col];
        const float* y = local[3 * col + 1];
        const float* z = local[3 * col + 2];
        float* out = col < 3 ? g.rotation[3 * col + row] : g.translation[row];
        for (int l = 0; l < L; ++l) {
          const float v = p->rotation[row][l] * x[l] + p->rotation[3 + row][l] * y[l] +
                          p->rotation[6 + row][l] * z[l];
          out[l] = col < 3 ? v : v + p->translation[row][l];
        }
      }
    }
    return;
  }
  float t[3][L];
  for (int k = 0; k < 3; ++k) {
    const int32_t c = r.translation_channel[k];
    if (c >= 0) {
      for (int l = 0; l < L; ++l) t[k][l] = frames[l][c];
    } else {
      std::fill_n(t[k], L, sk.rest_translations[r.joint][k]);
    }
  }
  if (r.what == kTransform) {
    for (int k = 0; k < 9; ++k) {
      if (p != nullptr) {
        std::copy_n(p->rotation[k], L, g.rotation[k]);
      } else {
        std::fill_n(g.rotation[k], L, k % 4 == 0 ? 1.0f : 0.0f);  // identity
      }
    }
    for (int i = 0; i < r.rotations; ++i) {
      float degrees[L], sn[L], cs[L];
      for (int l = 0; l < L; ++l) degrees[l] = frames[l][r.rotation_channel[i]];
      SinCosLanes(degrees, sn, cs);
      // m * R_k(a): only the two columns other than k change.
      const int u = r.columns[i][0], v = r.columns[i][1];
      for (int row = 0; row < 3; ++row) {
        float* mu = g.rotation[3 * u + row];
        float* mv = g.rotation[3 * v + row];
        for (int l = 0; l < L; ++l) {
          const float cu = mu[l], cv = mv[l];
          mu[l] = cu * cs[l] + cv * sn[l];
          mv[l] = cv * cs[l] - cu * sn[l];
        }
      }
    }
  }
  for (int row = 0; row < 3; ++row) {
    if (p == nullptr) {
      std::copy_n(t[row], L, g.translation[row]);
      continue;
    }
    for (int l = 0; l < L; ++l) {
      g.translation[row][l] = p->rotation[row][l] * t[0][l] + p->rotation[3 + row][l] * t[1][l] +
                              p->rotation[6 + row][l] * t[2][l] + p->translation[row][l];
    }
  }
}

void LaneFeatures(std::span<const FeatureLanes> scratch, const FeatureJoints& f, int lane,
                  float* out) {
  PoseFeatures(
      f, [&](int joint, int k) { return scratch[size_t(joint)].translation[k][lane]; }, out);
}

}  // namespace

void SinCosDegrees(const float* degrees, float* sines, float* cosines) {
  SinCosLanes(degrees, sines, cosines);
}

void FrameFeatures(std::span<const Eigen::Affine3f> globals, const FeatureJoints& joints,
                   float* out) {
  PoseFeatures(
      joints, [&](int joint, int k) { return globals[size_t(joint)].translation()[k]; }, out);
}

int64_t FirstNonFiniteFrame(std::span<const float> features) {
  for (size_t i = 0; i < features.size(); ++i) {
    if (!std::isfinite(features[i])) return int64_t(i / kFeatureDims);
  }
  return -1;
}

bool IsFinite(const MotionIndex& index) {
  const auto finite = [](float x) { return std::isfinite(x); };
  return std::all_of(index.eigenvalues.begin(), index.eigenvalues.end(), finite) &&
         std::all_of(index.eigenvectors.begin(), index.eigenvectors.end(), finite);
}

Status FeatureJob::Run() const {
  if (skeleton == nullptr || joints == nullptr) return Status::Error("FeatureJob: missing input");
  const size_t channels = skeleton->channel_count();
  const size_t value_frames = channels == 0 ? 0 : values.size() / channels;
  if (channels == 0 || values.size() % channels != 0) {
    return Status::Error("FeatureJob: values are not whole frames");
  }
  const size_t count = frames.empty() ? value_frames : frames.size();
  if (output.size() < count * kFeatureDims) return Status::Error("FeatureJob: output too small");
  for (const uint32_t f : frames) {
    if (f >= value_frames) {
      return Status::Error("FeatureJob: frame " + std::to_string(f) + " past the values' " +
                           std::to_string(value_frames));
    }
  }
  const int joint_count = skeleton->joint_count();
  if (scratch.size() < size_t(joint_count)) {
    return Status::Error("FeatureJob: scratch too small");
  }
  if (!joints->fits(joint_count)) {
    return Status::Error("FeatureJob: the feature joints are not the skeleton's (none found?)");
  }
  // The forward kinematics of GlobalTransformsJob on the joints the features need (most of a
  // search's feature time went to hands, feet and head rotations and to fingers and toes, which
  // no feature reads): the same positions to float rounding. Skeletons too large for the plan on
  // the stack compute every joint, each the same way.
  const Skeleton& sk = *skeleton;
  const bool planned = joint_count <= kMaxPlannedJoints;
  uint8_t need[kMaxPlannedJoints];
  JointRecipe recipes[kMaxPlannedJoints];  // trivial: only the planned ones are written
  int recipe_count = 0;
  if (planned) {
    PlanJoints(sk, *joints, need);
    for (int j = 0; j < joint_count; ++j) {
      if (need[j] != kUnused) recipes[recipe_count++] = MakeRecipe(sk, j, need[j]);
    }
  }
  for (size_t i = 0; i < count; i += L) {
    // The lanes' frames; past the last one the lanes repeat it (their results are dropped).
    const float* lane_frames[L];
    const size_t lanes = std::min<size_t>(L, count - i);
    for (size_t l = 0; l < size_t(L); ++l) {
      const size_t n = i + std::min(l, lanes - 1);
      lane_frames[l] = values.data() + (frames.empty() ? n : frames[n]) * channels;
    }
    if (planned) {
      for (int r = 0; r < recipe_count; ++r) ApplyRecipe(sk, recipes[r], lane_frames, scratch);
    } else {
      for (int j = 0; j < joint_count; ++j) {
        ApplyRecipe(sk, MakeRecipe(sk, j, kTransform), lane_frames, scratch);
      }
    }
    for (size_t l = 0; l < lanes; ++l) {
      LaneFeatures(scratch, *joints, int(l), &output[(i + l) * kFeatureDims]);
    }
  }
  return Status::Ok();
}

std::vector<uint8_t> FeatureChannels(const Skeleton& skeleton, const FeatureJoints& joints) {
  const int joint_count = skeleton.joint_count();
  std::vector<uint8_t> read(skeleton.channel_count(), 0);
  uint8_t need[kMaxPlannedJoints];
  if (!joints.fits(joint_count)) return {};  // no features: nothing is read alone
  if (joint_count > kMaxPlannedJoints) {     // FeatureJob computes every joint in full
    std::fill(read.begin(), read.end(), uint8_t{1});
    return read;
  }
  PlanJoints(skeleton, joints, need);
  for (int j = 0; j < joint_count; ++j) {
    for (uint32_t c = skeleton.channel_begin[j]; c < skeleton.channel_begin[j + 1]; ++c) {
      read[c] =
          need[j] == kTransform || (need[j] == kPosition && IsTranslation(skeleton.channels[c]));
    }
  }
  return read;
}

}  // namespace mocapdb::runtime
