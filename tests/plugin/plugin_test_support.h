// What the plugin's test files share: a temporary folder, the bundled assets baked once and a
// fixture with their database open.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "mocapdb/baker/bake.h"
#include "mocapdb/mocapdb.h"
#include "test_data.h"

namespace mocapdb::plugin_testing {

inline std::string Temp(const std::string& name) { return ::testing::TempDir() + "/" + name; }

// The bundled assets baked once for all tests of the executable.
inline const std::string& AssetsDb() {
  static const std::string path = [] {
    const std::string p = Temp("plugin_assets.mocapdb");
    mocapdb::baker::BakeStats stats;
    EXPECT_TRUE(mocapdb::baker::Bake({mocapdb::testing::Assets("")}, p, {}, &stats).ok());
    return p;
  }();
  return path;
}

// A test with the assets' database open and one of its clips (kick_002) at hand.
class Plugin : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { path_ = AssetsDb(); }
  void SetUp() override {
    ASSERT_EQ(mocapdb_open(path_.c_str(), nullptr, &db_), MOCAPDB_OK) << mocapdb_last_error();
    ASSERT_EQ(mocapdb_find_clip(db_, "kick_002", &clip_), MOCAPDB_OK);
    ASSERT_EQ(mocapdb_get_clip_info(db_, clip_, &info_), MOCAPDB_OK);
    ASSERT_EQ(mocapdb_joint_count(db_, info_.skeleton, &joints_), MOCAPDB_OK);
  }
  void TearDown() override {
    if (db_ != nullptr) {
      EXPECT_EQ(mocapdb_close(db_), MOCAPDB_OK);
    }
  }
  std::vector<mocapdb_transform> Pose(double t) {
    std::vector<mocapdb_transform> pose(joints_);
    EXPECT_EQ(mocapdb_sample_clip(db_, clip_, t, pose.data(), joints_), MOCAPDB_OK)
        << mocapdb_last_error();
    return pose;
  }
  // The clip's first 1.5 s pushed into `m` at 60 Hz (91 poses), as a game's ticks would.
  static constexpr double kTick = 1.0 / 60;
  void PushPoses(mocapdb_matcher* m) {
    for (int i = 0; i <= 90; ++i) {
      const auto pose = Pose(i * kTick);
      ASSERT_EQ(mocapdb_matcher_push_pose(m, pose.data(), joints_, i ? kTick : 0), MOCAPDB_OK)
          << mocapdb_last_error();
    }
  }
  static mocapdb_matcher_options DefaultMatcherOptions() {
    mocapdb_matcher_options o;
    mocapdb_default_matcher_options(&o);
    return o;
  }
  // A matcher made with `o` on the clip's skeleton and fed PushPoses.
  void FedMatcher(mocapdb_matcher_options o, mocapdb_matcher** m) {
    o.skeleton = info_.skeleton;
    ASSERT_EQ(mocapdb_matcher_create(db_, &o, m), MOCAPDB_OK) << mocapdb_last_error();
    PushPoses(*m);
  }
  static inline std::string path_;
  mocapdb_database* db_ = nullptr;
  uint32_t clip_ = 0, joints_ = 0;
  mocapdb_clip_info info_{};
};

}  // namespace mocapdb::plugin_testing
