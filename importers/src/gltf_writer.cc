#include <tiny_gltf.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <sstream>

#include "gltf_importer.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/gltf.h"

namespace mocapdb::importers {

using runtime::ChannelType;
using runtime::Skeleton;

namespace {

struct Group {
  const char* path;
  ChannelType first;
  int width;
  int type;
};
constexpr Group kGroups[] = {
    {"translation", ChannelType::kTranslationX, 3, TINYGLTF_TYPE_VEC3},
    {"rotation", ChannelType::kQuaternionX, 4, TINYGLTF_TYPE_VEC4},
    {"scale", ChannelType::kScaleX, 3, TINYGLTF_TYPE_VEC3},
};

// Channel index of each component of a group on a joint; false if the joint lacks the group.
bool GroupChannels(const Skeleton& sk, int joint, const Group& g, int* out) {
  int found = 0;
  for (uint32_t c = sk.channel_begin[joint]; c < sk.channel_begin[joint + 1]; ++c) {
    const int k = static_cast<int>(sk.channels[c]) - static_cast<int>(g.first);
    if (k >= 0 && k < g.width) out[k] = static_cast<int>(c), ++found;
  }
  return found == g.width;
}

// Appends floats to the buffer as a new view + accessor; returns the accessor index.
int AddAccessor(tinygltf::Model* m, const std::vector<float>& data, int type, size_t count,
                bool with_bounds) {
  tinygltf::Buffer& buffer = m->buffers[0];
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = buffer.data.size();
  view.byteLength = data.size() * sizeof(float);
  buffer.data.resize(buffer.data.size() + view.byteLength);
  std::memcpy(buffer.data.data() + view.byteOffset, data.data(), view.byteLength);
  m->bufferViews.push_back(view);
  tinygltf::Accessor a;
  a.bufferView = static_cast<int>(m->bufferViews.size()) - 1;
  a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  a.type = type;
  a.count = count;
  if (with_bounds && !data.empty()) {  // the spec requires min/max on animation inputs
    a.minValues = {data.front()};
    a.maxValues = {data.back()};
  }
  m->accessors.push_back(a);
  return static_cast<int>(m->accessors.size()) - 1;
}

std::vector<float> KeyTimes(const Clip& clip, double start) {
  std::vector<float> times(size_t(clip.frame_count));
  for (int f = 0; f < clip.frame_count; ++f) {
    times[f] = static_cast<float>(start + f * clip.frame_time);
  }
  return times;
}

}  // namespace

Status WriteGltfFile(const std::vector<Clip>& clips, const std::string& path) {
  std::string text;
  if (Status s = WriteGltf(clips, path, &text); !s.ok()) return s;
  return WriteFileAtomic(path, text);
}

Status WriteGltf(const std::vector<Clip>& clips, const std::string& path, std::string* text) {
  if (clips.empty()) return Status::Error(path + ": no clips to write");
  const Skeleton& sk = clips.front().skeleton;
  for (const Clip& clip : clips) {
    if (Status s = clip.Validate(); !s.ok()) return s.Prefixed(path);
    if (!(clip.skeleton == sk)) {
      return Status::Error(path + ": clip '" + clip.name + "' has another skeleton");
    }
  }
  int channels_in_groups = 0;
  for (int j = 0; j < sk.joint_count(); ++j) {
    for (const Group& g : kGroups) {
      int idx[4];
      channels_in_groups += GroupChannels(sk, j, g, idx) ? g.width : 0;
    }
  }
  if (channels_in_groups != sk.channel_count()) {
    return Status::Error(path +
                         ": glTF needs whole translation, quaternion and scale channel groups");
  }

  tinygltf::Model m;
  m.asset.version = "2.0";
  m.asset.generator = "mocapdb";
  m.buffers.resize(1);
  tinygltf::Skin skin;
  for (int j = 0; j < sk.joint_count(); ++j) {
    tinygltf::Node node;
    node.name = sk.joint_names[j];
    const Eigen::Vector3f& t = sk.rest_translations[j];
    const Eigen::Quaternionf& r = sk.rest_rotations[j];
    const Eigen::Vector3f& s = sk.rest_scales[j];
    node.translation = {t.x(), t.y(), t.z()};
    node.rotation = {r.x(), r.y(), r.z(), r.w()};
    node.scale = {s.x(), s.y(), s.z()};
    m.nodes.push_back(node);
    if (sk.parents[j] >= 0) m.nodes[sk.parents[j]].children.push_back(j);
    skin.joints.push_back(j);
  }
  m.skins.push_back(skin);
  tinygltf::Scene scene;
  for (int j = 0; j < sk.joint_count(); ++j) {
    if (sk.parents[j] < 0) scene.nodes.push_back(j);
  }
  m.scenes.push_back(scene);
  m.defaultScene = 0;

  for (const Clip& clip : clips) {
    tinygltf::Animation anim;
    anim.name = clip.name;
    // Keys from where the source's started (the importer's gltf_start_time), so that the clip
    // read back starts there too; from 0 where, that late, float key times would no longer look
    // uniform to a reader, which would resample the frames instead of taking them.
    double start = 0;
    if (const std::string* label = clip.FindLabel("gltf_start_time")) {
      const char* end = label->data() + label->size();
      if (std::from_chars(label->data(), end, start).ptr != end || !std::isfinite(start)) start = 0;
    }
    std::vector<float> times = KeyTimes(clip, start);
    // The reader's test for one channel's keys (gltf_reader.cc, KeyGrid).
    const double grid = gltf_detail::GridOfKeys(times);
    if (start != 0 && clip.frame_count > 1 &&
        (grid == 0 || !gltf_detail::OnKeyGrid(times, times.front(), grid))) {
      times = KeyTimes(clip, 0);
    }
    const int input = AddAccessor(&m, times, TINYGLTF_TYPE_SCALAR, times.size(), true);
    for (int j = 0; j < sk.joint_count(); ++j) {
      for (const Group& g : kGroups) {
        int idx[4];
        if (!GroupChannels(sk, j, g, idx)) continue;
        std::vector<float> out;
        out.reserve(static_cast<size_t>(clip.frame_count) * g.width);
        for (int f = 0; f < clip.frame_count; ++f) {
          for (int k = 0; k < g.width; ++k) out.push_back(clip.frame(f)[idx[k]]);
        }
        tinygltf::AnimationSampler sampler;
        sampler.input = input;
        sampler.output = AddAccessor(&m, out, g.type, clip.frame_count, false);
        sampler.interpolation = "LINEAR";
        anim.samplers.push_back(sampler);
        tinygltf::AnimationChannel channel;
        channel.sampler = static_cast<int>(anim.samplers.size()) - 1;
        channel.target_node = j;
        channel.target_path = g.path;
        anim.channels.push_back(channel);
      }
    }
    m.animations.push_back(anim);
  }
  m.buffers[0].data.resize((m.buffers[0].data.size() + 3) & ~size_t{3});
  tinygltf::TinyGLTF writer;
  std::ostringstream stream;
  if (!writer.WriteGltfSceneToStream(&m, stream, /*prettyPrint=*/true, /*writeBinary=*/false)) {
    return Status::Error(path + ": tinygltf could not serialize the model");
  }
  *text = std::move(stream).str();
  return Status::Ok();
}

}  // namespace mocapdb::importers
