// Internal to the glTF reader: the checked view of a tinygltf model, and the skeleton built
// from its nodes (gltf_skeleton.cc).
#pragma once

#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "gltf_meshopt.h"
#include "mocapdb/importers/gltf.h"

namespace mocapdb::importers::gltf_detail {

using runtime::ChannelType;
using runtime::Skeleton;

// How far a key time t may be from its grid point of step dt: 0.1% of a step, plus the float
// rounding of t itself (a float key time of a long clip is off its grid point by up to half an
// ulp, more than 0.1% of a 30 fps step after 1024 s). Past a quarter step the grid's points can no
// longer be told apart: -1.
inline double KeyTolerance(float t, double dt) {
  const double tolerance = 1e-3 * dt + std::fabs(double(t)) * 0x1p-23;
  return tolerance < 0.25 * dt ? tolerance : -1;
}

// The step of the grid the keys lie on, or 0 where that grid would be more than a fifth missing
// points (keys unevenly spaced, not a few dropped). The shortest interval is a step; the steps
// are counted interval by interval (each a float rounding away from a whole number of them), so
// that the step comes out exact over the whole span, however long.
inline double GridOfKeys(const std::vector<float>& times) {
  if (times.size() < 2) return 0;
  double shortest = INFINITY;
  for (size_t k = 0; k + 1 < times.size(); ++k) {
    shortest = std::min(shortest, double(times[k + 1]) - times[k]);
  }
  if (!(shortest > 0)) return 0;
  double steps = 0;
  for (size_t k = 0; k + 1 < times.size(); ++k) {
    steps += std::round((double(times[k + 1]) - times[k]) / shortest);
  }
  if (steps > 1.25 * double(times.size() - 1)) return 0;
  return (double(times.back()) - times.front()) / steps;
}

// True if every key time lies on a point of the grid `origin + k * dt` (KeyTolerance), each on a
// point of its own.
inline bool OnKeyGrid(const std::vector<float>& times, double origin, double dt) {
  double previous = -INFINITY;
  for (const float t : times) {
    const double k = std::round((double(t) - origin) / dt);
    if (k <= previous || !(std::fabs(double(t) - (origin + k * dt)) <= KeyTolerance(t, dt))) {
      return false;
    }
    previous = k;
  }
  return true;
}

enum Path : int { kTranslation = 0, kRotation = 1, kScale = 2, kPathCount = 3 };
constexpr int kPathWidth[kPathCount] = {3, 4, 3};
constexpr ChannelType kPathFirst[kPathCount] = {ChannelType::kTranslationX,
                                                ChannelType::kQuaternionX, ChannelType::kScaleX};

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
    const unsigned char* view_data = nullptr;
    if (const tinygltf::Value* ext = MeshoptExtension(v)) {
      if (Status s = DecodedView(view_index, *ext, &view_data); !s.ok()) return s;
    } else {
      if (v.buffer < 0 || v.buffer >= static_cast<int>(m_.buffers.size())) {
        return Error(where + ": buffer " + std::to_string(v.buffer) + " does not exist");
      }
      const size_t buffer_size = m_.buffers[v.buffer].data.size();
      if (v.byteOffset > buffer_size || v.byteLength > buffer_size - v.byteOffset) {
        return Error(where + ": buffer view " + std::to_string(view_index) +
                     " reaches past the end of buffer " + std::to_string(v.buffer) +
                     " (missing or short buffer?)");
      }
      view_data = m_.buffers[v.buffer].data.data() + v.byteOffset;
    }
    *stride = v.byteStride != 0 ? v.byteStride : element_size;
    if (*stride < element_size) return Error(where + ": byte stride smaller than an element");
    if (count > 0 && (offset > v.byteLength || (count - 1) > (v.byteLength - offset) / *stride ||
                      (count - 1) * *stride + element_size > v.byteLength - offset)) {
      return Error(where + ": " + std::to_string(count) +
                   " elements reach past the end of buffer view " + std::to_string(view_index));
    }
    *data = view_data + offset;
    return Status::Ok();
  }

  // A compressed view's bytes, decoded the first time an accessor reads it (only the views that
  // hold motion and skins are: meshes are never decoded).
  Status DecodedView(int index, const tinygltf::Value& ext, const unsigned char** data) const {
    auto it = decoded_views_.find(index);
    if (it == decoded_views_.end()) {
      std::vector<unsigned char> bytes;
      if (Status s = DecodeMeshoptView(m_, index, ext, &bytes); !s.ok()) {
        return Error(s.message());
      }
      // Views may share their compressed bytes: the file's size bounds each, not their sum.
      decoded_bytes_ += bytes.size();
      if (decoded_bytes_ > GltfLimits::kMaxFileBytes) {
        return Error("meshopt compressed views decode to more than " +
                     std::to_string(GltfLimits::kMaxFileBytes) + " bytes in all");
      }
      it = decoded_views_.emplace(index, std::move(bytes)).first;
    }
    *data = it->second.data();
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
  mutable std::map<int, std::vector<unsigned char>> decoded_views_;
  mutable uint64_t decoded_bytes_ = 0;
};

inline int PathIndex(const std::string& path) {
  if (path == "translation") return kTranslation;
  if (path == "rotation") return kRotation;
  if (path == "scale") return kScale;
  return -1;  // "weights" (morph targets) are not skeletal motion
}

struct SkeletonMap {
  Skeleton skeleton;
  std::vector<int> node_to_joint;  // -1 for nodes outside the skeleton
};

// Node parents from the children lists, rejecting shared children and cycles.
Status NodeParents(const Importer& im, std::vector<int>* parents);
// Chooses the skeleton's nodes and orders them parents first (depth-first over the node tree).
Status BuildSkeleton(const Importer& im, const std::vector<int>& node_parents, SkeletonMap* out);
// One frame of every channel at its rest value.
std::vector<float> RestFrame(const Skeleton& sk);

}  // namespace mocapdb::importers::gltf_detail
