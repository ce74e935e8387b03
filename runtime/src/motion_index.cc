#include "mocapdb/runtime/motion_index.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>

#include "mocapdb/runtime/kinematics.h"

namespace mocapdb::runtime {
namespace {

std::string Lower(const std::string& s) {
  std::string out = s;
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// -1 left, +1 right, 0 unknown. `raw` keeps case for the "LHand"/"RHand" form.
int Side(const std::string& raw, const std::string& name, const std::string& part) {
  if (name.find("left") != std::string::npos) return -1;
  if (name.find("right") != std::string::npos) return 1;
  const auto marker = [&](char side) {
    const std::string s(1, side);
    for (const char* sep : {"_", ".", " ", ":", "-"}) {
      if (name.rfind(s + sep, 0) == 0) return true;                                        // l_hand
      if (name.size() > 2 && name.compare(name.size() - 2, 2, sep + s) == 0) return true;  // hand_l
      if (name.find(sep + s + sep) != std::string::npos) return true;  // x_l_hand
    }
    // "lhand", "LHand": the side letter right before the part's name.
    const size_t at = name.find(part);
    return at != std::string::npos && at > 0 && name[at - 1] == side &&
           (at == 1 || !std::isalpha(static_cast<unsigned char>(name[at - 2])) ||
            std::isupper(static_cast<unsigned char>(raw[at - 1])));
  };
  if (marker('l')) return -1;
  if (marker('r')) return 1;
  return 0;
}

int Depth(const Skeleton& sk, int j) {
  int d = 0;
  for (int p = sk.parents[j]; p >= 0; p = sk.parents[p]) ++d;
  return d;
}

// Best joint whose name holds one of `parts` (earlier parts preferred), on `side` (0: any).
int FindPart(const Skeleton& sk, std::initializer_list<const char*> parts, int side) {
  for (const char* part : parts) {
    int best = -1;
    for (int j = 0; j < sk.joint_count(); ++j) {
      if (sk.joint_flags[j] & kJointEndSite) continue;
      const std::string name = Lower(sk.joint_names[j]);
      if (name.find(part) == std::string::npos) continue;
      if (side != 0 && Side(sk.joint_names[j], name, part) != side) continue;
      if (best < 0 || Depth(sk, j) < Depth(sk, best)) best = j;
    }
    if (best >= 0) return best;
  }
  return -1;
}

int CommonAncestor(const Skeleton& sk, int a, int b) {
  while (a != b) {
    if (a < 0 || b < 0) return -1;
    if (a > b) {
      a = sk.parents[a];  // parents have smaller indices
    } else {
      b = sk.parents[b];
    }
  }
  return a;
}

// The child of `ancestor` on the path down to `joint`.
int ChildToward(const Skeleton& sk, int ancestor, int joint) {
  while (joint >= 0 && sk.parents[joint] != ancestor) joint = sk.parents[joint];
  return joint;
}

// Follows a chain down while it does not branch: the joint where it splits (a hand with fingers,
// a head with eyes) or its last joint.
int ChainEnd(const std::vector<std::vector<int>>& children, int j) {
  while (children[j].size() == 1) j = children[j][0];
  return j;
}

// The side a chain's names give (-1 left, +1 right, 0 none), from its end up to `top`.
int ChainSide(const Skeleton& sk, int top, int end) {
  for (int j = end; j >= 0; j = sk.parents[j]) {
    if (const int side = Side(sk.joint_names[j], Lower(sk.joint_names[j]), ""); side != 0) {
      return side;
    }
    if (j == top) break;
  }
  return 0;
}

// Orders a pair of chain ends (their chains start at `tops`) as {left, right}: by their names
// where they tell, else by the rest pose, taking the character to face +Z (glTF's convention, and
// most BVH files') when its up axis is closer to Y than to Z, else -Y (Z-up tools).
std::array<int, 2> LeftRight(const Skeleton& sk, const std::vector<Eigen::Vector3f>& pos,
                             const Eigen::Vector3f& up, std::array<int, 2> tops,
                             std::array<int, 2> ends) {
  const int a = ChainSide(sk, tops[0], ends[0]), b = ChainSide(sk, tops[1], ends[1]);
  bool a_right;
  if (a != 0 && a != b) {
    a_right = a > 0;
  } else if (b != 0 && a == 0) {
    a_right = b < 0;
  } else {
    const Eigen::Vector3f forward = std::abs(up.y()) >= std::abs(up.z())
                                        ? Eigen::Vector3f::UnitZ()
                                        : Eigen::Vector3f(-Eigen::Vector3f::UnitY());
    a_right = (pos[ends[0]] - pos[ends[1]]).dot(forward.cross(up)) > 0;
  }
  return a_right ? std::array<int, 2>{ends[1], ends[0]} : std::array<int, 2>{ends[0], ends[1]};
}

// Every joint's model-space position in the rest pose.
Status RestPositions(const Skeleton& sk, std::vector<Eigen::Vector3f>* pos) {
  const int n = sk.joint_count();
  std::vector<JointTransform> rest(n);
  for (int j = 0; j < n; ++j) {
    rest[j] = {sk.rest_translations[j], sk.rest_rotations[j], sk.rest_scales[j]};
  }
  std::vector<Eigen::Affine3f> model(n);
  if (Status s = LocalToModelJob{&sk, rest, model}.Run(); !s.ok()) return s;
  pos->resize(n);
  for (int j = 0; j < n; ++j) (*pos)[j] = model[j].translation();
  return Status::Ok();
}

// Where the names say nothing ("joint_7", "leg_joint_L_5"): a humanoid's tree splits into three or
// more branches twice, at the hips (the legs and the spine) and at the chest (the arms and the
// neck). The limbs are the pairs of branches with as many joints each (a tail or a neck has a
// count of its own); the rest pose breaks ties, taking the spine (hips to chest) as up: the legs
// end lowest, the arms farthest apart, the head highest of the chest's other branches. It also
// gives the sides where the names do not, which only means something when the rest pose is a
// standing one (BVH files whose joints all carry rotations often have rest offsets that are not).
Status FindByStructure(const Skeleton& sk, FeatureJoints* out) {
  const int n = sk.joint_count();
  std::vector<std::vector<int>> children(n);
  for (int j = 0; j < n; ++j) {
    if (sk.parents[j] >= 0 && !(sk.joint_flags[j] & kJointEndSite)) {
      children[sk.parents[j]].push_back(j);
    }
  }
  std::vector<int> size(n, 1);  // joints in each subtree (children come after their parents)
  for (int j = n - 1; j > 0; --j) {
    if (sk.parents[j] >= 0) size[sk.parents[j]] += size[j];
  }
  // The hips: the shallowest joint with three or more branches. The chest: below it, the one
  // with the largest subtree (arms and head; a foot with three toes has a small one).
  int hips = -1, chest = -1;
  for (int j = 0; j < n; ++j) {
    if (children[j].size() >= 3 && (hips < 0 || Depth(sk, j) < Depth(sk, hips))) hips = j;
  }
  for (int j = 0; j < n && hips >= 0; ++j) {
    if (children[j].size() < 3 || ChildToward(sk, hips, j) < 0) continue;
    if (chest < 0 || size[j] > size[chest]) chest = j;
  }
  if (chest < 0) return Status::Error("no two joints where three branches meet (hips, chest)");
  std::vector<Eigen::Vector3f> pos;
  if (Status s = RestPositions(sk, &pos); !s.ok()) return s;
  Eigen::Vector3f up = pos[chest] - pos[hips];
  if (!(up.norm() > 0)) return Status::Error("the chest is where the hips are in the rest pose");
  up.normalize();

  struct Branch {
    int top, end, joints;
    float height;
  };
  const auto branches_of = [&](int j, int skip) {
    std::vector<Branch> found;
    for (const int c : children[j]) {
      if (c == skip) continue;
      const int end = ChainEnd(children, c);
      found.push_back({c, end, Depth(sk, end) - Depth(sk, c) + 1, up.dot(pos[end])});
    }
    return found;
  };
  // The pair of branches with as many joints each (where there is one) that scores lowest.
  const auto pick_pair = [](const std::vector<Branch>& b, auto score) {
    std::array<size_t, 2> best{0, 1};
    float best_score = 0;
    bool best_even = false, found = false;
    for (size_t i = 0; i < b.size(); ++i) {
      for (size_t k = i + 1; k < b.size(); ++k) {
        const bool even = b[i].joints == b[k].joints;
        const float sc = score(b[i], b[k]);
        if (!found || (even && !best_even) || (even == best_even && sc < best_score)) {
          best = {i, k}, best_score = sc, best_even = even, found = true;
        }
      }
    }
    return best;
  };
  const std::vector<Branch> legs = branches_of(hips, ChildToward(sk, hips, chest));
  const std::vector<Branch> upper = branches_of(chest, -1);
  const auto l =
      pick_pair(legs, [](const Branch& a, const Branch& b) { return a.height + b.height; });
  const auto a = pick_pair(
      upper, [&](const Branch& x, const Branch& y) { return -(pos[x.end] - pos[y.end]).norm(); });
  int head = -1;  // the highest of the chest's other branches
  for (size_t i = 0; i < upper.size(); ++i) {
    if (i != a[0] && i != a[1] && (head < 0 || upper[i].height > upper[head].height)) {
      head = static_cast<int>(i);
    }
  }
  const auto feet =
      LeftRight(sk, pos, up, {legs[l[0]].top, legs[l[1]].top}, {legs[l[0]].end, legs[l[1]].end});
  const auto hands = LeftRight(sk, pos, up, {upper[a[0]].top, upper[a[1]].top},
                               {upper[a[0]].end, upper[a[1]].end});
  out->effectors[kLeftHand] = hands[0], out->effectors[kRightHand] = hands[1];
  out->effectors[kLeftFoot] = feet[0], out->effectors[kRightFoot] = feet[1];
  out->effectors[kHead] = upper[head].end;
  return Status::Ok();
}

}  // namespace

Status FindFeatureJoints(const Skeleton& sk,
                         const std::array<std::string, kEndEffectorCount>& overrides,
                         FeatureJoints* out) {
  static const char* kNames[kEndEffectorCount] = {"left hand", "right hand", "left foot",
                                                  "right foot", "head"};
  FeatureJoints f;
  int unnamed = -1;  // the first effector neither an override nor the names give
  for (int e = 0; e < kEndEffectorCount; ++e) {
    int joint = -1;
    if (!overrides[e].empty()) {
      joint = sk.FindJoint(overrides[e]);
      if (joint < 0) {
        return Status::Error(std::string("feature joints: the ") + kNames[e] + " override '" +
                             overrides[e] + "' names no joint of the skeleton");
      }
    } else if (e == kHead) {
      joint = FindPart(sk, {"head"}, 0);
    } else {
      const int side = e == kLeftHand || e == kLeftFoot ? -1 : 1;
      joint = e <= kRightHand ? FindPart(sk, {"hand", "wrist"}, side)
                              : FindPart(sk, {"foot", "ankle", "toe"}, side);
    }
    if (joint < 0 && unnamed < 0) unnamed = e;
    f.effectors[e] = joint;
  }
  // Names or structure, not a mix of both: the five effectors then come from one reading of the
  // skeleton (overrides still win).
  if (unnamed >= 0) {
    FeatureJoints structural;
    if (Status s = FindByStructure(sk, &structural); !s.ok()) {
      return Status::Error(std::string("feature joints: cannot find the ") + kNames[unnamed] +
                           " (looked for hand/wrist, foot/ankle/toe or head with a left/right "
                           "marker, and for a humanoid's branching: " +
                           s.message() + "); name it with an override");
    }
    for (int e = 0; e < kEndEffectorCount; ++e) {
      if (overrides[e].empty()) f.effectors[e] = structural.effectors[e];
    }
  }
  f.root = f.effectors[0];
  for (int e = 1; e < kEndEffectorCount; ++e) f.root = CommonAncestor(sk, f.root, f.effectors[e]);
  const int feet = CommonAncestor(sk, f.effectors[kLeftFoot], f.effectors[kRightFoot]);
  if (f.root < 0 || feet < 0) {
    return Status::Error("feature joints: hands, feet and head are not in one joint tree");
  }
  f.left_hip = ChildToward(sk, feet, f.effectors[kLeftFoot]);
  f.right_hip = ChildToward(sk, feet, f.effectors[kRightFoot]);
  if (f.left_hip < 0 || f.right_hip < 0 || f.left_hip == f.right_hip) {
    return Status::Error("feature joints: the feet do not hang from two separate leg chains");
  }
  f.leg_length = RestLegLength(sk, f);
  *out = f;
  return Status::Ok();
}

float RestLegLength(const Skeleton& sk, const FeatureJoints& joints) {
  std::vector<Eigen::Vector3f> pos;
  if (!RestPositions(sk, &pos).ok()) return 1.0f;
  const auto in_range = [&](int j) { return j >= 0 && j < sk.joint_count(); };
  if (!in_range(joints.root)) return 1.0f;
  double sum = 0;
  for (const int foot : {joints.effectors[kLeftFoot], joints.effectors[kRightFoot]}) {
    if (!in_range(foot)) return 1.0f;
    int j = foot;
    for (; j != joints.root && sk.parents[j] >= 0; j = sk.parents[j]) {
      sum += (pos[j] - pos[sk.parents[j]]).cast<double>().norm();
    }
    if (j != joints.root) return 1.0f;  // the foot is not below the root
  }
  const float length = float(sum / 2);
  return ValidLegLength(length) ? length : 1.0f;
}

std::vector<uint32_t> SimplifyCurve(std::span<const float> curve, int dims, double ratio) {
  std::vector<uint32_t> kept;
  std::vector<SimplifySegment> heap;
  SimplifyCurve(curve, dims, ratio, &kept, &heap);
  return kept;
}

void SimplifyCurve(std::span<const float> curve, int dims, double ratio,
                   std::vector<uint32_t>* kept, std::vector<SimplifySegment>* heap) {
  kept->clear();
  heap->clear();
  const uint32_t n = dims > 0 ? static_cast<uint32_t>(curve.size() / size_t(dims)) : 0;
  if (n <= 2) {
    for (uint32_t i = 0; i < n; ++i) kept->push_back(i);
    return;
  }
  const double r = ratio > 0.0 ? std::min(ratio, 1.0) : 0.0;  // NaN too: keep the ends only
  const uint32_t target = std::clamp<uint32_t>(static_cast<uint32_t>(std::ceil(r * n)), 2u, n);
  // Farthest frame of (a, b) from the line between a and b, in time: (error, frame).
  auto farthest = [&](uint32_t a, uint32_t b) {
    std::pair<double, uint32_t> best{-1.0, a};
    for (uint32_t i = a + 1; i < b; ++i) {
      const double t = double(i - a) / double(b - a);
      double e = 0;
      for (int k = 0; k < dims; ++k) {
        const double lerp = (1 - t) * curve[size_t(a) * dims + k] + t * curve[size_t(b) * dims + k];
        const double diff = curve[size_t(i) * dims + k] - lerp;
        e += diff * diff;
      }
      if (e > best.first) best = {e, i};
    }
    return best;
  };
  // A max-heap on the error; ties: earlier frame first.
  const auto less = [](const SimplifySegment& x, const SimplifySegment& y) {
    return x.error != y.error ? x.error < y.error : x.split > y.split;
  };
  const auto push = [&](uint32_t a, uint32_t b) {
    if (b > a + 1) {
      const auto [e, i] = farthest(a, b);
      heap->push_back({e, a, b, i});
      std::push_heap(heap->begin(), heap->end(), less);
    }
  };
  kept->push_back(0);
  kept->push_back(n - 1);
  push(0, n - 1);
  while (kept->size() < target && !heap->empty()) {
    std::pop_heap(heap->begin(), heap->end(), less);
    const SimplifySegment s = heap->back();
    heap->pop_back();
    kept->push_back(s.split);
    push(s.a, s.split);
    push(s.split, s.b);
  }
  std::sort(kept->begin(), kept->end());
}

FeatureMatrix FeatureCovariance(std::span<const float> features) {
  const size_t n = features.size() / kFeatureDims;
  FeatureMatrix cov = FeatureMatrix::Zero();
  if (n == 0) return cov;
  Eigen::Matrix<double, kFeatureDims, 1> mean = Eigen::Matrix<double, kFeatureDims, 1>::Zero();
  for (size_t i = 0; i < n; ++i) {
    for (int k = 0; k < kFeatureDims; ++k) mean[k] += features[i * kFeatureDims + k];
  }
  mean /= double(n);
  for (size_t i = 0; i < n; ++i) {
    Eigen::Matrix<double, kFeatureDims, 1> x;
    for (int k = 0; k < kFeatureDims; ++k) x[k] = features[i * kFeatureDims + k] - mean[k];
    cov.noalias() += x * x.transpose();
  }
  return cov / double(n);
}

void MotionIndexFromCovariance(const FeatureMatrix& covariance, double acc_threshold,
                               MotionIndex* index) {
  index->eigenvalues.clear();
  index->eigenvectors.clear();
  const Eigen::SelfAdjointEigenSolver<FeatureMatrix> solver(covariance);
  if (solver.info() != Eigen::Success) return;
  const auto& values = solver.eigenvalues();  // ascending
  double total = 0;
  for (int i = 0; i < values.size(); ++i) total += std::max(values[i], 0.0);
  if (!(total > 0)) return;  // a motionless clip: an empty index
  double accumulated = 0;
  for (int i = static_cast<int>(values.size()) - 1; i >= 0 && accumulated <= acc_threshold; --i) {
    const double lambda = std::max(values[i], 0.0);
    accumulated += lambda / total;
    index->eigenvalues.push_back(static_cast<float>(lambda));
    for (int k = 0; k < kFeatureDims; ++k) {
      index->eigenvectors.push_back(static_cast<float>(solver.eigenvectors()(k, i)));
    }
  }
}

MotionIndex MotionIndexFromCovariance(const FeatureMatrix& covariance, double acc_threshold) {
  MotionIndex index;
  MotionIndexFromCovariance(covariance, acc_threshold, &index);
  return index;
}

MotionIndex ComputeMotionIndex(std::span<const float> features, double acc_threshold) {
  return MotionIndexFromCovariance(FeatureCovariance(features), acc_threshold);
}

namespace {
// The kept frames of the curve, one after another.
std::span<const float> Simplified(std::span<const float> features, double simplify_ratio,
                                  CurveIndexScratch* s) {
  SimplifyCurve(features, kFeatureDims, simplify_ratio, &s->kept, &s->heap);
  s->simplified.clear();
  for (uint32_t f : s->kept) {
    const auto frame = features.subspan(size_t(f) * kFeatureDims, kFeatureDims);
    s->simplified.insert(s->simplified.end(), frame.begin(), frame.end());
  }
  return s->simplified;
}
}  // namespace

MotionIndex IndexFeatureCurve(std::span<const float> features, double simplify_ratio,
                              double acc_threshold, FeatureMatrix* covariance,
                              uint32_t* kept_frames) {
  CurveIndexScratch scratch;
  const FeatureMatrix cov = FeatureCovariance(Simplified(features, simplify_ratio, &scratch));
  MotionIndex index = MotionIndexFromCovariance(cov, acc_threshold);
  if (covariance != nullptr) *covariance = cov;
  if (kept_frames != nullptr) *kept_frames = static_cast<uint32_t>(scratch.kept.size());
  return index;
}

void IndexFeatureCurve(std::span<const float> features, double simplify_ratio, double acc_threshold,
                       CurveIndexScratch* scratch, MotionIndex* out) {
  const FeatureMatrix cov = FeatureCovariance(Simplified(features, simplify_ratio, scratch));
  MotionIndexFromCovariance(cov, acc_threshold, out);
}

double EigenDis(const MotionIndex& query, const MotionIndex& target) {
  double weight_total = 0;
  for (float v : query.eigenvalues) weight_total += v;
  if (!(weight_total > 0)) return 0.0;
  double rho = 0;
  const int m = std::min(query.length(), target.length());
  for (int i = 0; i < m; ++i) {
    const auto q = query.vector(i), t = target.vector(i);
    double qm = 0, tm = 0;
    for (int k = 0; k < kFeatureDims; ++k) qm += q[k], tm += t[k];
    qm /= kFeatureDims;
    tm /= kFeatureDims;
    double qt = 0, qq = 0, tt = 0;
    for (int k = 0; k < kFeatureDims; ++k) {
      qt += (q[k] - qm) * (t[k] - tm);
      qq += (q[k] - qm) * (q[k] - qm);
      tt += (t[k] - tm) * (t[k] - tm);
    }
    const double corr = qq > 0 && tt > 0 ? qt / std::sqrt(qq * tt) : 0.0;
    rho += query.eigenvalues[i] / weight_total * std::min(1.0, std::fabs(corr));
  }
  return rho;
}

}  // namespace mocapdb::runtime
