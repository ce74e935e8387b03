#include "mocapdb/baker/takes.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "mocapdb/importers/bvh.h"
#include "mocapdb/importers/import.h"

namespace mocapdb::baker {

runtime::Status WriteJoinedTakes(const std::vector<std::string>& inputs, int per_take,
                                 const std::string& dir, size_t* written) {
  struct Take {
    runtime::Clip clip;
    int joined = 0;
  };
  std::vector<Take> open;  // being filled, one per skeleton and frame time
  *written = 0;
  const auto flush = [&](const Take& take) {
    importers::BvhFormat format;
    if (runtime::Status s = importers::MakeBvhFormat(take.clip, {}, &format); !s.ok()) return s;
    char name[32];
    std::snprintf(name, sizeof name, "take_%04zu.bvh", (*written)++);
    return importers::WriteBvhFile(take.clip, format, (std::filesystem::path(dir) / name).string());
  };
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
    }
  }
  for (const Take& take : open) {
    if (runtime::Status s = flush(take); !s.ok()) return s;
  }
  return runtime::Status::Ok();
}

}  // namespace mocapdb::baker
