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

#include "gltf_importer.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/gltf.h"

namespace mocapdb::importers {

using runtime::ChannelType;
using runtime::Skeleton;

namespace {

using namespace gltf_detail;  // NOLINT: the reader's own internals

// Images are irrelevant to motion; skipping them keeps a model with a broken texture importable.
bool SkipImage(tinygltf::Image*, const int, std::string*, std::string*, int, int,
               const unsigned char*, int, void*) {
  return true;
}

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
  // Between two equal keys (a channel holding still, its keys in between dropped) the value is
  // theirs, bit for bit: interpolated, it could come out an ulp away.
  if (tr.interpolation == 1 ||
      (tr.interpolation == 0 && std::memcmp(key(k, 0), key(k + 1, 0), w * sizeof(float)) == 0)) {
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

std::string ShortestText(double v) {
  char buffer[64];
  const auto r = std::to_chars(buffer, buffer + sizeof(buffer), v);
  return std::string(buffer, r.ptr);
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

// Frame time of the uniform grid that every key of every track lies on, or 0. It is the grid of
// the track with the most keys, which may miss a few of its points (an exporter drops the keys of
// a channel while it holds still); the other tracks' keys must fall on it too (exporters leave a
// constant channel one key or two, and a sparsely keyed one a key every few frames).
double KeyGrid(const std::vector<Track>& tracks) {
  const Track* densest = &tracks.front();
  for (const Track& tr : tracks) {
    if (tr.times.size() > densest->times.size()) densest = &tr;
  }
  const double dt = GridOfKeys(densest->times);
  if (dt <= 0) return 0;
  for (const Track& tr : tracks) {
    if (!OnKeyGrid(tr.times, densest->times.front(), dt)) return 0;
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
  const double grid = KeyGrid(tracks);
  double start = tracks.front().times.front(), end = tracks.front().times.back();
  for (const Track& tr : tracks) {
    start = std::min<double>(start, tr.times.front());
    end = std::max<double>(end, tr.times.back());
  }
  int64_t frames = 0;
  if (grid > 0) {
    const double span_frames = std::round((end - start) / grid);
    if (span_frames > GltfLimits::kMaxFrames) {
      return im.Error("animation '" + anim.name + "' has keys " + std::to_string(end - start) +
                      " s apart, over the frame limit at their spacing of " + std::to_string(grid) +
                      " s");
    }
    frames = static_cast<int64_t>(span_frames) + 1;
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
    size_t key = 0;  // on a grid, the track's next key
    for (int64_t f = 0; f < frames; ++f) {
      float* dst = &clip->values[f * channels + c0];
      if (grid > 0 && key < tr.times.size() && std::llround((tr.times[key] - start) / grid) == f) {
        const size_t at = tr.interpolation == 2 ? (key * 3 + 1) * w : key * w;
        std::copy_n(&tr.values[at], w, dst);  // exact keyframe values
        ++key;
      } else {  // resampled, or between a sparse track's keys (or past its ends) on a grid
        SampleTrack(tr, std::min(end, start + static_cast<double>(f) * clip->frame_time), dst);
      }
    }
  }
  return Status::Ok();
}

// tinygltf's own FileExists opens the file to see it is there, and an open of a FIFO waits for a
// writer forever: a stat opens nothing. What is there and not a file is then refused by
// ReadBoundedFile with its reason.
bool PathExists(const std::string& path, void*) {
  std::error_code ec;
  return std::filesystem::exists(path, ec);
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

// A uri's path as tinygltf opens it (its dlib::urldecode, private to its implementation): '+'
// is a space, '%' and the next two characters a byte (a character that is not hex counts 0).
std::string UriPath(const std::string& uri) {
  const auto hex = [](char c) {
    return c >= '0' && c <= '9'   ? c - '0'
           : c >= 'a' && c <= 'f' ? c - 'a' + 10
           : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                  : 0;
  };
  std::string out;
  for (size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '+') {
      out += ' ';
    } else if (uri[i] == '%' && uri.size() > i + 2) {
      out += char(hex(uri[i + 1]) * 16 + hex(uri[i + 2]));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

}  // namespace

Status ReadGltf(std::string_view bytes, const std::string& file_name,
                const GltfImportOptions& options, std::vector<Clip>* clips,
                std::vector<GltfBufferFile>* buffers) {
  if (bytes.size() > GltfLimits::kMaxFileBytes) {
    return Status::Error(file_name + ": file is over the " +
                         std::to_string(GltfLimits::kMaxFileBytes) + "-byte limit");
  }
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(SkipImage, nullptr);
  loader.SetFsCallbacks({&PathExists, &tinygltf::ExpandFilePath, &ReadBoundedFile,
                         &tinygltf::WriteWholeFile, nullptr});
  tinygltf::Model model;
  std::string err, warn;
  const std::string base_dir = std::filesystem::path(file_name).parent_path().string();
  const bool binary = bytes.size() >= 4 && bytes.substr(0, 4) == "glTF";
  std::string rewritten;  // the file as tinygltf reads it, where meshopt placeholders need one
  if (StandInPlaceholderBuffers(bytes, binary, &rewritten)) bytes = rewritten;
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
  if (buffers != nullptr) {
    buffers->clear();
    for (const tinygltf::Buffer& b : model.buffers) {
      if (b.uri.empty() || tinygltf::IsDataURI(b.uri)) continue;
      // tinygltf read the whole file and checked that its size is the buffer's byteLength.
      buffers->push_back({UriPath(b.uri), std::string(b.data.begin(), b.data.end())});
    }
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
                    std::vector<Clip>* clips, GltfSourceFiles* source) {
  std::string bytes;
  if (Status s = ReadFile(path, GltfLimits::kMaxFileBytes, &bytes); !s.ok()) return s;
  const Status s =
      ReadGltf(bytes, path, options, clips, source != nullptr ? &source->buffers : nullptr);
  if (source != nullptr) source->file = std::move(bytes);
  return s;
}

}  // namespace mocapdb::importers
