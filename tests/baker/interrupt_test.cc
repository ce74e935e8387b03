// Interrupted bakes: `mocapdb bake` killed (SIGKILL) at random moments while it writes over an
// existing database leaves that database intact (it still verifies), and the next bake leaves no
// temporary file behind.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <random>
#include <thread>

#include "mocapdb/importers/file_io.h"
#include "mocapdb/runtime/database.h"
#include "test_data.h"

namespace mocapdb::baker {
namespace {

namespace fs = std::filesystem;

// Starts `mocapdb bake out inputs...` and returns its pid.
pid_t StartBake(const std::string& out, const std::string& input) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::execl(MOCAPDB_CLI, MOCAPDB_CLI, "bake", out.c_str(), input.c_str(), "--threads", "1",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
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

}  // namespace
}  // namespace mocapdb::baker
