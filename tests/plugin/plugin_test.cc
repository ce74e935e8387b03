// The C interface with its error paths (versions, errors, the allocator, clips, sampling,
// matchers; opening and the counters are database_api_test.cc's, searching search_api_test.cc's),
// against a database baked from the bundled assets. The library is linked directly (the C host test
// loads it with dlopen).

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <thread>
#include <tuple>
#include <vector>

#include "mocapdb/baker/bake.h"
#include "mocapdb/mocapdb.h"
#include "mocapdb/runtime/database.h"
#include "mocapdb/runtime/kinematics.h"
#include "plugin_test_support.h"
#include "test_data.h"

namespace {

using mocapdb::plugin_testing::AssetsDb;
using mocapdb::plugin_testing::Plugin;
using mocapdb::plugin_testing::Temp;

TEST(PluginApi, VersionTableAndMismatches) {
  const mocapdb_api* api = nullptr;
  ASSERT_EQ(mocapdb_get_api(MOCAPDB_API_VERSION, &api), MOCAPDB_OK);
  ASSERT_NE(api, nullptr);
  EXPECT_EQ(api->version, mocapdb_version());
  EXPECT_EQ(api->version >> 16, uint32_t(MOCAPDB_VERSION_MAJOR));
  EXPECT_EQ(api->open, &mocapdb_open);
  EXPECT_EQ(api->matcher_result, &mocapdb_matcher_result);
  EXPECT_EQ(api->matcher_push_points, &mocapdb_matcher_push_points);  // API 0.2's
  EXPECT_EQ(api->open_memory, &mocapdb_open_memory);                  // API 0.3's
  EXPECT_EQ(api->open_reader, &mocapdb_open_reader);
  EXPECT_EQ(api->get_stats, &mocapdb_get_stats);  // API 0.4's, at the end
  EXPECT_EQ(api->trim_cache, &mocapdb_trim_cache);
  EXPECT_EQ(api->last_search_details, &mocapdb_last_search_details);    // API 0.6's
  EXPECT_EQ(api->matcher_set_eligible, &mocapdb_matcher_set_eligible);  // API 0.7's
  EXPECT_EQ(api->sample_root_motion, &mocapdb_sample_root_motion);      // API 0.8's
  EXPECT_EQ(api->sample_clip_in_place, &mocapdb_sample_clip_in_place);
  EXPECT_EQ(api->matcher_lookup_candidates, &mocapdb_matcher_lookup_candidates);
  EXPECT_EQ(mocapdb_get_api(MOCAPDB_API_VERSION + (1 << 16), &api), MOCAPDB_ERROR_VERSION);
  EXPECT_EQ(api, nullptr);
  EXPECT_NE(std::string(mocapdb_last_error())
                .find("wants API " + std::to_string(MOCAPDB_VERSION_MAJOR + 1) + "." +
                      std::to_string(MOCAPDB_VERSION_MINOR)),
            std::string::npos)
      << mocapdb_last_error();
  EXPECT_EQ(mocapdb_get_api(MOCAPDB_API_VERSION + 1, &api), MOCAPDB_ERROR_VERSION);
  EXPECT_EQ(mocapdb_get_api(MOCAPDB_API_VERSION, nullptr), MOCAPDB_ERROR_INVALID_ARGUMENT);
  // An older minor of the same major is served: a host built for 0.1 gets the table, whose
  // first part is 0.1's.
  EXPECT_EQ(mocapdb_get_api((MOCAPDB_VERSION_MAJOR << 16) | 1, &api), MOCAPDB_OK);
  EXPECT_EQ(mocapdb_get_api(MOCAPDB_VERSION_MAJOR << 16, &api), MOCAPDB_OK);
}

TEST(PluginApi, LastErrorIsPerThread) {
  EXPECT_EQ(mocapdb_close(nullptr), MOCAPDB_ERROR_INVALID_ARGUMENT);
  const std::string here = mocapdb_last_error();
  EXPECT_NE(here.find("close"), std::string::npos);
  std::string there;
  std::thread([&] {
    mocapdb_database* db = nullptr;
    EXPECT_EQ(mocapdb_open("/nonexistent/x.mocapdb", nullptr, &db), MOCAPDB_ERROR_IO);
    there = mocapdb_last_error();
  }).join();
  EXPECT_NE(there.find("cannot open"), std::string::npos);
  EXPECT_EQ(std::string(mocapdb_last_error()), here);
}

// Called from the library's threads too (matcher workers): thread-safe, as the header asks.
std::atomic<long> g_allocs{0}, g_frees{0};
void* CountingAlloc(void*, size_t size, size_t alignment) {
  ++g_allocs;
  void* p = nullptr;
  return posix_memalign(&p, alignment < sizeof(void*) ? sizeof(void*) : alignment, size ? size : 1)
             ? nullptr
             : p;
}
void CountingFree(void*, void* p) {
  if (p != nullptr) ++g_frees;
  std::free(p);
}
void* FailingAlloc(void*, size_t, size_t) { return nullptr; }

TEST(PluginApi, AllocatorServesEverythingAndOutOfMemoryIsAnError) {
  const mocapdb_allocator counting{CountingAlloc, CountingFree, nullptr};
  ASSERT_EQ(mocapdb_set_allocator(&counting), MOCAPDB_OK) << mocapdb_last_error();
  mocapdb_database* db = nullptr;
  ASSERT_EQ(mocapdb_open(AssetsDb().c_str(), nullptr, &db), MOCAPDB_OK);
  EXPECT_GT(g_allocs.load(), 0);
  EXPECT_EQ(mocapdb_set_allocator(&counting), MOCAPDB_ERROR_STATE);  // memory is out
  EXPECT_EQ(mocapdb_close(db), MOCAPDB_OK);
  EXPECT_EQ(g_allocs.load(), g_frees.load());
  const mocapdb_allocator failing{FailingAlloc, CountingFree, nullptr};
  ASSERT_EQ(mocapdb_set_allocator(&failing), MOCAPDB_OK);
  EXPECT_EQ(mocapdb_open(AssetsDb().c_str(), nullptr, &db), MOCAPDB_ERROR_OUT_OF_MEMORY);
  EXPECT_EQ(db, nullptr);
  ASSERT_EQ(mocapdb_set_allocator(&counting), MOCAPDB_OK);
  const mocapdb_allocator incomplete{CountingAlloc, nullptr, nullptr};
  EXPECT_EQ(mocapdb_set_allocator(&incomplete), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_set_allocator(nullptr), MOCAPDB_ERROR_INVALID_ARGUMENT);
}

TEST_F(Plugin, ClipsSkeletonsAndJoints) {
  uint32_t count = 0;
  ASSERT_EQ(mocapdb_clip_count(db_, &count), MOCAPDB_OK);
  EXPECT_EQ(count, 24u);
  EXPECT_STREQ(info_.name, "kick_002");
  EXPECT_EQ(info_.frame_count, 76u);
  EXPECT_NEAR(info_.duration, 75 * info_.frame_time, 1e-12);
  ASSERT_GE(info_.label_count, 1u);
  EXPECT_STREQ(info_.labels[0].key, "content");
  EXPECT_STREQ(info_.labels[0].value, "kick");
  uint32_t skeletons = 0;
  ASSERT_EQ(mocapdb_skeleton_count(db_, &skeletons), MOCAPDB_OK);
  EXPECT_EQ(skeletons, 2u);
  mocapdb_joint_info joint{};
  ASSERT_EQ(mocapdb_get_joint_info(db_, info_.skeleton, 0, &joint), MOCAPDB_OK);
  EXPECT_EQ(joint.parent, -1);
  ASSERT_EQ(mocapdb_get_joint_info(db_, info_.skeleton, 1, &joint), MOCAPDB_OK);
  EXPECT_EQ(joint.parent, 0);
  EXPECT_GT(std::strlen(joint.name), 0u);
  // Errors.
  EXPECT_EQ(mocapdb_clip_count(nullptr, &count), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_clip_count(db_, nullptr), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_get_clip_info(db_, 24, &info_), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_get_clip_info(nullptr, 0, &info_), MOCAPDB_ERROR_INVALID_ARGUMENT);
  uint32_t c = 0;
  EXPECT_EQ(mocapdb_find_clip(db_, "no_such_clip", &c), MOCAPDB_ERROR_NOT_FOUND);
  EXPECT_EQ(mocapdb_find_clip(db_, nullptr, &c), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_skeleton_count(nullptr, &skeletons), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_joint_count(db_, 2, &count), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_joint_count(nullptr, 0, &count), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_get_joint_info(db_, 0, joints_ + 100, &joint), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_get_joint_info(db_, 5, 0, &joint), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_get_joint_info(nullptr, 0, 0, &joint), MOCAPDB_ERROR_INVALID_ARGUMENT);
}

TEST_F(Plugin, SamplingGivesTheFramesAndBlendsBetweenThem) {
  // At a frame's time: that frame's local transforms, as the runtime computes them.
  std::unique_ptr<mocapdb::runtime::Database> db;
  ASSERT_TRUE(mocapdb::runtime::Database::Open(path_, {}, &db).ok());
  std::shared_ptr<const std::vector<float>> values;
  ASSERT_TRUE(db->DecodedClip(clip_, &values).ok());
  const mocapdb::runtime::Skeleton& sk = db->skeletons()[info_.skeleton];
  for (uint32_t f : {0u, 13u, 40u, 75u}) {
    const auto pose = Pose(f * info_.frame_time);
    const auto frame =
        std::span<const float>(*values).subspan(f * sk.channel_count(), sk.channel_count());
    for (uint32_t j = 0; j < joints_; ++j) {
      const auto t = mocapdb::runtime::LocalTransform(sk, int(j), frame);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(pose[j].translation[k], t.translation[k], 1e-4);
      EXPECT_NEAR(std::fabs(pose[j].rotation[3]), std::fabs(t.rotation.w()), 1e-5);
    }
  }
  // Half way: between its neighbours; before the start and after the end: clamped.
  const auto a = Pose(10 * info_.frame_time), b = Pose(11 * info_.frame_time);
  const auto mid = Pose(10.5 * info_.frame_time);
  EXPECT_NEAR(mid[0].translation[1], 0.5f * (a[0].translation[1] + b[0].translation[1]), 1e-3);
  const auto first = Pose(0), before = Pose(-5), after = Pose(1e6), last = Pose(info_.duration);
  EXPECT_EQ(before[0].translation[1], first[0].translation[1]);
  EXPECT_EQ(after[0].translation[1], last[0].translation[1]);
  EXPECT_EQ(mocapdb_prefetch(db_, clip_, 0.5, 1.0), MOCAPDB_OK);
  // Errors.
  std::vector<mocapdb_transform> pose(joints_);
  EXPECT_EQ(mocapdb_sample_clip(db_, clip_, 0, pose.data(), joints_ - 1),
            MOCAPDB_ERROR_BUFFER_TOO_SMALL);
  EXPECT_EQ(mocapdb_sample_clip(db_, clip_, NAN, pose.data(), joints_),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_sample_clip(db_, 99, 0, pose.data(), joints_), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_sample_clip(nullptr, clip_, 0, pose.data(), joints_),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_sample_clip(db_, clip_, 0, nullptr, joints_), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_prefetch(db_, 99, 0, 1), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_prefetch(nullptr, 0, 0, 1), MOCAPDB_ERROR_INVALID_ARGUMENT);
}

TEST_F(Plugin, MatcherFindsThePlayingClipSynchronouslyAndOnItsWorker) {
  for (int worker : {0, 1}) {
    mocapdb_matcher_options o = DefaultMatcherOptions();
    o.skeleton = info_.skeleton;
    o.use_worker = worker;
    o.interval_frames = 10;
    o.label_key = "content";
    o.label_value = "kick";  // only kicks may come back
    mocapdb_matcher* m = nullptr;
    ASSERT_EQ(mocapdb_matcher_create(db_, &o, &m), MOCAPDB_OK) << mocapdb_last_error();
    ASSERT_EQ(mocapdb_matcher_set_current(m, int32_t(clip_), -1), MOCAPDB_OK);
    mocapdb_match r{};
    ASSERT_EQ(mocapdb_matcher_result(m, &r), MOCAPDB_OK);
    EXPECT_EQ(r.found, 0);                                          // nothing looked up yet
    EXPECT_EQ(mocapdb_matcher_lookup(m, &r), MOCAPDB_ERROR_STATE);  // no poses yet
    const double dt = kTick;
    ASSERT_NO_FATAL_FAILURE(PushPoses(m));
    if (worker) {
      ASSERT_EQ(mocapdb_matcher_request(m), MOCAPDB_OK);
      for (int wait = 0; wait < 5000 && r.sequence == 0; ++wait) {  // a lookup takes about a ms
        ASSERT_EQ(mocapdb_matcher_result(m, &r), MOCAPDB_OK);
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      EXPECT_GE(r.sequence, 1u);
      // Requests made while the worker is busy fold into one; let the last one finish.
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      ASSERT_EQ(mocapdb_matcher_result(m, &r), MOCAPDB_OK);
    } else {
      ASSERT_EQ(mocapdb_matcher_result(m, &r), MOCAPDB_OK);  // from the interval
      EXPECT_EQ(r.sequence, 9u);
      ASSERT_EQ(mocapdb_matcher_lookup(m, &r), MOCAPDB_OK);
      EXPECT_EQ(r.sequence, 10u);
      // Telling it the frame playing (even a wrong one) changes the order of work, not the answer.
      for (int32_t frame : {int32_t(r.frame), 10, 70}) {
        mocapdb_match hinted{};
        ASSERT_EQ(mocapdb_matcher_set_current(m, int32_t(clip_), frame), MOCAPDB_OK);
        ASSERT_EQ(mocapdb_matcher_lookup(m, &hinted), MOCAPDB_OK);
        EXPECT_EQ(hinted.clip, r.clip);
        EXPECT_EQ(hinted.frame, r.frame);
        EXPECT_EQ(hinted.cost, r.cost);
      }
      EXPECT_EQ(mocapdb_matcher_request(m), MOCAPDB_ERROR_STATE);  // no worker
    }
    EXPECT_EQ(r.found, 1);
    EXPECT_EQ(r.clip, clip_);
    EXPECT_NEAR(double(r.frame), 1.5 / info_.frame_time, 3.0);
    // Errors.
    std::vector<mocapdb_transform> pose(joints_);
    EXPECT_EQ(mocapdb_matcher_push_pose(m, pose.data(), joints_ + 1, dt),
              MOCAPDB_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mocapdb_matcher_push_pose(m, pose.data(), joints_, -1),
              MOCAPDB_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mocapdb_matcher_push_pose(m, nullptr, joints_, dt), MOCAPDB_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mocapdb_matcher_push_pose(nullptr, pose.data(), joints_, dt),
              MOCAPDB_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mocapdb_matcher_set_current(m, 1000, -1), MOCAPDB_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mocapdb_matcher_set_current(nullptr, 0, -1), MOCAPDB_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mocapdb_matcher_lookup(nullptr, &r), MOCAPDB_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mocapdb_matcher_lookup(m, nullptr), MOCAPDB_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mocapdb_matcher_request(nullptr), MOCAPDB_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mocapdb_matcher_result(nullptr, &r), MOCAPDB_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mocapdb_matcher_destroy(m), MOCAPDB_OK);
  }
  mocapdb_matcher_options o = DefaultMatcherOptions();
  mocapdb_matcher* m = nullptr;
  EXPECT_EQ(mocapdb_matcher_create(nullptr, &o, &m), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_matcher_create(db_, nullptr, &m), MOCAPDB_ERROR_INVALID_ARGUMENT);
  o.struct_size = 8;
  EXPECT_EQ(mocapdb_matcher_create(db_, &o, &m), MOCAPDB_ERROR_INVALID_ARGUMENT);
  mocapdb_default_matcher_options(&o);
  o.search.method = MOCAPDB_METHOD_NODTW;
  EXPECT_EQ(mocapdb_matcher_create(db_, &o, &m), MOCAPDB_ERROR_INVALID_ARGUMENT);
  mocapdb_default_matcher_options(&o);
  o.window_seconds = 0;
  EXPECT_EQ(mocapdb_matcher_create(db_, &o, &m), MOCAPDB_ERROR_INVALID_ARGUMENT);
  o.window_seconds = 1;
  o.skeleton = 9;
  EXPECT_EQ(mocapdb_matcher_create(db_, &o, &m), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(m, nullptr);
  EXPECT_EQ(mocapdb_matcher_destroy(nullptr), MOCAPDB_ERROR_INVALID_ARGUMENT);
}

// Which clips lookups may return, changed between lookups (API 0.7): the clip playing left out
// (as near its end), none, every one again; within the creation's label filter; copied, so that
// a lookup requested of the worker keeps the mask it was requested with.
TEST_F(Plugin, MatcherEligibleClipsSynchronouslyAndOnItsWorker) {
  uint32_t clips = 0;
  ASSERT_EQ(mocapdb_clip_count(db_, &clips), MOCAPDB_OK);
  for (int worker : {0, 1}) {
    for (const char* label : {static_cast<const char*>(nullptr), "kick"}) {
      mocapdb_matcher_options o;
      mocapdb_default_matcher_options(&o);
      o.skeleton = info_.skeleton;
      o.use_worker = worker;
      o.label_key = label != nullptr ? "content" : nullptr;
      o.label_value = label;
      mocapdb_matcher* m = nullptr;
      ASSERT_EQ(mocapdb_matcher_create(db_, &o, &m), MOCAPDB_OK) << mocapdb_last_error();
      ASSERT_NO_FATAL_FAILURE(PushPoses(m));
      // A lookup, on the worker or here; `then` runs right after the request.
      const auto lookup = [&](const std::function<void()>& then) {
        mocapdb_match before{}, r{};
        if (!worker) {
          EXPECT_EQ(mocapdb_matcher_lookup(m, &r), MOCAPDB_OK) << mocapdb_last_error();
          then();
          return r;
        }
        EXPECT_EQ(mocapdb_matcher_result(m, &before), MOCAPDB_OK);
        EXPECT_EQ(mocapdb_matcher_request(m), MOCAPDB_OK) << mocapdb_last_error();
        then();
        for (int wait = 0; wait < 5000 && r.sequence <= before.sequence; ++wait) {
          EXPECT_EQ(mocapdb_matcher_result(m, &r), MOCAPDB_OK);
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
        EXPECT_GT(r.sequence, before.sequence);
        return r;
      };
      const auto nothing = [] {};
      mocapdb_match r = lookup(nothing);
      EXPECT_EQ(r.found, 1);
      EXPECT_EQ(r.clip, clip_);
      // The clip playing left out: another clip (a kick, with the label filter).
      std::vector<uint8_t> mask(clips, 1), none(clips, 0);
      mask[clip_] = 0;
      ASSERT_EQ(mocapdb_matcher_set_eligible(m, mask.data(), clips), MOCAPDB_OK);
      r = lookup([&] {  // the mask changed at once: the lookup asked for keeps the one it had
        EXPECT_EQ(mocapdb_matcher_set_eligible(m, none.data(), clips), MOCAPDB_OK);
      });
      EXPECT_EQ(r.found, 1);
      EXPECT_NE(r.clip, clip_);
      mocapdb_clip_info info{};
      ASSERT_EQ(mocapdb_get_clip_info(db_, r.clip, &info), MOCAPDB_OK);
      if (label != nullptr) {
        EXPECT_STREQ(info.labels[0].value, label);
      }
      // No clip at all, then only clips the label filter leaves out: nothing found.
      EXPECT_EQ(lookup(nothing).found, 0);
      if (label != nullptr) {
        for (uint32_t c = 0; c < clips; ++c) {
          ASSERT_EQ(mocapdb_get_clip_info(db_, c, &info), MOCAPDB_OK);
          mask[c] = std::strcmp(info.labels[0].value, label) != 0;
        }
        ASSERT_EQ(mocapdb_matcher_set_eligible(m, mask.data(), clips), MOCAPDB_OK);
        EXPECT_EQ(lookup(nothing).found, 0);
      }
      // NULL: every clip (the filter's) again.
      ASSERT_EQ(mocapdb_matcher_set_eligible(m, nullptr, 0), MOCAPDB_OK);
      r = lookup(nothing);
      EXPECT_EQ(r.found, 1);
      EXPECT_EQ(r.clip, clip_);
      // Errors.
      EXPECT_EQ(mocapdb_matcher_set_eligible(m, mask.data(), clips - 1),
                MOCAPDB_ERROR_INVALID_ARGUMENT);
      EXPECT_EQ(mocapdb_matcher_set_eligible(nullptr, mask.data(), clips),
                MOCAPDB_ERROR_INVALID_ARGUMENT);
      EXPECT_EQ(mocapdb_matcher_destroy(m), MOCAPDB_OK);
    }
  }
}

// A character on a rig of its own gives the matcher its eight feature points: here the playing
// clip's own joints, in metres instead of centimetres, and in a Z-up world. The lookups find what
// the poses on the database skeleton find, at the same cost.
TEST_F(Plugin, MatcherTakesTheFeaturePointsOfAnyRig) {
  mocapdb_feature_joints f{};
  ASSERT_EQ(mocapdb_get_feature_joints(db_, info_.skeleton, &f), MOCAPDB_OK);
  std::vector<int32_t> parents(joints_);
  for (uint32_t j = 0; j < joints_; ++j) {
    mocapdb_joint_info ji{};
    ASSERT_EQ(mocapdb_get_joint_info(db_, info_.skeleton, j, &ji), MOCAPDB_OK);
    parents[j] = ji.parent;
  }
  const char* names[8] = {"LeftHand", "RightHand", "LeftFoot",  "RightFoot",
                          "Head",     "Hips",      "LeftUpLeg", "RightUpLeg"};
  for (int k = 0; k < 8; ++k) {
    mocapdb_joint_info ji{};
    ASSERT_EQ(mocapdb_get_joint_info(db_, info_.skeleton, uint32_t(f.joints[k]), &ji), MOCAPDB_OK);
    EXPECT_STREQ(ji.name, names[k]);
  }
  EXPECT_EQ(f.up_axis, MOCAPDB_UP_POS_Y);
  EXPECT_GT(f.leg_length, 50.0f);  // centimetres

  mocapdb_matcher_options o = DefaultMatcherOptions();
  o.skeleton = info_.skeleton;
  mocapdb_matcher *by_pose = nullptr, *in_metres = nullptr, *z_up = nullptr;
  ASSERT_EQ(mocapdb_matcher_create(db_, &o, &by_pose), MOCAPDB_OK);
  ASSERT_EQ(mocapdb_matcher_create(db_, &o, &in_metres), MOCAPDB_OK);
  ASSERT_EQ(mocapdb_matcher_create(db_, &o, &z_up), MOCAPDB_OK);
  const double dt = 1.0 / 60;
  std::vector<Eigen::Affine3f> model(joints_);
  for (int i = 0; i <= 90; ++i) {
    const auto pose = Pose(i * dt);
    ASSERT_EQ(mocapdb_matcher_push_pose(by_pose, pose.data(), joints_, i ? dt : 0), MOCAPDB_OK);
    for (uint32_t j = 0; j < joints_; ++j) {
      const mocapdb_transform& t = pose[j];
      const Eigen::Affine3f local =
          Eigen::Translation3f(t.translation[0], t.translation[1], t.translation[2]) *
          Eigen::Quaternionf(t.rotation[3], t.rotation[0], t.rotation[1], t.rotation[2]);
      model[j] = parents[j] < 0 ? local : model[size_t(parents[j])] * local;
    }
    float metres[24], turned[24];
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3f p = model[size_t(f.joints[k])].translation() * 0.01f;
      for (int c = 0; c < 3; ++c) metres[3 * k + c] = p[c];
      turned[3 * k] = p.x(), turned[3 * k + 1] = -p.z(), turned[3 * k + 2] = p.y();  // y to z
    }
    ASSERT_EQ(mocapdb_matcher_push_points(in_metres, metres, 0.01f * f.leg_length, MOCAPDB_UP_POS_Y,
                                          i ? dt : 0),
              MOCAPDB_OK)
        << mocapdb_last_error();
    ASSERT_EQ(mocapdb_matcher_push_points(z_up, turned, 0.01f * f.leg_length, MOCAPDB_UP_POS_Z,
                                          i ? dt : 0),
              MOCAPDB_OK);
  }
  mocapdb_match want{}, got{};
  ASSERT_EQ(mocapdb_matcher_lookup(by_pose, &want), MOCAPDB_OK);
  EXPECT_EQ(want.found, 1);
  EXPECT_EQ(want.clip, clip_);
  for (mocapdb_matcher* m : {in_metres, z_up}) {
    ASSERT_EQ(mocapdb_matcher_lookup(m, &got), MOCAPDB_OK);
    EXPECT_EQ(got.clip, want.clip);
    EXPECT_EQ(got.frame, want.frame);
    EXPECT_NEAR(got.cost, want.cost, 1e-6 + 1e-3 * want.cost);
  }
  // Errors.
  float points[24] = {};
  EXPECT_EQ(mocapdb_matcher_push_points(z_up, nullptr, 1, MOCAPDB_UP_POS_Y, dt),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_matcher_push_points(nullptr, points, 1, MOCAPDB_UP_POS_Y, dt),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  for (const float legs : {0.0f, -1.0f, INFINITY, NAN}) {
    EXPECT_EQ(mocapdb_matcher_push_points(z_up, points, legs, MOCAPDB_UP_POS_Y, dt),
              MOCAPDB_ERROR_INVALID_ARGUMENT);
  }
  points[7] = NAN;
  EXPECT_EQ(mocapdb_matcher_push_points(z_up, points, 1, MOCAPDB_UP_POS_Y, dt),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(mocapdb_last_error()).find("not finite"), std::string::npos);
  points[7] = 0;
  EXPECT_EQ(mocapdb_matcher_push_points(z_up, points, 1, 6, dt), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_matcher_push_points(z_up, points, 1, -1, dt), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_matcher_push_points(z_up, points, 1, MOCAPDB_UP_POS_Y, -1),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_get_feature_joints(db_, 99, &f), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_get_feature_joints(nullptr, 0, &f), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_get_feature_joints(db_, 0, nullptr), MOCAPDB_ERROR_INVALID_ARGUMENT);
  for (mocapdb_matcher* m : {by_pose, in_metres, z_up})
    EXPECT_EQ(mocapdb_matcher_destroy(m), MOCAPDB_OK);
}

// A pose whose features are not finite (a NaN from a physics step, a position or a time too large
// for its type) is refused, and the history stays as it was: the next lookup finds what
// it found before.
TEST_F(Plugin, MatcherRefusesPosesThatAreNotFinite) {
  mocapdb_matcher_options o = DefaultMatcherOptions();
  mocapdb_matcher* m = nullptr;
  ASSERT_NO_FATAL_FAILURE(FedMatcher(o, &m));
  mocapdb_match want{};
  ASSERT_EQ(mocapdb_matcher_lookup(m, &want), MOCAPDB_OK) << mocapdb_last_error();
  ASSERT_EQ(want.found, 1);
  const auto refused = [&](const std::vector<mocapdb_transform>& pose, double dt) {
    EXPECT_EQ(mocapdb_matcher_push_pose(m, pose.data(), joints_, dt),
              MOCAPDB_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(mocapdb_last_error()).find("not finite"), std::string::npos)
        << mocapdb_last_error();
  };
  const std::vector<mocapdb_transform> good = Pose(1.5);
  mocapdb_feature_joints f{};
  ASSERT_EQ(mocapdb_get_feature_joints(db_, info_.skeleton, &f), MOCAPDB_OK);
  // The root's rotation and translation, and the head's translation (what the features read: a
  // NaN in a finger, or in the head's own rotation, which moves only the joints below it, does
  // not change them and is taken).
  auto pose = good;
  pose[0].rotation[1] = NAN;
  refused(pose, kTick);
  for (const int32_t j : {0, f.joints[4]}) {
    pose = good;
    pose[size_t(j)].translation[2] = INFINITY;
    refused(pose, kTick);
  }
  auto far = good;
  far[0].translation[0] = 3e38f;  // finite, but its features overflow
  for (uint32_t j = 1; j < joints_; ++j) far[j].translation[0] = 3e38f;
  refused(far, kTick);
  EXPECT_EQ(mocapdb_matcher_push_pose(m, good.data(), joints_, 1.7e308), MOCAPDB_OK);
  refused(good, 1.7e308);  // the time itself overflows
  // The points of a rig of its own, likewise.
  float points[24];
  for (int k = 0; k < 24; ++k) points[k] = k < 15 ? 3e38f : -3e38f;  // effectors far from pelvis
  EXPECT_EQ(mocapdb_matcher_push_points(m, points, 1e-30f, MOCAPDB_UP_POS_Y, kTick),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(mocapdb_last_error()).find("not finite"), std::string::npos);
  EXPECT_EQ(mocapdb_matcher_destroy(m), MOCAPDB_OK);

  // Nothing refused entered the history: fed again, with every bad pose in between, the
  // matcher finds what it found.
  ASSERT_EQ(mocapdb_matcher_create(db_, &o, &m), MOCAPDB_OK);
  auto bad = good;
  bad[0].rotation[0] = NAN;
  for (int i = 0; i <= 90; ++i) {
    const auto next = Pose(i * kTick);
    ASSERT_EQ(mocapdb_matcher_push_pose(m, next.data(), joints_, i ? kTick : 0), MOCAPDB_OK);
    EXPECT_EQ(mocapdb_matcher_push_pose(m, bad.data(), joints_, kTick),
              MOCAPDB_ERROR_INVALID_ARGUMENT);
  }
  mocapdb_match got{};
  ASSERT_EQ(mocapdb_matcher_lookup(m, &got), MOCAPDB_OK) << mocapdb_last_error();
  EXPECT_EQ(got.clip, want.clip);
  EXPECT_EQ(got.frame, want.frame);
  EXPECT_EQ(got.cost, want.cost);
  EXPECT_EQ(mocapdb_matcher_destroy(m), MOCAPDB_OK);
}

}  // namespace
