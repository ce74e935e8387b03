#include "mocapdb/runtime/skeleton.h"

#include <array>

namespace mocapdb::runtime {

const char* ChannelTypeName(ChannelType type) {
  static constexpr std::array<const char*, static_cast<size_t>(ChannelType::kCount)> kNames = {
      "Xposition", "Yposition",   "Zposition",   "Xrotation",   "Yrotation",
      "Zrotation", "Xquaternion", "Yquaternion", "Zquaternion", "Wquaternion",
      "Xscale",    "Yscale",      "Zscale"};
  const auto i = static_cast<size_t>(type);
  return i < kNames.size() ? kNames[i] : "unknown";
}

int ChannelComponent(ChannelType t) {
  if (IsTranslation(t)) return static_cast<int>(t) - static_cast<int>(ChannelType::kTranslationX);
  if (IsEulerRotation(t)) return static_cast<int>(t) - static_cast<int>(ChannelType::kRotationX);
  if (IsQuaternion(t)) return static_cast<int>(t) - static_cast<int>(ChannelType::kQuaternionX);
  return static_cast<int>(t) - static_cast<int>(ChannelType::kScaleX);
}

int Skeleton::channel_joint(int channel) const {
  // Binary search over the prefix array: first joint whose end is past the channel.
  int lo = 0, hi = joint_count() - 1;
  while (lo < hi) {
    const int mid = (lo + hi) / 2;
    if (static_cast<int>(channel_begin[mid + 1]) <= channel) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  return lo;
}

int Skeleton::joint_count_excluding_end_sites() const {
  int count = 0;
  for (uint8_t flags : joint_flags) count += (flags & kJointEndSite) == 0;
  return count;
}

int Skeleton::FindJoint(std::string_view name) const {
  for (int j = 0; j < joint_count(); ++j) {
    if (joint_names[j] == name) return j;
  }
  return -1;
}

int Skeleton::AddJoint(std::string name, int parent, const Eigen::Vector3f& rest_translation,
                       std::span<const ChannelType> joint_channels, uint8_t flags) {
  joint_names.push_back(std::move(name));
  parents.push_back(parent);
  joint_flags.push_back(flags);
  rest_translations.push_back(rest_translation);
  rest_rotations.push_back(Eigen::Quaternionf::Identity());
  rest_scales.push_back(Eigen::Vector3f::Ones());
  channels.insert(channels.end(), joint_channels.begin(), joint_channels.end());
  channel_begin.push_back(static_cast<uint32_t>(channels.size()));
  return joint_count() - 1;
}

Status Skeleton::Validate() const {
  const size_t n = parents.size();
  if (joint_names.size() != n || joint_flags.size() != n || rest_translations.size() != n ||
      rest_rotations.size() != n || rest_scales.size() != n || channel_begin.size() != n + 1) {
    return Status::Error("skeleton: per-joint arrays have different sizes");
  }
  if (channel_begin.front() != 0 || channel_begin.back() != channels.size()) {
    return Status::Error("skeleton: channel ranges do not cover the channel list");
  }
  for (size_t j = 0; j < n; ++j) {
    const std::string where = "skeleton: joint " + std::to_string(j) + " '" + joint_names[j] + "'";
    if (parents[j] < -1 || parents[j] >= static_cast<int32_t>(j)) {
      return Status::Error(where + ": parent " + std::to_string(parents[j]) +
                           " must be -1 or an earlier joint");
    }
    if (channel_begin[j] > channel_begin[j + 1]) {
      return Status::Error(where + ": channel range is reversed");
    }
    std::array<bool, static_cast<size_t>(ChannelType::kCount)> seen{};
    int euler = 0, quaternion = 0;
    for (ChannelType t : joint_channels(static_cast<int>(j))) {
      const auto i = static_cast<size_t>(t);
      if (i >= seen.size()) return Status::Error(where + ": unknown channel type");
      if (seen[i]) return Status::Error(where + ": channel " + ChannelTypeName(t) + " repeated");
      seen[i] = true;
      euler += IsEulerRotation(t);
      quaternion += IsQuaternion(t);
    }
    if (euler > 0 && quaternion > 0) {
      return Status::Error(where + ": has both Euler and quaternion rotation channels");
    }
    if (quaternion != 0 && quaternion != 4) {
      return Status::Error(where + ": quaternion rotation needs all four channels");
    }
  }
  return Status::Ok();
}

bool Skeleton::operator==(const Skeleton& o) const {
  if (joint_names != o.joint_names || parents != o.parents || joint_flags != o.joint_flags ||
      channel_begin != o.channel_begin || channels != o.channels) {
    return false;
  }
  for (int j = 0; j < joint_count(); ++j) {
    if (rest_translations[j] != o.rest_translations[j] || rest_scales[j] != o.rest_scales[j] ||
        rest_rotations[j].coeffs() != o.rest_rotations[j].coeffs()) {
      return false;
    }
  }
  return true;
}

}  // namespace mocapdb::runtime
