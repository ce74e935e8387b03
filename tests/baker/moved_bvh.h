// BVH text of a motion placed in a world that moves it: a new root joint above the old one whose
// channels turn or carry the whole motion, for the tests of the features' frame and of root
// motion.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "database_bytes.h"
#include "mocapdb/baker/bake.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/runtime/database.h"
#include "test_data.h"

namespace mocapdb::baker {

// The motion under a root joint "World" with `channels` ("1 Yrotation", "3 Xposition Zposition
// Yrotation"), whose values in frame n are the text world(n) gives. With `hold_first`, every frame
// holds the motion's first pose (only the world moves).
template <class World>
std::string WorldBvh(const std::string& text, const std::string& channels, World world,
                     bool hold_first = false) {
  const size_t root = text.find("ROOT ");
  const size_t motion = text.find("MOTION");
  std::string out = "HIERARCHY\nROOT World\n{\n  OFFSET 0 0 0\n  CHANNELS " + channels +
                    "\n  JOINT" + text.substr(root + 4, motion - root - 4) + "}\n";
  std::istringstream lines(text.substr(motion));
  std::string line, first;
  for (int n = 0; std::getline(lines, line); ++n) {
    if (n >= 3 && !line.empty() && line != "\r") {
      if (first.empty()) first = line;
      line = world(n - 3) + " " + (hold_first ? first : line);
    }
    out += line + "\n";
  }
  return out;
}

// The motion in a world turned by `degrees` about `axis` ('X', 'Y' or 'Z').
inline std::string TurnedBvh(const std::string& text, char axis, const std::string& degrees) {
  return WorldBvh(text, std::string("1 ") + axis + "rotation", [&](int) { return degrees; });
}

// The bundled BVH clips turned into `folder`, same file names.
inline std::vector<std::string> WriteTurnedAssets(const std::string& folder, char axis,
                                                  const std::string& degrees) {
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(testing::Assets("bvh"))) {
    if (entry.path().extension() != ".bvh") continue;
    const std::string turned = TurnedBvh(testing::Bytes(entry.path().string()), axis, degrees);
    EXPECT_TRUE(
        importers::WriteFileAtomic(folder + "/" + entry.path().filename().string(), turned).ok());
    names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

inline std::unique_ptr<runtime::Database> BakeAndOpen(const std::vector<std::string>& inputs,
                                                      const std::string& path,
                                                      const BakeOptions& options = {},
                                                      BakeStats* stats = nullptr) {
  BakeStats local;
  const runtime::Status s = Bake(inputs, path, options, stats != nullptr ? stats : &local);
  EXPECT_TRUE(s.ok()) << s.message();
  std::unique_ptr<runtime::Database> db;
  EXPECT_TRUE(runtime::Database::Open(path, {}, &db).ok());
  return db;
}

}  // namespace mocapdb::baker
