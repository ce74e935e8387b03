#include "mocapdb/runtime/motion_index.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>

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

}  // namespace

Status FindFeatureJoints(const Skeleton& sk,
                         const std::array<std::string, kEndEffectorCount>& overrides,
                         FeatureJoints* out) {
  static const char* kNames[kEndEffectorCount] = {"left hand", "right hand", "left foot",
                                                  "right foot", "head"};
  FeatureJoints f;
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
    if (joint < 0) {
      return Status::Error(std::string("feature joints: cannot find the ") + kNames[e] +
                           " (looked for hand/wrist, foot/ankle/toe or head with a left/right "
                           "marker); name it with an override");
    }
    f.effectors[e] = joint;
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
  *out = f;
  return Status::Ok();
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
