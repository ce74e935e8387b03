// Every Bandai BVH re-exports byte for byte and re-imports to bit-identical floats.

#include <gtest/gtest.h>

#include <cstring>

#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/import.h"
#include "test_data.h"

namespace mocapdb::importers {
namespace {

void CheckFolder(const std::string& folder, size_t expected_files) {
  std::vector<std::string> files;
  ASSERT_TRUE(FindMotionFiles(folder, &files).ok());
  ASSERT_EQ(files.size(), expected_files);
  size_t bytes = 0, verbatim = 0, exceptions = 0;
  for (const std::string& file : files) {
    std::string original;
    ASSERT_TRUE(ReadFile(file, BvhLimits::kMaxFileBytes, &original).ok());
    Clip clip;
    BvhFormat format;
    const Status s = ReadBvh(original, file, &clip, &format);
    ASSERT_TRUE(s.ok()) << s.message();
    verbatim += format.motion_verbatim;
    exceptions += format.exceptions.size();
    std::string written;
    ASSERT_TRUE(WriteBvh(clip, format, &written).ok()) << file;
    ASSERT_EQ(written.size(), original.size()) << file;
    ASSERT_TRUE(written == original) << file << " differs after re-export";
    Clip again;
    ASSERT_TRUE(ReadBvh(written, file, &again).ok());
    ASSERT_EQ(again.values.size(), clip.values.size());
    ASSERT_TRUE(runtime::SameBits(again.values, clip.values)) << file;
    bytes += original.size();
  }
  // These files follow one printf format throughout: no verbatim fallback, no exception token.
  EXPECT_EQ(verbatim, 0u);
  EXPECT_EQ(exceptions, 0u);
  ::testing::Test::RecordProperty("bytes", std::to_string(bytes));
}

TEST(BvhSharedData, Bandai1ReExportsByteExact) {
  MOCAPDB_REQUIRE_SHARED_DATA("bandai1");
  CheckFolder(testing::SharedData("bandai1"), 174);
}

TEST(BvhSharedData, Bandai2NormalReExportsByteExact) {
  MOCAPDB_REQUIRE_SHARED_DATA("bandai2-normal");
  CheckFolder(testing::SharedData("bandai2-normal"), 465);
}

TEST(BvhSharedData, BandaiSkeletonAsDocumented) {
  MOCAPDB_REQUIRE_SHARED_DATA("bandai1");
  std::vector<std::string> files;
  ASSERT_TRUE(FindMotionFiles(testing::SharedData("bandai1"), &files).ok());
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(ReadBvhFile(files.front(), &clip, &format).ok());
  EXPECT_EQ(clip.skeleton.joint_count_excluding_end_sites(), 22);
  EXPECT_EQ(clip.channel_count(), 22 * 6);
  EXPECT_NEAR(clip.fps(), 30.0, 1e-3);
  EXPECT_EQ(format.number, (BvhNumberFormat{BvhNumberFormat::Kind::kGeneral, 6}));
  EXPECT_EQ(format.line_suffix, " ");
}

}  // namespace
}  // namespace mocapdb::importers
