// The three-step search on the shared Bandai data: pruned searches, curves in memory, long takes
// matched in parts and the stored bounds, each against a brute-force DTW or whole-clip reference.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "database_bytes.h"
#include "mocapdb/baker/bake.h"
#include "mocapdb/baker/takes.h"
#include "mocapdb/runtime/database_format.h"
#include "mocapdb/runtime/feature_bounds.h"
#include "mocapdb/runtime/search.h"
#include "search_reference.h"
#include "test_data.h"

namespace mocapdb::runtime {
namespace {

using testing::Temp;

using testing::Content;
using testing::ExpectSameHits;
using testing::OpenDb;
using testing::Reference;

// bandai1 with its labels, baked into `name` in the test folder.
baker::BakeStats BakeBandai1(const std::string& name) {
  baker::BakeOptions options;
  options.labels_csv = testing::SharedData("labels.csv");
  baker::BakeStats stats;
  const Status s = baker::Bake({testing::SharedData("bandai1")}, Temp(name), options, &stats);
  EXPECT_TRUE(s.ok()) << s.message();
  return stats;
}

TEST(SearchSharedData, PrunedSearchMatchesBruteForceOnBandai) {
  MOCAPDB_REQUIRE_SHARED_DATA("bandai1");
  BakeBandai1("search_bandai1.mocapdb");
  const auto db = OpenDb(Temp("search_bandai1.mocapdb"), size_t{256} << 20);
  ASSERT_NE(db, nullptr);
  Searcher searcher(*db);
  // 1-second windows of three clips: the subsequence case, against all 174 clips.
  for (uint32_t c : {0u, 60u, 150u}) {
    Query q;
    ASSERT_TRUE(PrepareQuery(*db, c, {30, 60}, &q).ok());
    SearchOptions o;
    o.method = SearchMethod::kNoFilter;
    o.top_k = 5;
    o.dtw_step = 2;
    std::vector<SearchHit> hits;
    SearchStats st;
    ASSERT_TRUE(searcher.Search(q, o, &hits, &st).ok());
    ExpectSameHits(hits, Reference(*db, q, o));
    EXPECT_EQ(hits[0].clip, c);  // not left out: the window's own clip, where it came from
    EXPECT_EQ(hits[0].start_frame, 30u);
    // The bounds did the work: most windows never reached a full DTW.
    EXPECT_LT(st.dtw.completed * 10, st.dtw.windows);
  }
}

// What a matcher's lookups search: the feature curves held in memory, skipping candidates by
// their stored bounds. The same hits as decoding each candidate, and as the brute force, for
// 1-second windows (the matcher's query) with and without the clip they came from.
TEST(SearchSharedData, CurvesInMemoryUseTheStoredBoundsWithTheSameHits) {
  MOCAPDB_REQUIRE_SHARED_DATA("bandai1");
  BakeBandai1("search_bandai1_curves.mocapdb");
  const auto db = OpenDb(Temp("search_bandai1_curves.mocapdb"), size_t{256} << 20);
  ASSERT_NE(db, nullptr);
  FeatureStore curves;
  ASSERT_TRUE(FeatureStore::Build(*db, &curves).ok());
  Searcher decoding(*db), with_curves(*db, nullptr, &curves);
  uint32_t bounded = 0;
  for (uint32_t c = 0; c < db->clips().size(); c += 17) {
    Query q;
    const uint32_t first = db->clips()[c].frame_count / 2;
    ASSERT_TRUE(PrepareQuery(*db, c, {first, first + 31}, &q).ok());
    for (const int exclude : {-1, int(c)}) {
      SearchOptions o;
      o.top_k = 1 + c % 5;
      o.exclude_clip = exclude;
      std::vector<SearchHit> want, got;
      SearchStats st;
      ASSERT_TRUE(decoding.Search(q, o, &want, &st).ok());
      ASSERT_TRUE(with_curves.Search(q, o, &got, &st).ok());
      ExpectSameHits(got, want);
      bounded += st.clips_bounded;
      o.method = SearchMethod::kNoFilter;  // every clip: the brute force's top 1
      o.top_k = 1;
      ASSERT_TRUE(with_curves.Search(q, o, &got, &st).ok());
      ExpectSameHits(got, Reference(*db, q, o));
    }
  }
  EXPECT_GT(bounded, 0u);  // the bounds were used, and skipped candidates
}

// Long takes (bandai2-normal clips joined 10 at a time, about 40 s each) and 1-second queries:
// the search matches each take in parts and decodes less, with the hits of whole takes and of
// the brute force.
TEST(SearchSharedData, LongClipsAreMatchedInPartsWithTheWholeClipsHits) {
  MOCAPDB_REQUIRE_SHARED_DATA("bandai2-normal");
  std::vector<std::string> files;
  ASSERT_TRUE(importers::FindMotionFiles(testing::SharedData("bandai2-normal"), &files).ok());
  ASSERT_GE(files.size(), 60u);
  files.resize(60);
  const std::string dir = Temp("search_takes");
  std::filesystem::remove_all(dir);
  size_t written = 0;
  ASSERT_TRUE(baker::WriteJoinedTakes(files, 10, dir, &written).ok());
  ASSERT_EQ(written, 6u);
  baker::BakeStats stats;
  ASSERT_TRUE(baker::Bake({dir}, Temp("search_takes.mocapdb"), {}, &stats).ok());
  const auto db = OpenDb(Temp("search_takes.mocapdb"));
  ASSERT_NE(db, nullptr);
  ASSERT_EQ(db->clips().size(), 6u);
  Searcher searcher(*db);
  SearchOptions proposed, exact;
  proposed.top_k = exact.top_k = 3;
  exact.group_threshold = exact.clip_threshold = 0;  // every take a candidate: the bounds alone
  for (uint32_t c : {0u, 2u, 5u}) {
    Query q;
    ASSERT_TRUE(PrepareQuery(*db, c, {400, 430}, &q).ok());
    for (SearchOptions o : {proposed, exact}) {
      std::vector<SearchHit> parts, whole;
      SearchStats in_parts, at_once;
      db->ClearCache();
      const uint64_t before = db->stats().values_decoded;
      ASSERT_TRUE(searcher.Search(q, o, &parts, &in_parts).ok());
      const uint64_t decoded_in_parts = db->stats().values_decoded - before;
      o.decode_parts = false;
      db->ClearCache();
      ASSERT_TRUE(searcher.Search(q, o, &whole, &at_once).ok());
      const uint64_t decoded_whole = db->stats().values_decoded - before - decoded_in_parts;
      ExpectSameHits(parts, whole);
      ASSERT_FALSE(parts.empty());
      EXPECT_EQ(parts[0].clip, c);  // the window's own take, where it came from
      EXPECT_EQ(parts[0].start_frame, 400u);
      EXPECT_GT(in_parts.clips_partial, 0u);
      EXPECT_EQ(at_once.clips_partial, 0u);
      EXPECT_EQ(in_parts.clips_matched, at_once.clips_matched);
      // The third best of six takes leaves much of each take to match: less than 4/5 decoded
      // (about 3/5 to 3/4 measured).
      EXPECT_LT(decoded_in_parts * 5, decoded_whole * 4) << "query " << c;
    }
    std::vector<SearchHit> hits;
    SearchStats st;
    ASSERT_TRUE(searcher.Search(q, exact, &hits, &st).ok());
    ExpectSameHits(hits, Reference(*db, q, exact));
  }
}

TEST(SearchSharedData, StoredBoundsAreBelowEveryClipsCostAndSkipDecoding) {
  MOCAPDB_REQUIRE_SHARED_DATA("bandai1");
  EXPECT_GT(BakeBandai1("search_bandai1_bounds.mocapdb").bound_bytes, 0u);
  const auto db = OpenDb(Temp("search_bandai1_bounds.mocapdb"), size_t{256} << 20);
  ASSERT_NE(db, nullptr);
  ASSERT_EQ(db->bound_period(), ReferenceFrameTime(*db));
  Searcher searcher(*db);
  FeatureBoxes boxes;
  BoxBoundScratch scratch;
  uint64_t bounded = 0, passed = 0;
  for (uint32_t c = 0; c < db->clips().size(); c += 11) {
    Query q;
    ASSERT_TRUE(PrepareQuery(*db, c, {}, &q).ok());
    // Every clip's exact cost (no threshold while fewer than top_k hits are known).
    SearchOptions all;
    all.method = SearchMethod::kNoFilter;
    all.top_k = int(db->clips().size());
    std::vector<SearchHit> hits;
    SearchStats st;
    ASSERT_TRUE(searcher.Search(q, all, &hits, &st).ok());
    for (const SearchHit& h : hits) {
      std::span<const uint8_t> bytes;
      uint32_t samples = 0;
      ASSERT_TRUE(db->FeatureBoundsOf(h.clip, &bytes, &samples));
      ASSERT_TRUE(DecodeFeatureBoxes(bytes, samples, db->bound_segment(), &boxes));
      const double bound = BoxBoundJob{q.features, &boxes, 2, 0.1, &scratch}.Run();
      ASSERT_LE(bound, h.dtw * (1 + 1e-9)) << "query " << c << ", clip " << h.clip;
    }
    // The proposed search with and without them: the same hits, fewer clips decoded.
    SearchOptions o;
    o.top_k = 10;
    o.exclude_clip = int(c);
    std::vector<SearchHit> with, without;
    ASSERT_TRUE(searcher.Search(q, o, &with, &st).ok());
    bounded += st.clips_bounded;
    passed += st.clips_passed;
    o.use_bounds = false;
    ASSERT_TRUE(searcher.Search(q, o, &without, &st).ok());
    ExpectSameHits(with, without);
    o.lb_keogh = true;  // and with LB_Keogh before each window
    ASSERT_TRUE(searcher.Search(q, o, &without, &st).ok());
    ExpectSameHits(with, without);
  }
  EXPECT_GT(bounded * 5, passed);  // more than a fifth of the candidates never decoded
}

// The bounds-only search (thresholds 0: every other clip a candidate) decodes the candidates in
// the order of their banded bounds until one reaches the K-th cost: exactly as many as a
// reference that computes every bound first. A candidate decoded when its bound already reached
// the threshold, or one whose bound was stopped early and then taken as its bound, shows up here.
TEST(SearchSharedData, BoundsDecodeOnlyTheCandidatesBestFirstOrderNeeds) {
  MOCAPDB_REQUIRE_SHARED_DATA("bandai1");
  BakeBandai1("search_bandai1_order.mocapdb");
  const auto db = OpenDb(Temp("search_bandai1_order.mocapdb"), size_t{256} << 20);
  ASSERT_NE(db, nullptr);
  Searcher searcher(*db);
  FeatureBoxes boxes;
  BoxBoundScratch scratch;
  const uint32_t clips = uint32_t(db->clips().size());
  uint64_t bounded = 0;
  for (uint32_t c = 5; c < clips; c += 17) {
    Query q;
    ASSERT_TRUE(PrepareQuery(*db, c, {}, &q).ok());
    SearchOptions all;
    all.method = SearchMethod::kNoFilter;
    all.top_k = int(clips);
    std::vector<SearchHit> hits;
    SearchStats st;
    ASSERT_TRUE(searcher.Search(q, all, &hits, &st).ok());
    std::vector<double> cost(clips, std::numeric_limits<double>::infinity());
    std::vector<SearchHit> others;  // every other clip's hit, best first
    for (const SearchHit& h : hits) {
      cost[h.clip] = h.dtw;
      if (h.clip != c) others.push_back(h);
    }
    // The reference, with the search's bounds (a hair below, as it takes them).
    struct Bounded {
      uint32_t clip;
      double coarse, banded;
    };
    std::vector<Bounded> order;
    for (uint32_t clip = 0; clip < clips; ++clip) {
      if (clip == c) continue;
      std::span<const uint8_t> bytes;
      uint32_t samples = 0;
      ASSERT_TRUE(db->FeatureBoundsOf(clip, &bytes, &samples));
      ASSERT_TRUE(DecodeFeatureBoxes(bytes, samples, db->bound_segment(), &boxes));
      const BoxBoundJob job{q.features, &boxes, 2, 0.1, &scratch};
      const double coarse = job.Coarse() * (1 - 1e-9);
      order.push_back({clip, coarse, std::max(coarse, job.Run() * (1 - 1e-9))});
    }
    const auto by = [](auto key) {
      return [key](const Bounded& a, const Bounded& b) {
        return key(a) != key(b) ? key(a) < key(b) : a.clip < b.clip;
      };
    };
    std::sort(order.begin(), order.end(), by([](const Bounded& b) { return b.banded; }));
    // K = 1 and 3 as well: with few hits, more bounds are stopped early before the K-th cost
    // is known.
    for (const size_t k : {size_t{1}, size_t{3}, size_t{10}}) {
      std::vector<double> best;  // the K lowest costs matched so far
      uint32_t expected = 0;
      for (size_t i = 0; i < order.size() && (best.size() < k || order[i].banded < best.back());
           ++i, ++expected) {
        const double d = cost[order[i].clip];
        best.insert(std::upper_bound(best.begin(), best.end(), d), d);
        if (best.size() > k) best.pop_back();
      }
      SearchOptions o;
      o.group_threshold = o.clip_threshold = 0;
      o.top_k = int(k);
      o.exclude_clip = int(c);
      ASSERT_TRUE(searcher.Search(q, o, &hits, &st).ok());
      ASSERT_EQ(st.clips_passed, clips - 1) << "query " << c;
      EXPECT_EQ(st.clips_matched, expected) << "query " << c << ", K " << k;
      EXPECT_EQ(st.clips_matched + st.clips_bounded, st.clips_passed) << "query " << c;
      // The hits are the brute force's best K.
      ExpectSameHits(hits, std::vector<SearchHit>(
                               others.begin(), others.begin() + long(std::min(k, others.size()))));
      bounded += st.clips_bounded;
    }
  }
  EXPECT_GT(bounded, 0u);
}

}  // namespace
}  // namespace mocapdb::runtime
