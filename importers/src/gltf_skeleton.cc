// glTF skeletons: which nodes are joints, their order, parents and rest pose.

#include <Eigen/Geometry>

#include "gltf_importer.h"

namespace mocapdb::importers::gltf_detail {

namespace {

void RestPose(const tinygltf::Node& node, Eigen::Vector3f* t, Eigen::Quaternionf* r,
              Eigen::Vector3f* s) {
  if (node.matrix.size() == 16) {
    Eigen::Matrix4d m;
    for (int i = 0; i < 16; ++i) m(i % 4, i / 4) = node.matrix[i];  // column-major
    const Eigen::Affine3d a(m);
    Eigen::Matrix3d rot, scale;
    a.computeRotationScaling(&rot, &scale);
    *t = a.translation().cast<float>();
    *r = Eigen::Quaternionf(rot.cast<float>());
    *s = scale.diagonal().cast<float>();
    return;
  }
  if (node.translation.size() == 3) *t = Eigen::Vector3d(node.translation.data()).cast<float>();
  if (node.rotation.size() == 4) {
    *r = Eigen::Quaternionf(
        static_cast<float>(node.rotation[3]), static_cast<float>(node.rotation[0]),
        static_cast<float>(node.rotation[1]), static_cast<float>(node.rotation[2]));
  }
  if (node.scale.size() == 3) *s = Eigen::Vector3d(node.scale.data()).cast<float>();
}

}  // namespace

// Node parents from the children lists, rejecting shared children and cycles.
Status NodeParents(const Importer& im, std::vector<int>* parents) {
  const auto& nodes = im.model().nodes;
  const int n = static_cast<int>(nodes.size());
  parents->assign(n, -1);
  for (int i = 0; i < n; ++i) {
    for (int c : nodes[i].children) {
      if (c < 0 || c >= n)
        return im.Error("node " + std::to_string(i) + " has child " + std::to_string(c) +
                        ", which does not exist");
      if (c == i) return im.Error("node " + std::to_string(i) + " is its own child (node cycle)");
      if ((*parents)[c] != -1) {
        return im.Error("node " + std::to_string(c) + " has two parents (" +
                        std::to_string((*parents)[c]) + " and " + std::to_string(i) + ")");
      }
      (*parents)[c] = i;
    }
  }
  for (int i = 0; i < n; ++i) {
    int steps = 0;
    for (int p = (*parents)[i]; p != -1; p = (*parents)[p]) {
      if (++steps > n) return im.Error("node cycle through node " + std::to_string(i));
    }
  }
  return Status::Ok();
}

// Chooses the skeleton's nodes and orders them parents first (depth-first over the node tree).
Status BuildSkeleton(const Importer& im, const std::vector<int>& node_parents, SkeletonMap* out) {
  const tinygltf::Model& m = im.model();
  const int n = static_cast<int>(m.nodes.size());
  std::vector<std::array<bool, kPathCount>> animated(n, {false, false, false});
  for (const tinygltf::Animation& anim : m.animations) {
    for (const tinygltf::AnimationChannel& ch : anim.channels) {
      const int path = PathIndex(ch.target_path);
      if (path < 0) continue;
      if (ch.target_node < 0 || ch.target_node >= n) {
        return im.Error("animation '" + anim.name + "' targets node " +
                        std::to_string(ch.target_node) + ", which does not exist");
      }
      animated[ch.target_node][path] = true;
    }
  }
  auto is_animated = [&](int node) {
    return animated[node][0] || animated[node][1] || animated[node][2];
  };
  std::vector<bool> in_set(n, false);
  // A joint's pose is the product of every node above it (glTF's rule), animated or not: the
  // ancestors are joints too, without channels where nothing animates them.
  auto mark_ancestors = [&](int node) {
    for (int p = node_parents[node]; p != -1; p = node_parents[p]) in_set[p] = true;
  };
  if (!m.skins.empty()) {
    // The skin that holds most animated joints (the first on a tie).
    size_t best = 0;
    int best_count = -1;
    for (size_t s = 0; s < m.skins.size(); ++s) {
      int count = 0;
      for (int j : m.skins[s].joints) {
        if (j < 0 || j >= n) {
          return im.Error("skin " + std::to_string(s) + " lists joint node " + std::to_string(j) +
                          ", which does not exist");
        }
        count += is_animated(j);
      }
      if (count > best_count) best = s, best_count = count;
    }
    for (int j : m.skins[best].joints) in_set[j] = true;
    for (int j : m.skins[best].joints) mark_ancestors(j);
  } else {
    for (int i = 0; i < n; ++i) {
      if (is_animated(i)) {
        in_set[i] = true;
        mark_ancestors(i);
      }
    }
  }

  Skeleton& sk = out->skeleton;
  out->node_to_joint.assign(n, -1);
  std::vector<std::pair<int, int>> stack;  // (node, nearest joint above it)
  for (int i = n - 1; i >= 0; --i) {
    if (node_parents[i] == -1) stack.emplace_back(i, -1);
  }
  while (!stack.empty()) {
    const auto [node, parent_joint] = stack.back();
    stack.pop_back();
    int joint_here = parent_joint;
    if (in_set[node]) {
      if (sk.joint_count() >= GltfLimits::kMaxJoints) {
        return im.Error("more than " + std::to_string(GltfLimits::kMaxJoints) + " joints");
      }
      std::vector<ChannelType> channels;
      for (int p = 0; p < kPathCount; ++p) {
        if (!animated[node][p]) continue;
        for (int k = 0; k < kPathWidth[p]; ++k) {
          channels.push_back(static_cast<ChannelType>(static_cast<int>(kPathFirst[p]) + k));
        }
      }
      const tinygltf::Node& nd = m.nodes[node];
      joint_here = sk.AddJoint(nd.name.empty() ? "node" + std::to_string(node) : nd.name,
                               parent_joint, Eigen::Vector3f::Zero(), channels);
      RestPose(nd, &sk.rest_translations[joint_here], &sk.rest_rotations[joint_here],
               &sk.rest_scales[joint_here]);
      out->node_to_joint[node] = joint_here;
    }
    const auto& children = m.nodes[node].children;
    for (auto it = children.rbegin(); it != children.rend(); ++it)
      stack.emplace_back(*it, joint_here);
  }
  if (sk.joint_count() == 0) return im.Error("no skin joints or animated nodes");
  return sk.Validate();
}

std::vector<float> RestFrame(const Skeleton& sk) {
  std::vector<float> frame(sk.channel_count());
  for (int j = 0; j < sk.joint_count(); ++j) {
    const Eigen::Quaternionf& r = sk.rest_rotations[j];
    const float rest[kPathCount][4] = {
        {sk.rest_translations[j].x(), sk.rest_translations[j].y(), sk.rest_translations[j].z(), 0},
        {r.x(), r.y(), r.z(), r.w()},
        {sk.rest_scales[j].x(), sk.rest_scales[j].y(), sk.rest_scales[j].z(), 0}};
    for (uint32_t c = sk.channel_begin[j]; c < sk.channel_begin[j + 1]; ++c) {
      const ChannelType t = sk.channels[c];
      const int path = runtime::IsTranslation(t)  ? kTranslation
                       : runtime::IsQuaternion(t) ? kRotation
                                                  : kScale;
      frame[c] = rest[path][runtime::ChannelComponent(t)];
    }
  }
  return frame;
}

}  // namespace mocapdb::importers::gltf_detail
