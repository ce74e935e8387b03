#include "mocapdb/baker/takes.h"

#include <algorithm>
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

runtime::Status WriteFasterClips(const std::vector<std::string>& inputs, int multiple,
                                 const std::string& dir, size_t* written) {
  *written = 0;
  if (multiple < 1) return runtime::Status::Error("faster clips: the multiple must be at least 1");
  return ForEachBvhClip(inputs, dir, [&](const std::string& file, runtime::Clip clip) {
    if (clip.frame_count < 2) return runtime::Status::Ok();
    const size_t C = clip.channel_count(), F = size_t(clip.frame_count);
    const size_t frames = (F - 1) * size_t(multiple) + 1;
    std::vector<float> values(frames * C);
    for (size_t f = 0; f < frames; ++f) {
      const size_t a = std::min(f / size_t(multiple), F - 1), b = std::min(a + 1, F - 1);
      const float w = float(f - a * size_t(multiple)) / float(multiple);
      for (size_t c = 0; c < C; ++c) {
        const float va = clip.values[a * C + c], vb = clip.values[b * C + c];
        values[f * C + c] = va + (vb - va) * w;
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
