// What the file layer promises when writing fails: the old file stays as it was and no temporary
// file is left behind (a disk that fills up midway is simulated with RLIMIT_FSIZE), and reads
// refuse what they cannot take.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "mocapdb/importers/file_io.h"

namespace mocapdb::importers {
namespace {

namespace fs = std::filesystem;

std::string Read(const std::string& path) {
  std::string bytes;
  EXPECT_TRUE(ReadFile(path, 1 << 20, &bytes).ok()) << path;
  return bytes;
}

// Every name in `dir` with ".tmp-" in it.
std::vector<std::string> Temporaries(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().filename().string().find(".tmp-") != std::string::npos) {
      out.push_back(e.path().filename().string());
    }
  }
  return out;
}

std::string FreshDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Writes fail once a file would grow past `bytes` (as on a full disk: write returns an error;
// SIGXFSZ, which would kill the process, is ignored) while this lives.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    old_handler_ = ::signal(SIGXFSZ, SIG_IGN);
    ::getrlimit(RLIMIT_FSIZE, &old_);
    rlimit lower = old_;
    lower.rlim_cur = bytes;
    ok_ = ::setrlimit(RLIMIT_FSIZE, &lower) == 0;
  }
  ~FileSizeLimit() {
    ::setrlimit(RLIMIT_FSIZE, &old_);
    ::signal(SIGXFSZ, old_handler_);
  }
  bool ok() const { return ok_; }

 private:
  rlimit old_{};
  sighandler_t old_handler_;
  bool ok_ = false;
};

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
  // In pieces (empty ones too), in order, as one file.
  const std::string_view pieces[] = {"a database ", "", "in ", "pieces"};
  ASSERT_TRUE(WriteFileAtomic(path, pieces).ok());
  ASSERT_TRUE(ReadFile(path, 1 << 20, &back).ok());
  EXPECT_EQ(back, "a database in pieces");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 1);
}

TEST(FileIo, AFailedWriteKeepsTheOldFileAndLeavesNoTemporary) {
  const std::string dir = FreshDir("file_io_full_disk");
  const std::string path = dir + "/db.mocapdb";
  ASSERT_TRUE(WriteFileAtomic(path, "the old database").ok());
  const std::string big(64 * 1024, 'x');
  runtime::Status s = runtime::Status::Ok();
  {
    FileSizeLimit limit(4096);
    ASSERT_TRUE(limit.ok());
    s = WriteFileAtomic(path, big);
  }
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find(path + ".tmp-"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("write failed"), std::string::npos) << s.message();
  EXPECT_EQ(Read(path), "the old database");
  EXPECT_TRUE(Temporaries(dir).empty());
  // With room again, the same write goes through.
  ASSERT_TRUE(WriteFileAtomic(path, big).ok());
  EXPECT_EQ(Read(path), big);
  EXPECT_TRUE(Temporaries(dir).empty());
}

TEST(FileIo, AFileSetThatFailsMidwayChangesNothing) {
  const std::string dir = FreshDir("file_io_file_set");
  ASSERT_TRUE(WriteFileAtomic(dir + "/a.bvh", "old a").ok());
  ASSERT_TRUE(WriteFileAtomic(dir + "/b.bvh", "old b").ok());
  {
    FileSetWriter set;
    ASSERT_TRUE(set.Add(dir + "/a.bvh", "new a").ok());
    EXPECT_EQ(Temporaries(dir).size(), 1u);  // written and flushed, not yet in place
    runtime::Status s = runtime::Status::Ok();
    {
      FileSizeLimit limit(4096);
      ASSERT_TRUE(limit.ok());
      s = set.Add(dir + "/b.bvh", std::string(64 * 1024, 'b'));
    }
    EXPECT_FALSE(s.ok());
    EXPECT_EQ(set.size(), 1u);
  }  // destroyed without Commit
  EXPECT_EQ(Read(dir + "/a.bvh"), "old a");
  EXPECT_EQ(Read(dir + "/b.bvh"), "old b");
  EXPECT_TRUE(Temporaries(dir).empty());

  FileSetWriter set;
  ASSERT_TRUE(set.Add(dir + "/a.bvh", "new a").ok());
  ASSERT_TRUE(set.Add(dir + "/b.bvh", "new b").ok());
  EXPECT_EQ(Read(dir + "/a.bvh"), "old a");  // nothing in place before Commit
  ASSERT_TRUE(set.Commit().ok());
  EXPECT_EQ(Read(dir + "/a.bvh"), "new a");
  EXPECT_EQ(Read(dir + "/b.bvh"), "new b");
  EXPECT_TRUE(Temporaries(dir).empty());
}

TEST(FileIo, WritesFollowSymbolicLinksAndRefuseWhatIsNoFile) {
  const std::string dir = FreshDir("file_io_targets");
  // A link is followed: the file it names is replaced, the link stays a link to it.
  ASSERT_TRUE(WriteFileAtomic(dir + "/real.mocapdb", "old").ok());
  fs::create_symlink("real.mocapdb", dir + "/link.mocapdb");
  ASSERT_TRUE(WriteFileAtomic(dir + "/link.mocapdb", "new").ok());
  EXPECT_TRUE(fs::is_symlink(dir + "/link.mocapdb"));
  EXPECT_EQ(Read(dir + "/real.mocapdb"), "new");
  // A FIFO, a folder and a link to nothing are refused and stay as they are (a rename over a
  // device or a FIFO would replace the node itself).
  const std::string fifo = dir + "/fifo.bvh";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  fs::create_directory(dir + "/folder.bvh");
  fs::create_symlink("missing.mocapdb", dir + "/dangling.mocapdb");
  for (const char* name : {"/fifo.bvh", "/folder.bvh"}) {
    const runtime::Status s = WriteFileAtomic(dir + name, "x");
    ASSERT_FALSE(s.ok()) << name;
    EXPECT_EQ(s.message(),
              dir + name + ": not a regular file (a write would replace it: give a file)");
  }
  const runtime::Status dangling = WriteFileAtomic(dir + "/dangling.mocapdb", "x");
  ASSERT_FALSE(dangling.ok());
  EXPECT_NE(dangling.message().find("a symbolic link to no file that can be replaced"),
            std::string::npos)
      << dangling.message();
  FileSetWriter set;
  EXPECT_FALSE(set.Add(fifo, "x").ok());
  EXPECT_EQ(set.size(), 0u);
  // A file set (extract's) replaces a link by the file: the file the link named stays as it was.
  fs::create_symlink("real.mocapdb", dir + "/set_link.bvh");
  ASSERT_TRUE(set.Add(dir + "/set_link.bvh", "extracted").ok());
  ASSERT_TRUE(set.Commit().ok());
  EXPECT_FALSE(fs::is_symlink(dir + "/set_link.bvh"));
  EXPECT_EQ(Read(dir + "/set_link.bvh"), "extracted");
  EXPECT_EQ(Read(dir + "/real.mocapdb"), "new");
  EXPECT_TRUE(fs::is_fifo(fifo));
  EXPECT_TRUE(fs::is_directory(dir + "/folder.bvh"));
  EXPECT_FALSE(fs::exists(dir + "/missing.mocapdb"));
  EXPECT_TRUE(Temporaries(dir).empty());
}

TEST(FileIo, StaleTemporariesOfDeadWritersAreRemovedLiveOnesKept) {
  const std::string dir = FreshDir("file_io_stale");
  const std::string path = dir + "/db.mocapdb";
  // A pid that no longer runs: a child that has exited and been reaped.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) ::_exit(0);
  ASSERT_EQ(::waitpid(child, nullptr, 0), child);
  const std::string dead = path + ".tmp-" + std::to_string(child);
  const std::string live = path + ".tmp-1";      // init runs as long as the machine does
  const std::string other = path + ".tmp-12ab";  // not a writer's name: left alone
  for (const std::string& p : {dead, live, other}) ASSERT_TRUE(WriteFileAtomic(p, "x").ok());
  ASSERT_TRUE(WriteFileAtomic(path, "new").ok());  // cleans up before it writes
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(other));
  EXPECT_EQ(Read(path), "new");
}

TEST(FileIo, ReadsRefuseFoldersMissingFilesAndFilesOverTheLimit) {
  const std::string dir = FreshDir("file_io_read");
  std::string bytes;
  runtime::Status s = ReadFile(dir, 100, &bytes);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), dir + ": not a regular file");
  s = ReadFile(dir + "/missing.bvh", 100, &bytes);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find(dir + "/missing.bvh: cannot open: "), std::string::npos);
  ASSERT_TRUE(WriteFileAtomic(dir + "/ten.bvh", "0123456789").ok());
  s = ReadFile(dir + "/ten.bvh", 9, &bytes);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), dir + "/ten.bvh: file is 10 bytes, more than the limit of 9");
  ASSERT_TRUE(ReadFile(dir + "/ten.bvh", 10, &bytes).ok());
  EXPECT_EQ(bytes, "0123456789");
  // A FIFO under a motion file's name, with no writer: refused at once (a blocking open waited
  // for a writer forever).
  const std::string fifo = dir + "/fifo.bvh";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  s = ReadFile(fifo, 100, &bytes);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), fifo + ": not a regular file");
}

}  // namespace
}  // namespace mocapdb::importers
