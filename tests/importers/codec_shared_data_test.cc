// The codec is lossless on every real file: each decoded float32 is bit-identical to the import.

#include <gtest/gtest.h>

#include <cstring>

#include "mocapdb/importers/import.h"
#include "mocapdb/runtime/clip_codec.h"
#include "test_data.h"

namespace mocapdb::importers {
namespace {

void RoundTripFolder(const std::string& folder, size_t min_clips) {
  std::vector<std::string> files;
  ASSERT_TRUE(FindMotionFiles(folder, &files).ok());
  size_t clips = 0;
  for (const std::string& file : files) {
    std::vector<ImportedClip> imported;
    ASSERT_TRUE(ImportFile(file, {}, &imported).ok()) << file;
    for (const ImportedClip& c : imported) {
      for (runtime::CodecMode mode : {runtime::CodecMode::kBest, runtime::CodecMode::kPaper}) {
        runtime::CodecOptions options;
        options.mode = mode;
        std::vector<uint8_t> blob;
        ASSERT_TRUE(runtime::EncodeClip(c.clip, options, &blob).ok()) << file;
        std::vector<float> back;
        const Status s = runtime::DecodeClipValues(blob, &back);
        ASSERT_TRUE(s.ok()) << file << ": " << s.message();
        ASSERT_EQ(back.size(), c.clip.values.size()) << file;
        ASSERT_TRUE(runtime::SameBits(back, c.clip.values))
            << file << " is not bit-exact in mode " << int(mode);
      }
      ++clips;
    }
  }
  EXPECT_GE(clips, min_clips);
}

TEST(CodecSharedData, Bandai1BitExact) {
  MOCAPDB_REQUIRE_SHARED_DATA("bandai1");
  RoundTripFolder(testing::SharedData("bandai1"), 174);
}

TEST(CodecSharedData, Bandai2NormalBitExact) {
  MOCAPDB_REQUIRE_SHARED_DATA("bandai2-normal");
  RoundTripFolder(testing::SharedData("bandai2-normal"), 465);
}

TEST(CodecSharedData, GltfSamplesBitExact) {
  MOCAPDB_REQUIRE_SHARED_DATA("gltf");
  RoundTripFolder(testing::SharedData("gltf"), 5);
}

TEST(CodecAssets, BundledAssetsBitExact) { RoundTripFolder(testing::Assets(""), 24); }

}  // namespace
}  // namespace mocapdb::importers
