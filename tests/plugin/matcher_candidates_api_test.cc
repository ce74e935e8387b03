// The matcher's best few continuations through the C interface, which a game chooses among by
// where they go (API 0.8): synchronous, on the worker (0.9) and every N poses (0.10).

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "mocapdb/mocapdb.h"
#include "plugin_test_support.h"

namespace {

using mocapdb::plugin_testing::Plugin;

// The best few continuations: in order of cost, one per clip, the first the lookup's own, each
// with a root motion to choose by.
TEST_F(Plugin, MatcherCandidatesAreTheBestFewInOrder) {
  mocapdb_matcher_options o = DefaultMatcherOptions();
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
  mocapdb_matcher_options o = DefaultMatcherOptions();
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
  // Without a worker (API 0.10): the latest lookup's, on the calling thread.
  ASSERT_EQ(mocapdb_matcher_candidates(sync, got, 8, &got_count), MOCAPDB_OK);
  ASSERT_EQ(got_count, capped_count);
  for (uint32_t i = 0; i < got_count; ++i) EXPECT_EQ(got[i].cost, capped[i].cost) << i;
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

// Interval lookups of several candidates (API 0.10): every 10th pose pushed, the best 8 within
// twice the best cost, on the calling thread and on the worker, are the candidates that a lookup
// of the same window finds when asked for them.
TEST_F(Plugin, IntervalLookupsFindTheCandidatesAskedForHereAndOnTheWorker) {
  for (const int worker : {0, 1}) {
    SCOPED_TRACE(worker ? "worker" : "calling thread");
    mocapdb_matcher_options o = DefaultMatcherOptions();
    o.skeleton = info_.skeleton;
    mocapdb_matcher* reference = nullptr;
    ASSERT_EQ(mocapdb_matcher_create(db_, &o, &reference), MOCAPDB_OK) << mocapdb_last_error();
    o.use_worker = worker;
    o.interval_frames = 10;  // replaced below; alone it looks up the best one
    mocapdb_matcher* m = nullptr;
    ASSERT_EQ(mocapdb_matcher_create(db_, &o, &m), MOCAPDB_OK) << mocapdb_last_error();
    ASSERT_EQ(mocapdb_matcher_set_interval(m, 10, 8, 2.0), MOCAPDB_OK) << mocapdb_last_error();
    uint64_t seen = 0;
    int lookups = 0;
    uint32_t most = 0;
    mocapdb_match want[8], got[8];
    uint32_t want_count = 0, got_count = 0;
    const auto push = [&](mocapdb_matcher* to, int i) {
      const auto pose = Pose(i * kTick);
      ASSERT_EQ(mocapdb_matcher_push_pose(to, pose.data(), joints_, i ? kTick : 0), MOCAPDB_OK)
          << mocapdb_last_error();
    };
    // The latest lookup of `m` once it is newer than `seen`.
    const auto latest = [&] {
      mocapdb_match first{};
      for (int wait = 0; wait < 5000; ++wait) {
        ASSERT_EQ(mocapdb_matcher_result(m, &first), MOCAPDB_OK) << mocapdb_last_error();
        if (first.sequence > seen) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      ASSERT_GT(first.sequence, seen) << "no interval lookup";
      seen = first.sequence;
      ASSERT_EQ(mocapdb_matcher_candidates(m, got, 8, &got_count), MOCAPDB_OK);
      if (got_count > 0) {
        EXPECT_EQ(got[0].clip, first.clip);
      }
    };
    for (int i = 0; i <= 90; ++i) {
      ASSERT_NO_FATAL_FAILURE(push(m, i));
      ASSERT_NO_FATAL_FAILURE(push(reference, i));
      if ((i + 1) % 10 != 0) continue;  // the 10th, 20th... pose: a lookup of this window
      ASSERT_NO_FATAL_FAILURE(latest());
      ASSERT_EQ(mocapdb_matcher_lookup_candidates(reference, 2.0, want, 8, &want_count),
                MOCAPDB_OK);
      ASSERT_EQ(got_count, want_count) << "pose " << i;
      for (uint32_t k = 0; k < got_count; ++k) {
        EXPECT_EQ(got[k].clip, want[k].clip) << i << " " << k;
        EXPECT_EQ(got[k].frame, want[k].frame) << i << " " << k;
        EXPECT_EQ(got[k].cost, want[k].cost) << i << " " << k;
        EXPECT_EQ(got[k].sequence, seen) << i << " " << k;
        EXPECT_LE(got[k].cost, 2.0 * got[0].cost) << i << " " << k;
      }
      most = std::max(most, got_count);
      ++lookups;
    }
    EXPECT_EQ(lookups, 9);
    EXPECT_GT(most, 1u);  // several candidates, not the options' one
    // Back to the options' kind of lookup, the best one, and then none.
    ASSERT_EQ(mocapdb_matcher_set_interval(m, 5, 1, 0), MOCAPDB_OK);
    for (int i = 91; i <= 95; ++i) ASSERT_NO_FATAL_FAILURE(push(m, i));
    ASSERT_NO_FATAL_FAILURE(latest());
    EXPECT_LE(got_count, 1u);
    ASSERT_EQ(mocapdb_matcher_set_interval(m, 0, 1, 0), MOCAPDB_OK);
    for (int i = 96; i <= 120; ++i) ASSERT_NO_FATAL_FAILURE(push(m, i));
    std::this_thread::sleep_for(std::chrono::milliseconds(worker ? 50 : 0));
    mocapdb_match after{};
    ASSERT_EQ(mocapdb_matcher_result(m, &after), MOCAPDB_OK);
    EXPECT_EQ(after.sequence, seen);  // no lookup since
    // Errors, which leave the setting as it was.
    EXPECT_EQ(mocapdb_matcher_set_interval(m, 10, 0, 0), MOCAPDB_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mocapdb_matcher_set_interval(m, 10, 65, 0), MOCAPDB_ERROR_INVALID_ARGUMENT);
    for (const double bad : {-1.0, 0.5, double(NAN), double(INFINITY)}) {
      EXPECT_EQ(mocapdb_matcher_set_interval(m, 10, 8, bad), MOCAPDB_ERROR_INVALID_ARGUMENT);
    }
    EXPECT_EQ(mocapdb_matcher_set_interval(nullptr, 10, 8, 0), MOCAPDB_ERROR_INVALID_ARGUMENT);
    for (int i = 121; i <= 140; ++i) ASSERT_NO_FATAL_FAILURE(push(m, i));
    ASSERT_EQ(mocapdb_matcher_result(m, &after), MOCAPDB_OK);
    EXPECT_EQ(after.sequence, seen);
    EXPECT_EQ(mocapdb_matcher_destroy(m), MOCAPDB_OK);
    EXPECT_EQ(mocapdb_matcher_destroy(reference), MOCAPDB_OK);
  }
}

}  // namespace
