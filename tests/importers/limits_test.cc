// docs/limits.md: the importers' input limits, each at the limit and one past it. (The BVH
// parser's joint, frame and name limits are in bvh_errors_test.cc.)
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "gltf_test_util.h"
#include "mocapdb/importers/bvh.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/gltf.h"
#include "mocapdb/importers/labels.h"

namespace mocapdb::importers {
namespace {

using testing::GltfBuilder;

std::string Temp(const std::string& name) { return ::testing::TempDir() + "/" + name; }

// A file of `size` bytes that takes no disk space (a hole), to test size limits cheaply.
void SparseFile(const std::string& path, uint64_t size) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::ftruncate(fd, off_t(size)), 0);
  ::close(fd);
}

TEST(FileLimits, ReadFileAtAndPastItsLimit) {
  const std::string path = Temp("limit.bin");
  ASSERT_TRUE(WriteFileAtomic(path, std::string(1000, 'x')).ok());
  std::string bytes;
  EXPECT_TRUE(ReadFile(path, 1000, &bytes).ok());
  EXPECT_EQ(bytes.size(), 1000u);
  const runtime::Status s = ReadFile(path, 999, &bytes);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("more than the limit of 999"), std::string::npos) << s.message();
}

// Each importer's file limit is wired to ReadFile: one byte past it fails before reading.
TEST(FileLimits, ImportersRefuseFilesOneBytePastTheirLimits) {
  const std::string bvh = Temp("huge.bvh"), gltf = Temp("huge.gltf"), csv = Temp("huge.csv");
  SparseFile(bvh, BvhLimits::kMaxFileBytes + 1);
  SparseFile(gltf, GltfLimits::kMaxFileBytes + 1);
  SparseFile(csv, LabelLimits::kMaxFileBytes + 1);
  runtime::Clip clip;
  const runtime::Status b = ReadBvhFile(bvh, &clip);
  EXPECT_NE(b.message().find("more than the limit"), std::string::npos) << b.message();
  std::vector<runtime::Clip> clips;
  const runtime::Status g = ReadGltfFile(gltf, {}, &clips);
  EXPECT_NE(g.message().find("more than the limit"), std::string::npos) << g.message();
  LabelTable table;
  const runtime::Status l = table.Load(csv);
  EXPECT_NE(l.message().find("more than the limit"), std::string::npos) << l.message();
  for (const std::string& p : {bvh, gltf, csv}) ::unlink(p.c_str());
}

// A chain of `joints` nodes, the last one animated: it and its ancestors are the joints.
std::string Chain(int joints) {
  GltfBuilder b;
  for (int i = 0; i < joints; ++i) {
    b.AddNode("n" + std::to_string(i));
    if (i > 0) b.j["nodes"][i - 1]["children"] = {i};
  }
  b.AddAnimation("a", {{joints - 1, "translation", {0.0f, 1.0f}, {0, 0, 0, 1, 1, 1}}});
  return b.Gltf();
}

TEST(GltfLimits, JointsAtAndPastTheLimit) {
  std::vector<runtime::Clip> clips;
  ASSERT_TRUE(ReadGltf(Chain(GltfLimits::kMaxJoints), "at.gltf", {}, &clips).ok());
  EXPECT_EQ(clips.at(0).skeleton.joint_count(), GltfLimits::kMaxJoints);
  const runtime::Status s = ReadGltf(Chain(GltfLimits::kMaxJoints + 1), "past.gltf", {}, &clips);
  EXPECT_NE(s.message().find("more than 4096 joints"), std::string::npos) << s.message();
}

// Three uneven keys over `seconds`, resampled at 1 fps: seconds + 1 frames, on `nodes` joints.
std::string LongAnimation(float seconds, int nodes) {
  GltfBuilder b;
  std::vector<GltfBuilder::Channel> channels;
  for (int n = 0; n < nodes; ++n) {
    b.AddNode("n" + std::to_string(n));
    channels.push_back({n, "translation", {0.0f, 1.0f, seconds}, {0, 0, 0, 1, 1, 1, 2, 2, 2}});
  }
  b.AddAnimation("long", channels);
  return b.Gltf();
}

TEST(GltfLimits, FramesAtAndPastTheLimit) {
  GltfImportOptions one_fps;
  one_fps.resample_fps = 1;
  std::vector<runtime::Clip> clips;
  const float at = float(GltfLimits::kMaxFrames - 1);  // exact in float32
  ASSERT_TRUE(ReadGltf(LongAnimation(at, 1), "at.gltf", one_fps, &clips).ok());
  EXPECT_EQ(clips.at(0).frame_count, GltfLimits::kMaxFrames);
  clips.clear();
  const runtime::Status s = ReadGltf(LongAnimation(at + 1, 1), "past.gltf", one_fps, &clips);
  EXPECT_NE(s.message().find("over the limit of 10000000"), std::string::npos) << s.message();
}

TEST(GltfLimits, ValuesAtAndPastTheLimit) {
  GltfImportOptions one_fps;
  one_fps.resample_fps = 1;
  constexpr int kNodes = 9;  // 27 translation channels
  const uint64_t frames_at = GltfLimits::kMaxValues / (3 * kNodes);
  std::vector<runtime::Clip> clips;
  ASSERT_TRUE(
      ReadGltf(LongAnimation(float(frames_at - 1), kNodes), "at.gltf", one_fps, &clips).ok());
  EXPECT_EQ(clips.at(0).values.size(), frames_at * 3 * kNodes);
  clips.clear();
  const runtime::Status s =
      ReadGltf(LongAnimation(float(frames_at), kNodes), "past.gltf", one_fps, &clips);
  EXPECT_NE(s.message().find("values"), std::string::npos) << s.message();
}

// A tiny file claiming many elements fails on the buffer's size, before any memory is taken.
TEST(GltfLimits, AccessorCountsAreCheckedAgainstTheirBuffers) {
  GltfBuilder b;
  b.AddNode("n");
  b.AddAnimation("a", {{0, "translation", {0.0f, 1.0f}, {0, 0, 0, 1, 1, 1}}});
  nlohmann::json j = nlohmann::json::parse(b.Gltf());
  j["accessors"][1]["count"] = 3 * GltfLimits::kMaxFrames;  // 360 MB of VEC3 claimed in 24 bytes
  std::vector<runtime::Clip> clips;
  const runtime::Status s = ReadGltf(j.dump(), "claim.gltf", {}, &clips);
  EXPECT_FALSE(s.ok());
}

}  // namespace
}  // namespace mocapdb::importers
