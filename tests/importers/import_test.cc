#include <gtest/gtest.h>

#include <filesystem>

#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/import.h"
#include "mocapdb/importers/labels.h"
#include "test_data.h"

namespace mocapdb::importers {
namespace {

TEST(Import, BundledAssetsImportWithLabels) {
  std::vector<std::string> files;
  ASSERT_TRUE(FindMotionFiles(testing::Assets(""), &files).ok());
  ASSERT_EQ(files.size(), 24u);
  EXPECT_TRUE(std::is_sorted(files.begin(), files.end()));
  LabelTable labels;
  ASSERT_TRUE(labels.Load(testing::Assets("labels.csv")).ok());
  EXPECT_EQ(labels.size(), 24u);
  int bvh = 0, gltf = 0;
  for (const std::string& file : files) {
    std::vector<ImportedClip> clips;
    const Status s = ImportFile(file, {}, &clips);
    ASSERT_TRUE(s.ok()) << s.message();
    ASSERT_EQ(clips.size(), 1u);
    bvh += clips[0].format == SourceFormat::kBvh;
    gltf += clips[0].format == SourceFormat::kGltf;
    const auto* l = labels.Find(file);
    ASSERT_NE(l, nullptr) << file;
    EXPECT_EQ(l->at(0).key, "content");
    // The content label is the motion named in the file name.
    EXPECT_EQ(std::filesystem::path(file).stem().string().rfind(l->at(0).value + "_", 0), 0u);
    if (clips[0].format == SourceFormat::kBvh) {
      // The generator prints numbers in one format per file: no verbatim fallback.
      EXPECT_FALSE(clips[0].bvh.motion_verbatim) << file;
    }
  }
  EXPECT_EQ(bvh, 18);
  EXPECT_EQ(gltf, 6);
}

TEST(Import, UnknownExtensionAndMissingPath) {
  std::vector<ImportedClip> clips;
  const Status s = ImportFile("motion.fbx", {}, &clips);
  EXPECT_NE(s.message().find("unknown file type '.fbx'"), std::string::npos);
  std::vector<std::string> files;
  EXPECT_FALSE(FindMotionFiles("/nonexistent/folder", &files).ok());
  EXPECT_TRUE(IsMotionFile("A.BVH"));
  EXPECT_TRUE(IsMotionFile("a.glb"));
  EXPECT_FALSE(IsMotionFile("a.csv"));
}

class LabelCsv : public ::testing::Test {
 protected:
  std::string Write(const std::string& text) {
    const std::string path = dir_ + "/labels.csv";
    EXPECT_TRUE(WriteFileAtomic(path, text).ok());
    return path;
  }
  void SetUp() override {
    dir_ = ::testing::TempDir() + "/labels_test";
    std::filesystem::create_directories(dir_);
  }
  std::string dir_;
};

TEST_F(LabelCsv, QuotedFieldsAndRelativePaths) {
  LabelTable t;
  ASSERT_TRUE(t.Load(Write("content,file,note\r\nwalk,a/b.bvh,\"says \"\"hi\"\", twice\"\n\n"
                           "run,c.bvh,plain\n"))
                  .ok());
  ASSERT_EQ(t.size(), 2u);
  const auto* l = t.Find(dir_ + "/a/../a/b.bvh");
  ASSERT_NE(l, nullptr);
  ASSERT_EQ(l->size(), 2u);
  EXPECT_EQ((*l)[0].value, "walk");
  EXPECT_EQ((*l)[1].key, "note");
  EXPECT_EQ((*l)[1].value, "says \"hi\", twice");
  EXPECT_EQ(t.Find(dir_ + "/missing.bvh"), nullptr);
}

TEST_F(LabelCsv, ErrorsNameTheLine) {
  LabelTable t;
  Status s = t.Load(Write("file,content\na.bvh,walk\nb.bvh\n"));
  EXPECT_NE(s.message().find("labels.csv:3: 1 fields, the header has 2"), std::string::npos)
      << s.message();
  s = t.Load(Write("name,content\n"));
  EXPECT_NE(s.message().find("no 'file' column"), std::string::npos);
  s = t.Load(Write("file,content\n\"a.bvh,walk\n"));
  EXPECT_NE(s.message().find("labels.csv:2: unterminated quoted field"), std::string::npos);
}

TEST(FileIo, AtomicWriteReplacesAndLeavesNoTemporary) {
  const std::string dir = ::testing::TempDir() + "/atomic_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/f.txt";
  ASSERT_TRUE(WriteFileAtomic(path, "old").ok());
  ASSERT_TRUE(WriteFileAtomic(path, "new contents").ok());
  std::string back;
  ASSERT_TRUE(ReadFile(path, 1 << 20, &back).ok());
  EXPECT_EQ(back, "new contents");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 1);
  EXPECT_FALSE(ReadFile(path, 3, &back).ok());  // over the size limit
  EXPECT_FALSE(WriteFileAtomic(dir + "/no/such/dir/f.txt", "x").ok());
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 1);
}

}  // namespace
}  // namespace mocapdb::importers
