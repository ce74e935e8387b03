// A database's file as the runtime reads it (OpenFileSource: pread on POSIX, ReadFile at an
// offset on Windows): exact ranges from many threads at once, UTF-8 names, and errors that name
// the file. Runs wherever the runtime is tested (x86-64 and ARM Linux, Windows).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "mocapdb/runtime/database_source.h"

namespace mocapdb::runtime {
namespace {

namespace fs = std::filesystem;

// A test's own folder (gtest's temporary folder is shared by the suites).
fs::path Folder(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("mocapdb_file_source_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<uint8_t> Pattern(size_t size) {
  std::vector<uint8_t> bytes(size);
  std::mt19937 rng(7);
  for (uint8_t& b : bytes) b = static_cast<uint8_t>(rng());
  return bytes;
}

void Write(const fs::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

// The runtime takes UTF-8 paths, as the rest of the project does.
std::string Utf8(const fs::path& path) {
  const std::u8string u8 = path.u8string();
  return std::string(u8.begin(), u8.end());
}

TEST(FileSource, ReadsExactRangesFromManyThreadsAtOnce) {
  const fs::path path = Folder("ranges") / "db.bin";
  const std::vector<uint8_t> bytes = Pattern(300000);
  Write(path, bytes);
  std::unique_ptr<DatabaseSource> source;
  ASSERT_TRUE(OpenFileSource(Utf8(path), &source).ok());
  EXPECT_EQ(source->size(), bytes.size());
  EXPECT_EQ(source->name(), Utf8(path));
  EXPECT_TRUE(source->View(0, 16).empty());  // a file offers no views: the database copies
  std::vector<uint8_t> whole(bytes.size());
  ASSERT_TRUE(source->Read(0, whole.size(), whole.data()).ok());
  EXPECT_EQ(whole, bytes);
  // Reads at their own offsets: no shared file position, so threads do not disturb each other.
  std::atomic<int> wrong{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      std::mt19937 rng{static_cast<uint32_t>(t)};
      std::vector<uint8_t> got;
      for (int i = 0; i < 500; ++i) {
        const size_t offset = rng() % bytes.size();
        const size_t count = rng() % std::min<size_t>(bytes.size() - offset, 5000);
        got.assign(count, 0);
        if (!source->Read(offset, count, got.data()).ok() ||
            !std::equal(got.begin(), got.end(), bytes.begin() + std::ptrdiff_t(offset))) {
          ++wrong;
        }
      }
    });
  }
  for (std::thread& th : threads) th.join();
  EXPECT_EQ(wrong.load(), 0);
}

TEST(FileSource, OpensNamesThatAreNotAscii) {
  const fs::path path = Folder("names") / fs::path(u8"bewegung_gr\u00f6\u00dfe_\u2713.mocapdb");
  const std::vector<uint8_t> bytes = Pattern(1000);
  Write(path, bytes);
  std::unique_ptr<DatabaseSource> source;
  const Status s = OpenFileSource(Utf8(path), &source);
  ASSERT_TRUE(s.ok()) << s.message();
  std::vector<uint8_t> got(bytes.size());
  ASSERT_TRUE(source->Read(0, got.size(), got.data()).ok());
  EXPECT_EQ(got, bytes);
}

TEST(FileSource, MissingFilesAndFoldersAreErrorsThatNameThem) {
  const fs::path dir = Folder("errors");
  std::unique_ptr<DatabaseSource> source;
  const std::string missing = Utf8(dir / "missing.mocapdb");
  Status s = OpenFileSource(missing, &source);
  EXPECT_EQ(s.code(), StatusCode::kIo);
  EXPECT_EQ(s.message().rfind(missing + ": cannot open: ", 0), 0u) << s.message();
  EXPECT_GT(s.message().size(), missing.size() + 15);  // with the system's reason
  EXPECT_EQ(source, nullptr);
  s = OpenFileSource(Utf8(dir), &source);
  EXPECT_EQ(s.code(), StatusCode::kIo);
  EXPECT_EQ(s.message(), Utf8(dir) + ": not a regular file");
  EXPECT_EQ(source, nullptr);
  // Bytes that are not UTF-8 name no file.
  s = OpenFileSource(Utf8(dir) + "/\xff\xfe.mocapdb", &source);
  EXPECT_EQ(s.code(), StatusCode::kIo);
  EXPECT_EQ(source, nullptr);
}

}  // namespace
}  // namespace mocapdb::runtime
