#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mocapdb/runtime/status.h"

namespace mocapdb::runtime {

// One animated value of a joint, as the source file names it. Euler rotations are in degrees,
// applied in the order the joint lists them (BVH semantics: "Zrotation Xrotation Yrotation" means
// R = Rz * Rx * Ry acting on column vectors).
enum class ChannelType : uint8_t {
  kTranslationX,
  kTranslationY,
  kTranslationZ,
  kRotationX,
  kRotationY,
  kRotationZ,
  kQuaternionX,
  kQuaternionY,
  kQuaternionZ,
  kQuaternionW,
  kScaleX,
  kScaleY,
  kScaleZ,
  kCount
};

const char* ChannelTypeName(ChannelType type);
inline bool IsTranslation(ChannelType t) { return t <= ChannelType::kTranslationZ; }
inline bool IsEulerRotation(ChannelType t) {
  return t >= ChannelType::kRotationX && t <= ChannelType::kRotationZ;
}
inline bool IsQuaternion(ChannelType t) {
  return t >= ChannelType::kQuaternionX && t <= ChannelType::kQuaternionW;
}
inline bool IsScale(ChannelType t) { return t >= ChannelType::kScaleX && t < ChannelType::kCount; }
// Component index (0..2, or 0..3 for quaternions x,y,z,w) within its group.
int ChannelComponent(ChannelType t);

enum JointFlags : uint8_t {
  kJointNone = 0,
  kJointEndSite = 1,  // BVH "End Site": a leaf marker with an offset and no channels
};

// Joints in flat arrays, parents before children (parents[j] < j), so one forward loop computes
// global transforms. Channels are listed joint by joint in source order; joint j owns channels
// [channel_begin[j], channel_begin[j + 1]).
//
// Local transform of a joint: translation is the rest translation with each translation channel
// replacing its component (BVH files that animate every joint, like the Bandai sets, store the
// offset itself in those channels); rotation is the product of the Euler channels in order, or
// the quaternion channels, or the rest rotation when it has neither; scale likewise.
struct Skeleton {
  std::vector<std::string> joint_names;
  std::vector<int32_t> parents;  // -1 for a root
  std::vector<uint8_t> joint_flags;
  std::vector<Eigen::Vector3f> rest_translations;
  std::vector<Eigen::Quaternionf> rest_rotations;
  std::vector<Eigen::Vector3f> rest_scales;
  std::vector<uint32_t> channel_begin{0};  // joint_count() + 1 entries
  std::vector<ChannelType> channels;

  int joint_count() const { return static_cast<int>(parents.size()); }
  int channel_count() const { return static_cast<int>(channels.size()); }
  // Joints that are not end sites.
  int joint_count_excluding_end_sites() const;
  std::span<const ChannelType> joint_channels(int joint) const {
    return std::span<const ChannelType>(channels).subspan(
        channel_begin[joint], channel_begin[joint + 1] - channel_begin[joint]);
  }
  // Joint that owns channel c.
  int channel_joint(int channel) const;
  // Index of a joint by exact name, or -1.
  int FindJoint(std::string_view name) const;

  // Appends a joint with identity rest rotation and unit scale; returns its index.
  int AddJoint(std::string name, int parent, const Eigen::Vector3f& rest_translation,
               std::span<const ChannelType> joint_channels, uint8_t flags = kJointNone);

  // Checks the invariants above: array sizes, parent order, at most one channel of each type per
  // joint, no joint with both Euler and quaternion channels, quaternions complete.
  Status Validate() const;

  bool operator==(const Skeleton& other) const;
};

}  // namespace mocapdb::runtime
