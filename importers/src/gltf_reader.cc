// glTF 2.0 animation import on top of tinygltf. tinygltf parses the JSON and decodes buffers; this
// file checks every index and byte range before reading, builds the skeleton and samples channels.

#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>

#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/gltf.h"

namespace mocapdb::importers {

using runtime::ChannelType;
using runtime::Skeleton;

namespace {

enum Path : int { kTranslation = 0, kRotation = 1, kScale = 2, kPathCount = 3 };
constexpr int kPathWidth[kPathCount] = {3, 4, 3};
constexpr ChannelType kPathFirst[kPathCount] = {ChannelType::kTranslationX,
                                                ChannelType::kQuaternionX, ChannelType::kScaleX};

// Images are irrelevant to motion; skipping them keeps a model with a broken texture importable.
bool SkipImage(tinygltf::Image*, const int, std::string*, std::string*, int, int,
               const unsigned char*, int, void*) {
  return true;
}

class Importer {
 public:
  Importer(const tinygltf::Model& model, const std::string& file) : m_(model), file_(file) {}

  Status Error(const std::string& what) const { return Status::Error(file_ + ": " + what); }

  // Reads an accessor as floats (count x components). Float data is copied bit for bit;
  // normalized integers (allowed for rotations) are converted as the glTF spec says.
  Status ReadAccessor(int index, int type, bool allow_normalized, std::vector<float>* out) const {
    const std::string where = "accessor " + std::to_string(index);
    if (index < 0 || index >= static_cast<int>(m_.accessors.size())) {
      return Error(where + " does not exist (" + std::to_string(m_.accessors.size()) +
                   " accessors)");
    }
    const tinygltf::Accessor& a = m_.accessors[index];
    if (a.type != type) return Error(where + ": unexpected element type " + std::to_string(a.type));
    const int ct = a.componentType;
    const bool is_float = ct == TINYGLTF_COMPONENT_TYPE_FLOAT;
    const bool is_norm =
        allow_normalized && a.normalized &&
        (ct == TINYGLTF_COMPONENT_TYPE_BYTE || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
         ct == TINYGLTF_COMPONENT_TYPE_SHORT || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT);
    if (!is_float && !is_norm) {
      return Error(
          where + ": component type " + std::to_string(ct) +
          (allow_normalized ? " is neither float nor a normalized integer" : " is not float"));
    }
    const size_t comps = static_cast<size_t>(tinygltf::GetNumComponentsInType(type));
    const size_t comp_size = static_cast<size_t>(tinygltf::GetComponentSizeInBytes(ct));
    if (a.count > static_cast<size_t>(GltfLimits::kMaxFrames) * 3) {
      return Error(where + ": " + std::to_string(a.count) + " elements is over the limit");
    }
    if (a.bufferView >= 0) {
      // The view must hold the elements before memory is committed to them: a tiny file may
      // claim millions.
      size_t stride = 0;
      const unsigned char* data = nullptr;
      if (Status s = CheckView(where, a.bufferView, a.byteOffset, a.count, comps * comp_size,
                               &stride, &data);
          !s.ok()) {
        return s;
      }
    }
    out->assign(a.count * comps, 0.0f);
    if (a.bufferView >= 0) {
      if (Status s = ReadElements(where, a.bufferView, a.byteOffset, a.count, comps, comp_size, ct,
                                  0, out->data());
          !s.ok()) {
        return s;
      }
    } else if (!a.sparse.isSparse) {
      return Error(where + " has neither a buffer view nor sparse values");
    }
    if (a.sparse.isSparse) return ApplySparse(where, a, comps, comp_size, out);
    return Status::Ok();
  }

  const tinygltf::Model& model() const { return m_; }

 private:
  Status CheckView(const std::string& where, int view_index, size_t offset, size_t count,
                   size_t element_size, size_t* stride, const unsigned char** data) const {
    if (view_index < 0 || view_index >= static_cast<int>(m_.bufferViews.size())) {
      return Error(where + ": buffer view " + std::to_string(view_index) + " does not exist");
    }
    const tinygltf::BufferView& v = m_.bufferViews[view_index];
    if (v.buffer < 0 || v.buffer >= static_cast<int>(m_.buffers.size())) {
      return Error(where + ": buffer " + std::to_string(v.buffer) + " does not exist");
    }
    const size_t buffer_size = m_.buffers[v.buffer].data.size();
    if (v.byteOffset > buffer_size || v.byteLength > buffer_size - v.byteOffset) {
      return Error(where + ": buffer view " + std::to_string(view_index) +
                   " reaches past the end of buffer " + std::to_string(v.buffer) +
                   " (missing or short buffer?)");
    }
    *stride = v.byteStride != 0 ? v.byteStride : element_size;
    if (*stride < element_size) return Error(where + ": byte stride smaller than an element");
    if (count > 0 && (offset > v.byteLength || (count - 1) > (v.byteLength - offset) / *stride ||
                      (count - 1) * *stride + element_size > v.byteLength - offset)) {
      return Error(where + ": " + std::to_string(count) +
                   " elements reach past the end of buffer view " + std::to_string(view_index));
    }
    *data = m_.buffers[v.buffer].data.data() + v.byteOffset + offset;
    return Status::Ok();
  }

  Status ReadElements(const std::string& where, int view, size_t offset, size_t count, size_t comps,
                      size_t comp_size, int ct, size_t first_index, float* out) const {
    size_t stride = 0;
    const unsigned char* data = nullptr;
    if (Status s = CheckView(where, view, offset, count, comps * comp_size, &stride, &data);
        !s.ok()) {
      return s;
    }
    for (size_t i = 0; i < count; ++i) {
      for (size_t k = 0; k < comps; ++k) {
        out[(first_index + i) * comps + k] = Component(data + i * stride + k * comp_size, ct);
      }
    }
    return Status::Ok();
  }

  static float Component(const unsigned char* p, int ct) {
    switch (ct) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: {
        float v;
        std::memcpy(&v, p, 4);
        return v;
      }
      case TINYGLTF_COMPONENT_TYPE_BYTE:
        return std::max(static_cast<float>(static_cast<int8_t>(*p)) / 127.0f, -1.0f);
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
        return static_cast<float>(*p) / 255.0f;
      case TINYGLTF_COMPONENT_TYPE_SHORT: {
        int16_t v;
        std::memcpy(&v, p, 2);
        return std::max(static_cast<float>(v) / 32767.0f, -1.0f);
      }
      default: {
        uint16_t v;
        std::memcpy(&v, p, 2);
        return static_cast<float>(v) / 65535.0f;
      }
    }
  }

  Status ApplySparse(const std::string& where, const tinygltf::Accessor& a, size_t comps,
                     size_t comp_size, std::vector<float>* out) const {
    const auto& sp = a.sparse;
    if (sp.count < 0 || static_cast<size_t>(sp.count) > a.count) {
      return Error(where + ": sparse count " + std::to_string(sp.count) + " out of range");
    }
    const size_t n = static_cast<size_t>(sp.count);
    const int ict = sp.indices.componentType;
    const size_t isize = static_cast<size_t>(tinygltf::GetComponentSizeInBytes(ict));
    if (ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
        ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
      return Error(where + ": sparse indices must be unsigned integers");
    }
    size_t istride = 0, vstride = 0;
    const unsigned char* idata = nullptr;
    const unsigned char* vdata = nullptr;
    if (Status s = CheckView(where + " sparse indices", sp.indices.bufferView,
                             static_cast<size_t>(std::max(sp.indices.byteOffset, 0)), n, isize,
                             &istride, &idata);
        !s.ok()) {
      return s;
    }
    if (Status s = CheckView(where + " sparse values", sp.values.bufferView,
                             static_cast<size_t>(std::max(sp.values.byteOffset, 0)), n,
                             comps * comp_size, &vstride, &vdata);
        !s.ok()) {
      return s;
    }
    for (size_t i = 0; i < n; ++i) {
      uint32_t index = 0;
      const unsigned char* ip = idata + i * istride;
      if (isize == 1) index = *ip;
      if (isize == 2) index = static_cast<uint32_t>(ip[0] | (ip[1] << 8));
      if (isize == 4) std::memcpy(&index, ip, 4);
      if (index >= a.count)
        return Error(where + ": sparse index " + std::to_string(index) + " out of range");
      for (size_t k = 0; k < comps; ++k) {
        (*out)[index * comps + k] = Component(vdata + i * vstride + k * comp_size, a.componentType);
      }
    }
    return Status::Ok();
  }

  const tinygltf::Model& m_;
  std::string file_;
};

// One animated property of one joint.
struct Track {
  int joint = 0;
  int path = kTranslation;
  int interpolation = 0;  // 0 LINEAR, 1 STEP, 2 CUBICSPLINE
  std::vector<float> times;
  std::vector<float> values;  // keys x width (x 3 for CUBICSPLINE: in-tangent, value, out-tangent)
};

// Value of a track at time t, per the glTF sampler rules (clamped outside the keys).
void SampleTrack(const Track& tr, double t, float* out) {
  const int w = kPathWidth[tr.path];
  const size_t n = tr.times.size();
  const size_t stride = tr.interpolation == 2 ? 3 : 1;
  const size_t value_at = tr.interpolation == 2 ? 1 : 0;  // cubic: the value sits between tangents
  auto key = [&](size_t k, size_t part) { return &tr.values[(k * stride + part) * w]; };
  size_t k = 0;
  if (t <= tr.times.front() || n == 1) {
    std::copy_n(key(0, value_at), w, out);
    return;
  }
  if (t >= tr.times.back()) {
    std::copy_n(key(n - 1, value_at), w, out);
    return;
  }
  k = static_cast<size_t>(std::upper_bound(tr.times.begin(), tr.times.end(), t) -
                          tr.times.begin()) -
      1;
  const double t0 = tr.times[k], t1 = tr.times[k + 1];
  const double dt = t1 - t0;
  const double s = dt > 0 ? (t - t0) / dt : 0.0;
  if (tr.interpolation == 1) {
    std::copy_n(key(k, 0), w, out);
    return;
  }
  if (tr.interpolation == 2) {
    const double s2 = s * s, s3 = s2 * s;
    const float* v0 = key(k, 1);
    const float* b0 = key(k, 2);
    const float* v1 = key(k + 1, 1);
    const float* a1 = key(k + 1, 0);
    for (int i = 0; i < w; ++i) {
      out[i] = static_cast<float>((2 * s3 - 3 * s2 + 1) * v0[i] + (s3 - 2 * s2 + s) * dt * b0[i] +
                                  (-2 * s3 + 3 * s2) * v1[i] + (s3 - s2) * dt * a1[i]);
    }
  } else if (tr.path == kRotation) {
    const Eigen::Quaternionf q0(key(k, 0)[3], key(k, 0)[0], key(k, 0)[1], key(k, 0)[2]);
    const Eigen::Quaternionf q1(key(k + 1, 0)[3], key(k + 1, 0)[0], key(k + 1, 0)[1],
                                key(k + 1, 0)[2]);
    const Eigen::Quaternionf q = q0.normalized().slerp(static_cast<float>(s), q1.normalized());
    out[0] = q.x(), out[1] = q.y(), out[2] = q.z(), out[3] = q.w();
    return;
  } else {
    for (int i = 0; i < w; ++i) {
      out[i] = static_cast<float>((1 - s) * key(k, 0)[i] + s * key(k + 1, 0)[i]);
    }
  }
  if (tr.path == kRotation) {
    const double norm = std::sqrt(double(out[0]) * out[0] + double(out[1]) * out[1] +
                                  double(out[2]) * out[2] + double(out[3]) * out[3]);
    if (norm > 0) {
      for (int i = 0; i < 4; ++i) out[i] = static_cast<float>(out[i] / norm);
    }
  }
}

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

std::string ShortestText(double v) {
  char buffer[64];
  const auto r = std::to_chars(buffer, buffer + sizeof(buffer), v);
  return std::string(buffer, r.ptr);
}

int PathIndex(const std::string& path) {
  if (path == "translation") return kTranslation;
  if (path == "rotation") return kRotation;
  if (path == "scale") return kScale;
  return -1;  // "weights" (morph targets) are not skeletal motion
}

struct SkeletonMap {
  Skeleton skeleton;
  std::vector<int> node_to_joint;  // -1 for nodes outside the skeleton
};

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

Status ReadTracks(const Importer& im, const tinygltf::Animation& anim, const SkeletonMap& map,
                  std::vector<Track>* tracks) {
  const std::string where = "animation '" + anim.name + "'";
  std::vector<std::array<bool, kPathCount>> seen(map.skeleton.joint_count(), {false, false, false});
  for (const tinygltf::AnimationChannel& ch : anim.channels) {
    const int path = PathIndex(ch.target_path);
    if (path < 0 || map.node_to_joint[ch.target_node] < 0) continue;
    Track tr;
    tr.joint = map.node_to_joint[ch.target_node];
    tr.path = path;
    if (seen[tr.joint][path]) {
      return im.Error(where + " animates " + ch.target_path + " of node " +
                      std::to_string(ch.target_node) + " twice");
    }
    seen[tr.joint][path] = true;
    if (ch.sampler < 0 || ch.sampler >= static_cast<int>(anim.samplers.size())) {
      return im.Error(where + ": sampler " + std::to_string(ch.sampler) + " does not exist");
    }
    const tinygltf::AnimationSampler& smp = anim.samplers[ch.sampler];
    if (smp.interpolation.empty() || smp.interpolation == "LINEAR") {
      tr.interpolation = 0;
    } else if (smp.interpolation == "STEP") {
      tr.interpolation = 1;
    } else if (smp.interpolation == "CUBICSPLINE") {
      tr.interpolation = 2;
    } else {
      return im.Error(where + ": unknown interpolation '" + smp.interpolation + "'");
    }
    if (Status s = im.ReadAccessor(smp.input, TINYGLTF_TYPE_SCALAR, false, &tr.times); !s.ok()) {
      return s;
    }
    const int type = path == kRotation ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3;
    if (Status s = im.ReadAccessor(smp.output, type, path == kRotation, &tr.values); !s.ok()) {
      return s;
    }
    const size_t keys = tr.times.size();
    const size_t expected = keys * (tr.interpolation == 2 ? 3 : 1) * kPathWidth[path];
    if (keys == 0 || tr.values.size() != expected) {
      return im.Error(where + ": sampler " + std::to_string(ch.sampler) + " has " +
                      std::to_string(keys) + " key times and " +
                      std::to_string(tr.values.size() / kPathWidth[path]) + " output elements");
    }
    for (size_t k = 0; k < keys; ++k) {
      if (!std::isfinite(tr.times[k]) || (k > 0 && !(tr.times[k] > tr.times[k - 1]))) {
        return im.Error(where + ": key times of sampler " + std::to_string(ch.sampler) +
                        " are not finite and strictly increasing (key " + std::to_string(k) + ")");
      }
    }
    tracks->push_back(std::move(tr));
  }
  return Status::Ok();
}

// Frame time of a keyframe grid that every track shares and that is uniform, or 0.
double SharedUniformGrid(const std::vector<Track>& tracks) {
  const std::vector<float>& times = tracks.front().times;
  for (const Track& tr : tracks) {
    if (tr.times != times) return 0;
  }
  if (times.size() < 2) return 0;
  const double dt = (double(times.back()) - times.front()) / static_cast<double>(times.size() - 1);
  for (size_t k = 0; k < times.size(); ++k) {
    if (std::fabs(times[k] - (times.front() + static_cast<double>(k) * dt)) > 1e-3 * dt) return 0;
  }
  return dt;
}

Status BuildClip(const Importer& im, const tinygltf::Animation& anim, const SkeletonMap& map,
                 const std::vector<float>& rest, const GltfImportOptions& options, Clip* clip) {
  std::vector<Track> tracks;
  if (Status s = ReadTracks(im, anim, map, &tracks); !s.ok()) return s;
  const Skeleton& sk = map.skeleton;
  clip->skeleton = sk;
  const size_t channels = sk.channel_count();
  auto first_channel = [&](const Track& tr) {
    for (uint32_t c = sk.channel_begin[tr.joint]; c < sk.channel_begin[tr.joint + 1]; ++c) {
      if (sk.channels[c] == kPathFirst[tr.path]) return c;
    }
    return sk.channel_begin[tr.joint];  // unreachable: BuildSkeleton gave the joint this path
  };
  if (tracks.empty()) {
    clip->frame_count = 1;
    clip->frame_time = 1.0 / options.resample_fps;
    clip->values = rest;
    return Status::Ok();
  }
  const double grid = SharedUniformGrid(tracks);
  double start = tracks.front().times.front(), end = tracks.front().times.back();
  for (const Track& tr : tracks) {
    start = std::min<double>(start, tr.times.front());
    end = std::max<double>(end, tr.times.back());
  }
  int64_t frames = 0;
  if (grid > 0) {
    frames = static_cast<int64_t>(tracks.front().times.size());
    clip->frame_time = grid;
  } else {
    if (!(options.resample_fps > 0 && options.resample_fps <= 10000)) {
      return im.Error("resample rate must be in (0, 10000] fps");
    }
    const double span_frames = (end - start) * options.resample_fps;
    if (span_frames > GltfLimits::kMaxFrames) {
      return im.Error("animation '" + anim.name + "' lasts " + std::to_string(end - start) +
                      " s, over the frame limit at " + std::to_string(options.resample_fps) +
                      " fps");
    }
    frames = static_cast<int64_t>(std::ceil(span_frames - 1e-6)) + 1;
    clip->frame_time = 1.0 / options.resample_fps;
    clip->SetLabel("gltf_resampled_fps", ShortestText(options.resample_fps));
  }
  if (frames > GltfLimits::kMaxFrames) {
    return im.Error("animation '" + anim.name + "' has " + std::to_string(frames) +
                    " keyframes, over the limit of " + std::to_string(GltfLimits::kMaxFrames));
  }
  if (uint64_t(frames) * channels > GltfLimits::kMaxValues) {
    return im.Error("animation '" + anim.name + "': " + std::to_string(frames) + " frames x " +
                    std::to_string(channels) + " channels is over the limit of " +
                    std::to_string(GltfLimits::kMaxValues) + " values");
  }
  if (start != 0) clip->SetLabel("gltf_start_time", ShortestText(start));
  clip->frame_count = static_cast<int32_t>(frames);
  clip->values.resize(static_cast<size_t>(frames) * channels);
  for (int64_t f = 0; f < frames; ++f) {
    std::copy(rest.begin(), rest.end(), clip->values.begin() + f * channels);
  }
  for (const Track& tr : tracks) {
    const uint32_t c0 = first_channel(tr);
    const int w = kPathWidth[tr.path];
    for (int64_t f = 0; f < frames; ++f) {
      float* dst = &clip->values[f * channels + c0];
      if (grid > 0) {
        const size_t at = tr.interpolation == 2 ? (f * 3 + 1) * w : f * w;
        std::copy_n(&tr.values[at], w, dst);  // exact keyframe values
      } else {
        SampleTrack(tr, std::min(end, start + static_cast<double>(f) * clip->frame_time), dst);
      }
    }
  }
  return Status::Ok();
}

// External buffers go through ReadFile: regular files only, at most the glTF size limit (a uri
// naming a device or a huge file is an error, not unbounded memory).
bool ReadBoundedFile(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                     void*) {
  std::string bytes;
  if (const Status s = ReadFile(path, GltfLimits::kMaxFileBytes, &bytes); !s.ok()) {
    if (err != nullptr) *err += s.message() + "\n";
    return false;
  }
  out->assign(bytes.begin(), bytes.end());
  return true;
}

}  // namespace

Status ReadGltf(std::string_view bytes, const std::string& file_name,
                const GltfImportOptions& options, std::vector<Clip>* clips) {
  if (bytes.size() > GltfLimits::kMaxFileBytes) {
    return Status::Error(file_name + ": file is over the " +
                         std::to_string(GltfLimits::kMaxFileBytes) + "-byte limit");
  }
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(SkipImage, nullptr);
  loader.SetFsCallbacks({&tinygltf::FileExists, &tinygltf::ExpandFilePath, &ReadBoundedFile,
                         &tinygltf::WriteWholeFile, nullptr});
  tinygltf::Model model;
  std::string err, warn;
  const std::string base_dir = std::filesystem::path(file_name).parent_path().string();
  const bool binary = bytes.size() >= 4 && bytes.substr(0, 4) == "glTF";
  const auto size = static_cast<unsigned int>(bytes.size());
  const bool loaded =
      binary ? loader.LoadBinaryFromMemory(&model, &err, &warn,
                                           reinterpret_cast<const unsigned char*>(bytes.data()),
                                           size, base_dir)
             : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(), size, base_dir);
  if (!loaded) {
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    return Status::Error(file_name + ": " + (err.empty() ? "not a valid glTF file" : err));
  }
  Importer im(model, file_name);
  std::vector<int> node_parents;
  if (Status s = NodeParents(im, &node_parents); !s.ok()) return s;
  clips->clear();
  if (model.animations.empty()) return Status::Ok();
  SkeletonMap map;
  if (Status s = BuildSkeleton(im, node_parents, &map); !s.ok()) {
    return s.message().starts_with(file_name) ? s : im.Error(s.message());
  }
  const std::vector<float> rest = RestFrame(map.skeleton);
  const std::string stem = std::filesystem::path(file_name).stem().string();
  for (size_t a = 0; a < model.animations.size(); ++a) {
    Clip clip;
    const tinygltf::Animation& anim = model.animations[a];
    clip.name = anim.name.empty() ? stem + "_anim" + std::to_string(a) : anim.name;
    clip.source_path = file_name;
    if (Status s = BuildClip(im, anim, map, rest, options, &clip); !s.ok()) return s;
    if (Status s = clip.Validate(); !s.ok()) return im.Error(s.message());
    clips->push_back(std::move(clip));
  }
  return Status::Ok();
}

Status ReadGltfFile(const std::string& path, const GltfImportOptions& options,
                    std::vector<Clip>* clips) {
  std::string bytes;
  if (Status s = ReadFile(path, GltfLimits::kMaxFileBytes, &bytes); !s.ok()) return s;
  return ReadGltf(bytes, path, options, clips);
}

}  // namespace mocapdb::importers
