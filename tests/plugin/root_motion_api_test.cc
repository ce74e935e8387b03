// Root motion through the C interface (API 0.8): the steps a character takes, added up tick by
// tick, come to the whole clip's; an in-place pose stands at the origin facing forward; the
// matcher's best few continuations, which a game chooses among by where they go.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <thread>
#include <vector>

#include "mocapdb/mocapdb.h"
#include "mocapdb/runtime/database.h"
#include "mocapdb/runtime/root_motion.h"
#include "plugin_test_support.h"

namespace {

namespace rt = mocapdb::runtime;
using mocapdb::plugin_testing::Plugin;

std::vector<rt::JointTransform> ToRuntime(const std::vector<mocapdb_transform>& pose) {
  std::vector<rt::JointTransform> out(pose.size());
  for (size_t j = 0; j < pose.size(); ++j) {
    const mocapdb_transform& t = pose[j];
    out[j].translation = Eigen::Vector3f(t.translation[0], t.translation[1], t.translation[2]);
    out[j].rotation =
        Eigen::Quaternionf(t.rotation[3], t.rotation[0], t.rotation[1], t.rotation[2]);
  }
  return out;
}

class PluginRootMotion : public Plugin {
 protected:
  void SetUp() override {
    Plugin::SetUp();
    ASSERT_EQ(mocapdb_find_clip(db_, "walk_001", &walk_), MOCAPDB_OK);
    ASSERT_EQ(mocapdb_get_clip_info(db_, walk_, &walk_info_), MOCAPDB_OK);
    ASSERT_TRUE(rt::Database::Open(path_, {}, &runtime_).ok());
  }
  mocapdb_root_motion Step(double from, double to) {
    mocapdb_root_motion m{};
    EXPECT_EQ(mocapdb_sample_root_motion(db_, walk_, from, to, &m), MOCAPDB_OK)
        << mocapdb_last_error();
    return m;
  }
  uint32_t walk_ = 0;
  mocapdb_clip_info walk_info_{};
  std::unique_ptr<rt::Database> runtime_;
};

TEST_F(PluginRootMotion, StepsAddUpToTheWholeClip) {
  const double duration = walk_info_.duration;
  const mocapdb_root_motion whole = Step(0, duration);
  // The runtime's answer, bit for bit.
  const size_t n = size_t(runtime_->skeletons()[walk_info_.skeleton].joint_count());
  std::vector<rt::JointTransform> locals(n);
  std::vector<Eigen::Affine3f> globals(n);
  rt::CharacterFrame a, b;
  ASSERT_TRUE(
      (rt::SampleCharacterFrameJob{runtime_.get(), walk_, 0, locals, globals, &a}.Run().ok()));
  ASSERT_TRUE((rt::SampleCharacterFrameJob{runtime_.get(), walk_, duration, locals, globals, &b}
                   .Run()
                   .ok()));
  const rt::RootMotion expected = rt::RootMotionBetween(a, b);
  EXPECT_EQ(whole.forward, expected.forward);
  EXPECT_EQ(whole.left, expected.left);
  EXPECT_EQ(whole.turn, expected.turn);
  EXPECT_GT(std::hypot(whole.forward, whole.left), 10.0f);  // the walk goes somewhere

  // A character moved by each tick's step, in the heading it has reached, arrives where the
  // whole clip takes it, facing the same way.
  double forward = 0, left = 0, heading = 0;
  const double dt = 1.0 / 60;
  for (double t = 0; t < duration; t += dt) {
    const mocapdb_root_motion s = Step(t, std::min(t + dt, duration));
    forward += std::cos(heading) * s.forward - std::sin(heading) * s.left;
    left += std::sin(heading) * s.forward + std::cos(heading) * s.left;
    heading += s.turn;
  }
  EXPECT_NEAR(forward, whole.forward, 1e-2);
  EXPECT_NEAR(left, whole.left, 1e-2);
  EXPECT_NEAR(std::remainder(heading - whole.turn, 2 * M_PI), 0.0, 1e-4);
  // Backwards: the step undone; a zero step is none.
  const mocapdb_root_motion back = Step(duration, 0);
  EXPECT_NEAR(back.turn, -whole.turn, 1e-6);
  const mocapdb_root_motion none = Step(0.7, 0.7);
  EXPECT_EQ(none.forward, 0.0f);
  EXPECT_EQ(none.left, 0.0f);
  EXPECT_EQ(none.turn, 0.0f);
}

TEST_F(PluginRootMotion, InPlacePoseStandsAtTheOriginFacingForward) {
  const uint32_t joints = uint32_t(runtime_->skeletons()[walk_info_.skeleton].joint_count());
  const rt::Skeleton& sk = runtime_->skeletons()[walk_info_.skeleton];
  const rt::FeatureJoints& fj = runtime_->feature_joints()[walk_info_.skeleton];
  const rt::CharacterFrame reference = rt::ReferenceFrame(fj.up);
  for (const double t : {0.0, 1.3, double(walk_info_.duration)}) {
    SCOPED_TRACE(t);
    std::vector<mocapdb_transform> placed(joints), plain(joints);
    ASSERT_EQ(mocapdb_sample_clip_in_place(db_, walk_, t, placed.data(), joints), MOCAPDB_OK)
        << mocapdb_last_error();
    ASSERT_EQ(mocapdb_sample_clip(db_, walk_, t, plain.data(), joints), MOCAPDB_OK);
    for (uint32_t j = 0; j < joints; ++j) {
      if (sk.parents[j] < 0) continue;  // only the roots move
      for (int k = 0; k < 3; ++k) EXPECT_EQ(placed[j].translation[k], plain[j].translation[k]);
      for (int k = 0; k < 4; ++k) EXPECT_EQ(placed[j].rotation[k], plain[j].rotation[k]);
    }
    const std::vector<rt::JointTransform> locals = ToRuntime(placed);
    std::vector<Eigen::Affine3f> globals(joints);
    ASSERT_TRUE((rt::LocalToModelJob{&sk, locals, globals}.Run().ok()));
    const rt::CharacterFrame f = rt::PoseCharacterFrame(globals, fj);
    EXPECT_LT(f.position.norm(), 1e-3f);
    EXPECT_LT((f.left - reference.left).norm(), 1e-5f);
    EXPECT_LT((f.forward - reference.forward).norm(), 1e-5f);
  }
}

TEST_F(PluginRootMotion, BadArgumentsAreErrors) {
  mocapdb_root_motion m{};
  EXPECT_EQ(mocapdb_sample_root_motion(nullptr, walk_, 0, 1, &m), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_sample_root_motion(db_, walk_, 0, 1, nullptr), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_sample_root_motion(db_, 999, 0, 1, &m), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_sample_root_motion(db_, walk_, NAN, 1, &m), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_sample_root_motion(db_, walk_, 0, INFINITY, &m),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  std::vector<mocapdb_transform> pose(64);
  const uint32_t joints = uint32_t(runtime_->skeletons()[walk_info_.skeleton].joint_count());
  EXPECT_EQ(mocapdb_sample_clip_in_place(db_, walk_, 0, pose.data(), joints - 1),
            MOCAPDB_ERROR_BUFFER_TOO_SMALL);
  EXPECT_NE(std::string(mocapdb_last_error()).find("sample_clip_in_place"), std::string::npos);
  EXPECT_EQ(mocapdb_sample_clip_in_place(db_, walk_, NAN, pose.data(), joints),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_sample_clip_in_place(db_, 999, 0, pose.data(), joints),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_sample_clip_in_place(nullptr, walk_, 0, pose.data(), joints),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_sample_clip_in_place(db_, walk_, 0, nullptr, joints),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
}

// The best few continuations: in order of cost, one per clip, the first the lookup's own, each
// with a root motion to choose by.
TEST_F(Plugin, MatcherCandidatesAreTheBestFewInOrder) {
  mocapdb_matcher_options o;
  mocapdb_default_matcher_options(&o);
  mocapdb_matcher* m = nullptr;
  ASSERT_NO_FATAL_FAILURE(FedMatcher(o, &m));
  mocapdb_match one{};
  ASSERT_EQ(mocapdb_matcher_lookup(m, &one), MOCAPDB_OK) << mocapdb_last_error();
  ASSERT_EQ(one.found, 1);
  mocapdb_match best[8];
  uint32_t count = 0;
  ASSERT_EQ(mocapdb_matcher_lookup_candidates(m, 0, best, 8, &count), MOCAPDB_OK)
      << mocapdb_last_error();
  ASSERT_EQ(count, 8u);  // 24 clips: at least 8 match at some cost
  EXPECT_EQ(best[0].clip, one.clip);
  EXPECT_EQ(best[0].frame, one.frame);
  EXPECT_EQ(best[0].cost, one.cost);
  EXPECT_GT(best[0].sequence, one.sequence);
  for (uint32_t i = 0; i < count; ++i) {
    EXPECT_EQ(best[i].found, 1);
    EXPECT_EQ(best[i].sequence, best[0].sequence);
    if (i > 0) {
      EXPECT_GE(best[i].cost, best[i - 1].cost) << i;
    }
    for (uint32_t k = 0; k < i; ++k) EXPECT_NE(best[i].clip, best[k].clip);
    mocapdb_clip_info ci{};
    ASSERT_EQ(mocapdb_get_clip_info(db_, best[i].clip, &ci), MOCAPDB_OK);
    mocapdb_root_motion ahead{};  // where it goes in the next half second
    EXPECT_EQ(mocapdb_sample_root_motion(db_, best[i].clip, best[i].frame * ci.frame_time,
                                         best[i].frame * ci.frame_time + 0.5, &ahead),
              MOCAPDB_OK);
  }
  mocapdb_match polled{};
  ASSERT_EQ(mocapdb_matcher_result(m, &polled), MOCAPDB_OK);
  EXPECT_EQ(polled.sequence, best[0].sequence);  // the latest lookup's best
  EXPECT_EQ(polled.clip, best[0].clip);
  // Capped at twice the best cost: exactly those of the eight that cost no more.
  mocapdb_match close[8];
  uint32_t close_count = 0;
  ASSERT_EQ(mocapdb_matcher_lookup_candidates(m, 2.0, close, 8, &close_count), MOCAPDB_OK)
      << mocapdb_last_error();
  uint32_t expected = 0;
  while (expected < count && best[expected].cost <= 2.0 * best[0].cost) ++expected;
  ASSERT_GE(expected, 1u);
  ASSERT_LT(expected, count);  // the cap leaves some out here
  ASSERT_EQ(close_count, expected);
  for (uint32_t i = 0; i < close_count; ++i) {
    EXPECT_EQ(close[i].clip, best[i].clip) << i;
    EXPECT_EQ(close[i].frame, best[i].frame) << i;
    EXPECT_EQ(close[i].cost, best[i].cost) << i;
  }
  // The same cap given once, in the matcher's search options (API 0.9), and a factor of 0.
  mocapdb_matcher_options capped_options = o;
  capped_options.search.cost_factor = 2.0;
  mocapdb_matcher* capped = nullptr;
  ASSERT_NO_FATAL_FAILURE(FedMatcher(capped_options, &capped));
  mocapdb_match again[8];
  uint32_t again_count = 0;
  ASSERT_EQ(mocapdb_matcher_lookup_candidates(capped, 0, again, 8, &again_count), MOCAPDB_OK)
      << mocapdb_last_error();
  ASSERT_EQ(again_count, close_count);
  for (uint32_t i = 0; i < again_count; ++i) EXPECT_EQ(again[i].cost, close[i].cost) << i;
  EXPECT_EQ(mocapdb_matcher_destroy(capped), MOCAPDB_OK);
  for (const double bad : {-1.0, 0.5, double(NAN), double(INFINITY)}) {
    EXPECT_EQ(mocapdb_matcher_lookup_candidates(m, bad, close, 8, &close_count),
              MOCAPDB_ERROR_INVALID_ARGUMENT)
        << bad;
  }
  capped_options.search.cost_factor = 0.5;  // below 1 even the best would be cut
  EXPECT_EQ(mocapdb_matcher_create(db_, &capped_options, &capped), MOCAPDB_ERROR_INVALID_ARGUMENT);
  // Fewer: the first of them.
  ASSERT_EQ(mocapdb_matcher_lookup_candidates(m, 0, best, 2, &count), MOCAPDB_OK);
  EXPECT_EQ(count, 2u);
  EXPECT_EQ(best[0].clip, one.clip);
  // Errors.
  EXPECT_EQ(mocapdb_matcher_lookup_candidates(m, 0, best, 0, &count),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_matcher_lookup_candidates(m, 0, best, 65, &count),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_matcher_lookup_candidates(m, 0, nullptr, 2, &count),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_matcher_lookup_candidates(m, 0, best, 2, nullptr),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_matcher_lookup_candidates(nullptr, 0, best, 2, &count),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_matcher_destroy(m), MOCAPDB_OK);
}

// The same candidates looked up on the worker (API 0.9), for a game that steers without waiting
// on its own thread: requested, then polled; an interval or single request gives one again.
TEST_F(Plugin, MatcherCandidatesOnTheWorkerAreTheSynchronousOnes) {
  mocapdb_matcher_options o;
  mocapdb_default_matcher_options(&o);
  mocapdb_matcher* sync = nullptr;
  ASSERT_NO_FATAL_FAILURE(FedMatcher(o, &sync));
  mocapdb_match want[8];
  uint32_t want_count = 0;
  ASSERT_EQ(mocapdb_matcher_lookup_candidates(sync, 0, want, 8, &want_count), MOCAPDB_OK)
      << mocapdb_last_error();
  ASSERT_EQ(want_count, 8u);
  mocapdb_match capped[8];  // within three times the best cost
  uint32_t capped_count = 0;
  ASSERT_EQ(mocapdb_matcher_lookup_candidates(sync, 3.0, capped, 8, &capped_count), MOCAPDB_OK);
  ASSERT_LT(capped_count, want_count);  // the cap leaves some out
  mocapdb_match got[8];
  uint32_t got_count = 99;
  EXPECT_EQ(mocapdb_matcher_candidates(sync, got, 8, &got_count), MOCAPDB_ERROR_STATE);
  EXPECT_EQ(got_count, 0u);
  EXPECT_EQ(mocapdb_matcher_request_candidates(sync, 2.0, 8), MOCAPDB_ERROR_STATE);
  EXPECT_EQ(mocapdb_matcher_destroy(sync), MOCAPDB_OK);

  o.use_worker = 1;
  mocapdb_matcher* m = nullptr;
  ASSERT_NO_FATAL_FAILURE(FedMatcher(o, &m));
  ASSERT_EQ(mocapdb_matcher_candidates(m, got, 8, &got_count), MOCAPDB_OK);
  EXPECT_EQ(got_count, 0u);  // nothing looked up yet
  // Waits for a lookup newer than `after`.
  const auto poll = [&](uint64_t after) {
    got_count = 0;
    for (int wait = 0; wait < 5000; ++wait) {
      EXPECT_EQ(mocapdb_matcher_candidates(m, got, 8, &got_count), MOCAPDB_OK);
      if (got_count > 0 && got[0].sequence > after) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    ADD_FAILURE() << "no lookup after " << after;
  };
  ASSERT_EQ(mocapdb_matcher_request_candidates(m, 0, 8), MOCAPDB_OK) << mocapdb_last_error();
  poll(0);
  ASSERT_EQ(got_count, want_count);
  for (uint32_t i = 0; i < got_count; ++i) {
    EXPECT_EQ(got[i].clip, want[i].clip) << i;
    EXPECT_EQ(got[i].frame, want[i].frame) << i;
    EXPECT_EQ(got[i].cost, want[i].cost) << i;
    EXPECT_EQ(got[i].sequence, got[0].sequence) << i;
  }
  mocapdb_match first{};
  ASSERT_EQ(mocapdb_matcher_result(m, &first), MOCAPDB_OK);
  EXPECT_EQ(first.clip, want[0].clip);
  EXPECT_EQ(first.sequence, got[0].sequence);
  // Room for fewer: the best of them.
  uint32_t two = 0;
  ASSERT_EQ(mocapdb_matcher_candidates(m, got, 2, &two), MOCAPDB_OK);
  EXPECT_EQ(two, 2u);
  EXPECT_EQ(got[1].clip, want[1].clip);
  // A single request afterwards: one match.
  const uint64_t before = got[0].sequence;
  ASSERT_EQ(mocapdb_matcher_request(m), MOCAPDB_OK);
  poll(before);
  EXPECT_EQ(got_count, 1u);
  EXPECT_EQ(got[0].clip, want[0].clip);
  // With a cost factor: the synchronous capped ones.
  ASSERT_EQ(mocapdb_matcher_request_candidates(m, 3.0, 8), MOCAPDB_OK);
  poll(got[0].sequence);
  ASSERT_EQ(got_count, capped_count);
  for (uint32_t i = 0; i < got_count; ++i) EXPECT_EQ(got[i].cost, capped[i].cost) << i;
  // Errors.
  for (const double bad : {-1.0, 0.5, double(NAN), double(INFINITY)}) {
    EXPECT_EQ(mocapdb_matcher_request_candidates(m, bad, 8), MOCAPDB_ERROR_INVALID_ARGUMENT);
  }
  EXPECT_EQ(mocapdb_matcher_request_candidates(m, 0, 0), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_matcher_request_candidates(m, 0, 65), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_matcher_request_candidates(nullptr, 0, 8), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_matcher_candidates(m, got, 0, &got_count), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_matcher_candidates(m, nullptr, 8, &got_count), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_matcher_candidates(m, got, 8, nullptr), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_matcher_candidates(nullptr, got, 8, &got_count),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_matcher_destroy(m), MOCAPDB_OK);
}

}  // namespace
