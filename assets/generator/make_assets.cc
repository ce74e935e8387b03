// Writes the bundled sample motions: `mocapdb_make_assets OUT_DIR`. Deterministic: the committed
// files under assets/ are its output, and a test checks that they still are.

#include <cstdio>
#include <filesystem>
#include <string>

#include "humanoid.h"
#include "mocapdb/importers/bvh.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/gltf.h"

namespace {

using mocapdb::assets::Motion;
using mocapdb::importers::BvhNumberFormat;
using mocapdb::runtime::Status;

constexpr Motion kMotions[] = {Motion::kWalk, Motion::kRun,  Motion::kJump,
                               Motion::kWave, Motion::kKick, Motion::kTurn};
constexpr int kBvhTakes = 3;

// Each take differs in tempo, amplitude, noise, length, frame rate and the text layout of its
// numbers, so the importers meet %g and fixed-decimal files, trailing blanks and tabs.
mocapdb::assets::TakeStyle StyleFor(int motion, int take) {
  mocapdb::assets::TakeStyle s;
  s.speed = 0.85 + 0.15 * take;
  s.amplitude = 0.9 + 0.1 * take;
  s.noise_degrees = 0.2 + 0.4 * take;
  s.duration = 2.0 + 0.5 * take;
  s.fps = take == 2 ? 60.0 : 30.0;
  s.seed = 1000u * static_cast<uint64_t>(motion + 1) + static_cast<uint64_t>(take);
  return s;
}

Status WriteBvhTake(const mocapdb::runtime::Clip& clip, int take, const std::string& path) {
  mocapdb::importers::BvhFormat format;
  const BvhNumberFormat number = take == 0   ? BvhNumberFormat{BvhNumberFormat::Kind::kGeneral, 6}
                                 : take == 1 ? BvhNumberFormat{BvhNumberFormat::Kind::kFixed, 4}
                                             : BvhNumberFormat{BvhNumberFormat::Kind::kFixed, 6};
  if (Status s = mocapdb::importers::MakeBvhFormat(clip, number, &format); !s.ok()) return s;
  if (take == 0) format.line_suffix = " ";  // Bandai-style trailing blank
  if (take == 2) format.separator = "\t";
  // Values must be the ones the text says: round through the printed form first.
  mocapdb::runtime::Clip printed = clip;
  char buffer[96];
  for (float& v : printed.values) {
    const size_t n = mocapdb::importers::FormatBvhNumber(v, number, buffer);
    v = std::stof(std::string(buffer, n));
  }
  return mocapdb::importers::WriteBvhFile(printed, format, path);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  namespace fs = std::filesystem;
  const fs::path out = argv[1];
  fs::create_directories(out / "bvh");
  fs::create_directories(out / "gltf");
  std::string labels = "file,content,take\n";
  for (int m = 0; m < static_cast<int>(std::size(kMotions)); ++m) {
    const std::string motion = mocapdb::assets::MotionName(kMotions[m]);
    for (int take = 0; take < kBvhTakes + 1; ++take) {
      char take_id[16];  // room for any int, so -Wformat-truncation has nothing to say
      std::snprintf(take_id, sizeof(take_id), "%03d", take + 1);
      const std::string name = motion + "_" + take_id;
      const auto clip = mocapdb::assets::MakeHumanoidClip(kMotions[m], StyleFor(m, take), name);
      std::string rel;
      Status s;
      if (take < kBvhTakes) {
        rel = "bvh/" + name + ".bvh";
        s = WriteBvhTake(clip, take, (out / rel).string());
      } else {
        rel = "gltf/" + name + ".gltf";  // the fourth take of each motion, as glTF
        s = mocapdb::importers::WriteGltfFile({mocapdb::assets::ToQuaternionClip(clip)},
                                              (out / rel).string());
      }
      if (!s.ok()) {
        std::fprintf(stderr, "error: %s\n", s.message().c_str());
        return 1;
      }
      labels += rel + "," + motion + "," + take_id + "\n";
    }
  }
  if (Status s = mocapdb::importers::WriteFileAtomic((out / "labels.csv").string(), labels);
      !s.ok()) {
    std::fprintf(stderr, "error: %s\n", s.message().c_str());
    return 1;
  }
  return 0;
}
