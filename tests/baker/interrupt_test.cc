// Interrupted bakes: `mocapdb bake` killed (SIGKILL) at random moments while it writes over an
// existing database leaves that database intact (it still verifies), and the next bake leaves no
// temporary file behind. A failed extract leaves its folder as it was.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <random>
#include <thread>
#include <vector>

#include "mocapdb/importers/file_io.h"
#include "mocapdb/runtime/database.h"
#include "test_data.h"

namespace mocapdb::baker {
namespace {

namespace fs = std::filesystem;

// Starts `mocapdb args...` (its output to /dev/null) and returns its pid.
pid_t StartCli(std::vector<std::string> args) {
  args.insert(args.begin(), MOCAPDB_CLI);
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::execv(MOCAPDB_CLI, argv.data());
    ::_exit(127);
  }
  return pid;
}

// Starts `mocapdb bake out input --threads 1` and returns its pid.
pid_t StartBake(const std::string& out, const std::string& input) {
  return StartCli({"bake", out, input, "--threads", "1"});
}

int Wait(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return status;
}

std::vector<std::string> Temporaries(const std::string& dir) {
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().filename().string().find(".tmp-") != std::string::npos) {
      found.push_back(e.path().string());
    }
  }
  return found;
}

bool Verifies(const std::string& path, std::string* why) {
  std::unique_ptr<runtime::Database> db;
  runtime::Status s = runtime::Database::Open(path, {0}, &db);
  if (s.ok()) s = db->VerifySections();
  *why = s.message();
  return s.ok();
}

TEST(InterruptedBake, KilledAtRandomMomentsTheOldDatabaseSurvives) {
  const std::string dir = ::testing::TempDir() + "/interrupted_bake";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string out = dir + "/assets.mocapdb";
  // The existing database, and how long a bake takes.
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(Wait(StartBake(out, testing::Assets(""))), 0);
  const double bake_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::string why;
  ASSERT_TRUE(Verifies(out, &why)) << why;

  std::mt19937 random(20261213);
  // Anywhere in the bake, but most often near its end, where it writes.
  std::uniform_real_distribution<double> moment(0.0, 1.1 * bake_ms),
      late(0.6 * bake_ms, 1.1 * bake_ms);
  int killed = 0, left_temporary = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const pid_t pid = StartBake(out, testing::Assets(""));
    const double at = trial % 4 == 0 ? moment(random) : late(random);
    std::this_thread::sleep_for(std::chrono::microseconds(int64_t(1000 * at)));
    killed += ::kill(pid, SIGKILL) == 0;
    const int status = Wait(pid);
    ASSERT_TRUE(WIFSIGNALED(status) || (WIFEXITED(status) && WEXITSTATUS(status) == 0)) << status;
    left_temporary += !Temporaries(dir).empty();
    ASSERT_TRUE(Verifies(out, &why)) << "after a kill at trial " << trial << ": " << why;
  }
  std::printf("interrupted bake: %d kills over a %.0f ms bake, %d left a temporary file\n", killed,
              bake_ms, left_temporary);

  // A writer that died mid-write, whatever the timing above hit: its file is garbage to remove.
  const pid_t dead = StartBake(dir + "/other.mocapdb", "/nonexistent");
  Wait(dead);  // exited: its pid no longer runs
  const std::string stale = out + ".tmp-" + std::to_string(dead);
  ASSERT_TRUE(importers::WriteFileAtomic(stale, "half a database").ok());
  ASSERT_TRUE(fs::exists(stale));
  // A live writer's file is not touched (this process stands in for it).
  const std::string live = out + ".tmp-" + std::to_string(::getpid());
  ASSERT_TRUE(importers::WriteFileAtomic(live, "being written").ok());

  ASSERT_EQ(Wait(StartBake(out, testing::Assets(""))), 0);
  ASSERT_TRUE(Verifies(out, &why)) << why;
  const std::vector<std::string> left = Temporaries(dir);
  ASSERT_EQ(left.size(), 1u) << (left.empty() ? "" : left[0]);
  EXPECT_EQ(left[0], live);
  fs::remove(live);
}

std::string Contents(const std::string& path) {
  std::string bytes;
  EXPECT_TRUE(importers::ReadFile(path, 1 << 20, &bytes).ok()) << path;
  return bytes;
}

TEST(FileSetWriter, CommitsEveryFileOrLeavesTheFolderAsItWas) {
  const std::string dir = ::testing::TempDir() + "/file_set";
  fs::remove_all(dir);
  fs::create_directories(dir);
  ASSERT_TRUE(importers::WriteFileAtomic(dir + "/a.txt", "old").ok());
  {
    importers::FileSetWriter files;
    ASSERT_TRUE(files.Add(dir + "/a.txt", "new").ok());
    ASSERT_TRUE(files.Add(dir + "/b.txt", "b").ok());
    EXPECT_EQ(Contents(dir + "/a.txt"), "old");  // nothing in place before the commit
    EXPECT_FALSE(importers::FileSetWriter().Add(dir + "/no/such/folder/c.txt", "c").ok());
  }  // no commit: an error midway
  EXPECT_EQ(Contents(dir + "/a.txt"), "old");
  EXPECT_FALSE(fs::exists(dir + "/b.txt"));
  EXPECT_TRUE(Temporaries(dir).empty());
  importers::FileSetWriter files;
  ASSERT_TRUE(files.Add(dir + "/a.txt", "new").ok());
  ASSERT_TRUE(files.Add(dir + "/b.txt", "b").ok());
  ASSERT_TRUE(files.Commit().ok());
  EXPECT_EQ(Contents(dir + "/a.txt"), "new");
  EXPECT_EQ(Contents(dir + "/b.txt"), "b");
  EXPECT_TRUE(Temporaries(dir).empty());
}

// A clip found damaged midway (its data, whose hash is checked when it is read): extract fails
// and writes none of the files, not even those of the clips before it.
TEST(FailedExtract, LeavesTheFolderAsItWas) {
  const std::string dir = ::testing::TempDir() + "/failed_extract";
  fs::remove_all(dir);
  fs::create_directories(dir + "/out");
  const std::string db = dir + "/assets.mocapdb";
  ASSERT_EQ(Wait(StartBake(db, testing::Assets("bvh"))), 0);
  std::string bytes = Contents(db);
  ASSERT_GT(bytes.size(), 100u);
  bytes[bytes.size() - 10] ^= 0x55;  // the last section is the clips' data: the last clip's
  ASSERT_TRUE(importers::WriteFileAtomic(db, bytes).ok());
  ASSERT_TRUE(importers::WriteFileAtomic(dir + "/out/jump_001.bvh", "kept").ok());
  const int status = Wait(StartCli({"extract", db, "--out", dir + "/out"}));
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(dir + "/out")) left.push_back(e.path().string());
  ASSERT_EQ(left.size(), 1u) << left.back();
  EXPECT_EQ(Contents(dir + "/out/jump_001.bvh"), "kept");
}

}  // namespace
}  // namespace mocapdb::baker
