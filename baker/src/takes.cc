#include "mocapdb/baker/takes.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "mocapdb/importers/bvh.h"
#include "mocapdb/importers/import.h"

namespace mocapdb::baker {

namespace {

// Makes `dir`, then reads every BVH clip of `inputs` (in FindMotionFiles order) and hands it to
// `use(file, clip)`; other files are skipped.
template <typename Use>
runtime::Status ForEachBvhClip(const std::vector<std::string>& inputs, const std::string& dir,
                               Use&& use) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return runtime::Status::Error(dir + ": cannot create the folder: " + ec.message());
  for (const std::string& input : inputs) {
    std::vector<std::string> files;
    if (runtime::Status s = importers::FindMotionFiles(input, &files); !s.ok()) return s;
    for (const std::string& file : files) {
      if (std::filesystem::path(file).extension() != ".bvh") continue;
      runtime::Clip clip;
      if (runtime::Status s = importers::ReadBvhFile(file, &clip); !s.ok()) return s;
      if (runtime::Status s = use(file, std::move(clip)); !s.ok()) return s;
    }
  }
  return runtime::Status::Ok();
}

// A fresh format for the clip (MakeBvhFormat), written to dir/name.
runtime::Status WriteFresh(const runtime::Clip& clip, const std::string& dir,
                           const std::string& name) {
  importers::BvhFormat format;
  if (runtime::Status s = importers::MakeBvhFormat(clip, {}, &format); !s.ok()) return s;
  return importers::WriteBvhFile(clip, format, (std::filesystem::path(dir) / name).string());
}

}  // namespace

runtime::Status WriteJoinedTakes(const std::vector<std::string>& inputs, int per_take,
                                 const std::string& dir, size_t* written) {
  struct Take {
    runtime::Clip clip;
    int joined = 0;
  };
  std::vector<Take> open;  // being filled, one per skeleton and frame time
  *written = 0;
  const auto flush = [&](const Take& take) {
    char name[32];
    std::snprintf(name, sizeof name, "take_%04zu.bvh", (*written)++);
    return WriteFresh(take.clip, dir, name);
  };
  const runtime::Status read =
      ForEachBvhClip(inputs, dir, [&](const std::string&, runtime::Clip clip) -> runtime::Status {
        auto take = std::find_if(open.begin(), open.end(), [&](const Take& t) {
          return t.clip.skeleton == clip.skeleton && t.clip.frame_time == clip.frame_time;
        });
        if (take == open.end()) {
          open.push_back({std::move(clip), 1});
          take = open.end() - 1;
        } else {
          take->clip.values.insert(take->clip.values.end(), clip.values.begin(), clip.values.end());
          take->clip.frame_count += clip.frame_count;
          ++take->joined;
        }
        if (take->joined >= per_take) {
          if (runtime::Status s = flush(*take); !s.ok()) return s;
          open.erase(take);
        }
        return runtime::Status::Ok();
      });
  if (!read.ok()) return read;
  for (const Take& take : open) {
    if (runtime::Status s = flush(take); !s.ok()) return s;
  }
  return runtime::Status::Ok();
}

namespace {

// `angle` plus the whole turns that bring it nearest `reference` (degrees).
double NearestTurn(double angle, double reference) {
  return angle + 360.0 * std::round((reference - angle) / 360.0);
}

// One joint's Euler channels `at` (in the joint's order) between frames `a` and `b`, `w` in
// (0, 1), into `out`. Three angles about three axes are interpolated as the joint's rotation
// (slerp) and turned back into the angles nearest those of the shorter arc of each channel:
// angle by angle, a channel that wraps from 179 to -179 degrees would spin the joint through 0
// in between, and an Euler flip (x + 180, 180 - y, z + 180 between two frames) would swing it
// through poses that neither frame has. Fewer angles go the shorter arc each.
void InterpolateEuler(const runtime::Skeleton& sk, std::span<const uint32_t> at,
                      std::span<const float> a, std::span<const float> b, double w,
                      std::span<float> out) {
  const size_t n = at.size();
  double arc[3];
  int axes[3];
  for (size_t i = 0; i < n; ++i) {
    arc[i] = a[at[i]] + (NearestTurn(b[at[i]], a[at[i]]) - a[at[i]]) * w;
    axes[i] = runtime::ChannelComponent(sk.channels[at[i]]);
  }
  if (n != 3 || axes[0] == axes[1] || axes[1] == axes[2] || axes[0] == axes[2]) {
    for (size_t i = 0; i < n; ++i) out[at[i]] = float(arc[i]);
    return;
  }
  // In double, as the channels compose in BVH: R = R(axis 0) R(axis 1) R(axis 2).
  const auto rotation = [&](std::span<const float> v) {
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    for (int i = 0; i < 3; ++i) {
      q = q * Eigen::AngleAxisd(v[at[i]] * (M_PI / 180.0), Eigen::Vector3d::Unit(axes[i]));
    }
    return q;
  };
  const Eigen::Vector3d e =
      rotation(a).slerp(w, rotation(b)).toRotationMatrix().eulerAngles(axes[0], axes[1], axes[2]) /
      (M_PI / 180.0);
  // The same rotation has two sets of angles about three distinct axes, each up to whole turns.
  const double sets[2][3] = {{e[0], e[1], e[2]}, {e[0] + 180.0, 180.0 - e[1], e[2] + 180.0}};
  double best[3] = {arc[0], arc[1], arc[2]}, best_distance = INFINITY;
  for (const auto& set : sets) {
    double angles[3], distance = 0;
    for (int i = 0; i < 3; ++i) {
      angles[i] = NearestTurn(set[i], arc[i]);
      distance += (angles[i] - arc[i]) * (angles[i] - arc[i]);
    }
    if (distance < best_distance) std::copy(angles, angles + 3, best), best_distance = distance;
  }
  for (int i = 0; i < 3; ++i) out[at[i]] = float(best[i]);
}

}  // namespace

runtime::Status WriteFasterClips(const std::vector<std::string>& inputs, int multiple,
                                 const std::string& dir, size_t* written) {
  *written = 0;
  if (multiple < 1) return runtime::Status::Error("faster clips: the multiple must be at least 1");
  return ForEachBvhClip(inputs, dir, [&](const std::string& file, runtime::Clip clip) {
    if (clip.frame_count < 2) return runtime::Status::Ok();
    const runtime::Skeleton& sk = clip.skeleton;
    const size_t C = clip.channel_count(), F = size_t(clip.frame_count);
    const size_t frames = (F - 1) * size_t(multiple) + 1;
    std::vector<float> values(frames * C);
    for (size_t f = 0; f < frames; ++f) {
      const size_t a = std::min(f / size_t(multiple), F - 1), b = std::min(a + 1, F - 1);
      const double w = double(f - a * size_t(multiple)) / double(multiple);
      const std::span<const float> va = clip.frame(int(a)), vb = clip.frame(int(b));
      const std::span<float> out(&values[f * C], C);
      if (w == 0) {  // the source's own frames stay what they were, bit for bit
        std::copy(va.begin(), va.end(), out.begin());
        continue;
      }
      for (int j = 0; j < sk.joint_count(); ++j) {
        uint32_t euler[3];  // at most one channel per axis (Skeleton::Validate)
        size_t n = 0;
        for (uint32_t c = sk.channel_begin[j]; c < sk.channel_begin[j + 1]; ++c) {
          if (runtime::IsEulerRotation(sk.channels[c]) && n < 3) {
            euler[n++] = c;
          } else {
            out[c] = float(va[c] + (vb[c] - va[c]) * w);
          }
        }
        InterpolateEuler(sk, {euler, n}, va, vb, w, out);
      }
    }
    clip.values = std::move(values);
    clip.frame_count = int32_t(frames);
    clip.frame_time /= multiple;
    ++*written;
    return WriteFresh(clip, dir, std::filesystem::path(file).filename().string());
  });
}

}  // namespace mocapdb::baker
