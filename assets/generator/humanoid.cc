#include "humanoid.h"

#include <array>
#include <cmath>
#include <numbers>

#include "mocapdb/runtime/kinematics.h"

namespace mocapdb::assets {

using runtime::ChannelType;
using runtime::Clip;
using runtime::Skeleton;

namespace {

constexpr double kPi = std::numbers::pi;

enum Joint {
  kHips,
  kSpine,
  kChest,
  kNeck,
  kHead,
  kHeadEnd,
  kLShoulder,
  kLArm,
  kLForeArm,
  kLHand,
  kLHandEnd,
  kRShoulder,
  kRArm,
  kRForeArm,
  kRHand,
  kRHandEnd,
  kLUpLeg,
  kLLeg,
  kLFoot,
  kLToe,
  kLToeEnd,
  kRUpLeg,
  kRLeg,
  kRFoot,
  kRToe,
  kRToeEnd,
  kJointCount
};

// Deterministic on every platform (std:: distributions are not).
class SplitMix {
 public:
  explicit SplitMix(uint64_t seed) : state_(seed) {}
  double Uniform() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  }

 private:
  uint64_t state_;
};

// Z, X, Y rotation in degrees of one joint for one frame.
struct Euler {
  double z = 0, x = 0, y = 0;
};

struct Pose {
  double root_x = 0, root_y = 95, root_z = 0;
  std::array<Euler, kJointCount> rot{};
};

// Smooth noise: a few sines per joint and axis with random frequencies and phases.
class Noise {
 public:
  Noise(uint64_t seed, double degrees) : degrees_(degrees) {
    SplitMix rng(seed);
    for (auto& joint : terms_) {
      for (auto& axis : joint) {
        for (auto& term : axis) term = {0.3 + 1.7 * rng.Uniform(), 2 * kPi * rng.Uniform()};
      }
    }
  }
  double At(int joint, int axis, double t) const {
    double sum = 0;
    for (const auto& [freq, phase] : terms_[joint][axis])
      sum += std::sin(2 * kPi * freq * t + phase);
    return degrees_ * sum / 3.0;
  }

 private:
  struct Term {
    double freq, phase;
  };
  double degrees_;
  std::array<std::array<std::array<Term, 3>, 3>, kJointCount> terms_{};
};

void Gait(Pose& p, double t, double freq, double stride, double knee, double lean, double speed,
          double bob, double a) {
  const double ph = 2 * kPi * freq * t;
  p.root_z = speed * t;
  p.root_y = 95 - bob * 0.5 + bob * std::cos(2 * ph);
  p.rot[kHips].y = 4 * a * std::sin(ph);
  p.rot[kSpine].x = lean;
  p.rot[kChest].y = -6 * a * std::sin(ph);
  for (int side = 0; side < 2; ++side) {
    const double s = side == 0 ? 1.0 : -1.0;
    const double leg = std::sin(ph + (side == 0 ? 0 : kPi));
    const int up = side == 0 ? kLUpLeg : kRUpLeg;
    p.rot[up].x = -stride * a * leg;
    p.rot[up + 1].x = knee * a * std::max(0.0, std::sin(ph + (side == 0 ? 0.6 : kPi + 0.6)));
    p.rot[up + 2].x = -0.3 * stride * a * leg;
    const int arm = side == 0 ? kLArm : kRArm;
    p.rot[arm].z = -s * 75;
    p.rot[arm].y = s * 0.8 * stride * a * leg;
    p.rot[arm + 1].y = s * (15 + 0.5 * knee * a);
  }
}

Pose MakePose(Motion m, double t, const TakeStyle& st) {
  Pose p;
  const double a = st.amplitude;
  const double v = st.speed;
  switch (m) {
    case Motion::kWalk:
      Gait(p, t, 0.9 * v, 25, 35, 3, 120 * v, 2, a);
      break;
    case Motion::kRun:
      Gait(p, t, 1.4 * v, 40, 80, 12, 330 * v, 5, a);
      p.rot[kLForeArm].y += 50;
      p.rot[kRForeArm].y -= 50;
      break;
    case Motion::kTurn: {
      Gait(p, t, 0.85 * v, 22, 32, 3, 0, 2, a);
      const double yaw = 90 * a * std::min(1.0, t / st.duration);
      const double r = 150;
      p.root_x = r * (1 - std::cos(yaw * kPi / 180));
      p.root_z = r * std::sin(yaw * kPi / 180);
      p.rot[kHips].y += yaw;
      break;
    }
    case Motion::kJump: {
      const double period = 1.6 / v;
      const double u = std::fmod(t, period) / period;  // 0..1 through one jump
      const double crouch = std::exp(-std::pow((u - 0.25) / 0.08, 2)) +
                            std::exp(-std::pow((u - 0.85) / 0.06, 2)) * 0.6;
      const double air = u > 0.35 && u < 0.75 ? std::sin((u - 0.35) / 0.4 * kPi) : 0.0;
      p.root_y = 95 - 25 * a * crouch + 45 * a * air;
      p.rot[kSpine].x = 25 * a * crouch;
      for (int up : {kLUpLeg, kRUpLeg}) {
        p.rot[up].x = -70 * a * crouch - 10 * air;
        p.rot[up + 1].x = 110 * a * crouch + 20 * air;
        p.rot[up + 2].x = -40 * a * crouch;
      }
      p.rot[kLArm].z = -75 + 150 * a * air + 20 * crouch;
      p.rot[kRArm].z = 75 - 150 * a * air - 20 * crouch;
      p.rot[kLArm].y = -40 * crouch;
      p.rot[kRArm].y = 40 * crouch;
      break;
    }
    case Motion::kWave: {
      const double ph = 2 * kPi * 1.6 * v * t;
      p.root_y = 95 + 0.5 * std::sin(0.7 * ph);
      p.rot[kLArm].z = -78;
      p.rot[kRArm].z = 70 * a + 20;
      p.rot[kRArm].x = -10;
      p.rot[kRForeArm].z = 35 * a * std::sin(ph);
      p.rot[kRForeArm].y = -40;
      p.rot[kRHand].z = 15 * a * std::sin(ph + 0.8);
      p.rot[kHead].y = -10 * a;
      break;
    }
    case Motion::kKick: {
      const double period = 1.5 / v;
      const double u = std::fmod(t, period) / period;
      const double swing = std::exp(-std::pow((u - 0.5) / 0.1, 2));
      const double wind = std::exp(-std::pow((u - 0.32) / 0.07, 2));
      p.rot[kRUpLeg].x = -95 * a * swing + 30 * a * wind;
      p.rot[kRLeg].x = 60 * a * wind + 10 * swing;
      p.rot[kRFoot].x = 30 * swing;
      p.rot[kLLeg].x = 15 * swing;
      p.rot[kSpine].x = -10 * a * swing;
      p.rot[kLArm].z = -50 - 25 * a * swing;
      p.rot[kRArm].z = 50 + 25 * a * swing;
      p.rot[kLArm].y = -30 * swing;
      p.root_y = 95 - 3 * swing;
      break;
    }
  }
  return p;
}

constexpr ChannelType kRootChannels[] = {ChannelType::kTranslationX, ChannelType::kTranslationY,
                                         ChannelType::kTranslationZ, ChannelType::kRotationZ,
                                         ChannelType::kRotationX,    ChannelType::kRotationY};
constexpr ChannelType kJointChannels[] = {ChannelType::kRotationZ, ChannelType::kRotationX,
                                          ChannelType::kRotationY};

}  // namespace

const char* MotionName(Motion motion) {
  static constexpr const char* kNames[] = {"walk", "run", "jump", "wave", "kick", "turn"};
  return kNames[static_cast<int>(motion)];
}

Skeleton MakeHumanoidSkeleton() {
  Skeleton sk;
  auto joint = [&](const char* name, int parent, float x, float y, float z) {
    return sk.AddJoint(name, parent, Eigen::Vector3f(x, y, z),
                       parent < 0 ? std::span<const ChannelType>(kRootChannels)
                                  : std::span<const ChannelType>(kJointChannels));
  };
  auto end_site = [&](int parent, float x, float y, float z) {
    sk.AddJoint(sk.joint_names[parent] + "_End", parent, Eigen::Vector3f(x, y, z), {},
                runtime::kJointEndSite);
  };
  const int hips = joint("Hips", -1, 0, 0, 0);
  const int spine = joint("Spine", hips, 0, 10, 0);
  const int chest = joint("Chest", spine, 0, 15, 0);
  const int neck = joint("Neck", chest, 0, 20, 0);
  end_site(joint("Head", neck, 0, 8, 0), 0, 16, 0);
  for (int side = 0; side < 2; ++side) {
    const float s = side == 0 ? 1.0f : -1.0f;
    const std::string p = side == 0 ? "Left" : "Right";
    const int sh = joint((p + "Shoulder").c_str(), chest, s * 6, 16, 0);
    const int arm = joint((p + "Arm").c_str(), sh, s * 12, 0, 0);
    const int fore = joint((p + "ForeArm").c_str(), arm, s * 27, 0, 0);
    end_site(joint((p + "Hand").c_str(), fore, s * 24, 0, 0), s * 16, 0, 0);
  }
  for (int side = 0; side < 2; ++side) {
    const float s = side == 0 ? 1.0f : -1.0f;
    const std::string p = side == 0 ? "Left" : "Right";
    const int up = joint((p + "UpLeg").c_str(), hips, s * 9, -6, 0);
    const int leg = joint((p + "Leg").c_str(), up, 0, -43, 0);
    const int foot = joint((p + "Foot").c_str(), leg, 0, -41, 0);
    end_site(joint((p + "Toe").c_str(), foot, 0, -5, 12), 0, 0, 7);
  }
  return sk;
}

Clip MakeHumanoidClip(Motion motion, const TakeStyle& style, const std::string& name) {
  Clip clip;
  clip.name = name;
  clip.skeleton = MakeHumanoidSkeleton();
  clip.frame_time = 1.0 / style.fps;
  clip.frame_count = static_cast<int32_t>(std::lround(style.duration * style.fps)) + 1;
  const Noise noise(style.seed, style.noise_degrees);
  const Skeleton& sk = clip.skeleton;
  clip.values.resize(static_cast<size_t>(clip.frame_count) * sk.channel_count());
  for (int f = 0; f < clip.frame_count; ++f) {
    const double t = f * clip.frame_time;
    const Pose pose = MakePose(motion, t, style);
    std::span<float> row = clip.frame(f);
    for (int j = 0; j < sk.joint_count(); ++j) {
      uint32_t c = sk.channel_begin[j];
      if (c == sk.channel_begin[j + 1]) continue;
      if (j == kHips) {
        row[c++] = static_cast<float>(pose.root_x + noise.At(j, 0, t) * 0.2);
        row[c++] = static_cast<float>(pose.root_y + noise.At(j, 1, t) * 0.1);
        row[c++] = static_cast<float>(pose.root_z + noise.At(j, 2, t) * 0.2);
      }
      row[c++] = static_cast<float>(pose.rot[j].z + noise.At(j, 0, t));
      row[c++] = static_cast<float>(pose.rot[j].x + noise.At(j, 1, t));
      row[c++] = static_cast<float>(pose.rot[j].y + noise.At(j, 2, t));
    }
  }
  return clip;
}

Clip ToQuaternionClip(const Clip& euler_clip) {
  const Skeleton& src = euler_clip.skeleton;
  Clip out = euler_clip;
  out.skeleton = Skeleton();
  for (int j = 0; j < src.joint_count(); ++j) {
    std::vector<ChannelType> channels;
    if (src.parents[j] < 0) {
      channels = {ChannelType::kTranslationX, ChannelType::kTranslationY,
                  ChannelType::kTranslationZ};
    }
    if (!src.joint_channels(j).empty()) {
      for (ChannelType t : {ChannelType::kQuaternionX, ChannelType::kQuaternionY,
                            ChannelType::kQuaternionZ, ChannelType::kQuaternionW}) {
        channels.push_back(t);
      }
    }
    out.skeleton.AddJoint(src.joint_names[j], src.parents[j], src.rest_translations[j], channels);
  }
  out.values.clear();
  for (int f = 0; f < euler_clip.frame_count; ++f) {
    for (int j = 0; j < src.joint_count(); ++j) {
      if (src.joint_channels(j).empty()) continue;
      const runtime::JointTransform local = runtime::LocalTransform(src, j, euler_clip.frame(f));
      if (src.parents[j] < 0) {
        out.values.insert(out.values.end(), local.translation.data(), local.translation.data() + 3);
      }
      const Eigen::Quaternionf& q = local.rotation;
      out.values.insert(out.values.end(), {q.x(), q.y(), q.z(), q.w()});
    }
  }
  return out;
}

}  // namespace mocapdb::assets
