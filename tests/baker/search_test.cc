// The three-step search on baked databases: each step's effect, the subsequence match, exactness
// against a brute-force DTW over every clip and window, the methods, errors and concurrency.

#include "mocapdb/runtime/search.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <thread>

#include "database_bytes.h"
#include "mocapdb/baker/bake.h"
#include "mocapdb/baker/takes.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/import.h"
#include "mocapdb/runtime/database_format.h"
#include "search_reference.h"
#include "test_data.h"

namespace mocapdb::runtime {
namespace {

using testing::Temp;

using testing::Content;
using testing::ExpectSameHits;
using testing::OpenDb;
using testing::Reference;

class AssetsSearch : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    path_ = Temp("search_assets.mocapdb");
    baker::BakeStats stats;
    const Status s = baker::Bake({testing::Assets("")}, path_, {}, &stats);
    ASSERT_TRUE(s.ok()) << s.message();
  }
  static inline std::string path_;
};

TEST_F(AssetsSearch, AClipFindsItselfFirstWithScoreOneAndCostZero) {
  const auto db = OpenDb(path_);
  Searcher searcher(*db);
  for (uint32_t c = 0; c < db->clips().size(); ++c) {
    Query q;
    ASSERT_TRUE(PrepareQuery(*db, c, {}, &q).ok());
    // The query's index is computed as the baker computed the clip's.
    EXPECT_NEAR(EigenDis(q.index, db->clip_indexes()[c]), 1.0, 1e-6);
    std::vector<SearchHit> hits;
    SearchStats st;
    SearchOptions o;
    o.group_threshold = 0;  // every group: the clip's own centre may score low
    ASSERT_TRUE(searcher.Search(q, o, &hits, &st).ok());
    ASSERT_FALSE(hits.empty());
    EXPECT_EQ(hits[0].clip, c) << db->clips()[c].name;
    EXPECT_EQ(hits[0].dtw, 0.0);
    EXPECT_EQ(hits[0].start_frame, 0u);
    EXPECT_EQ(hits[0].end_frame, db->clips()[c].frame_count);
  }
}

TEST_F(AssetsSearch, AShortQueryFindsThePartOfTheClipItCameFrom) {
  const auto db = OpenDb(path_);
  Searcher searcher(*db);
  const uint32_t clip = uint32_t(db->FindClip("wave_002"));  // 30 Hz, the reference rate
  for (int step : {1, 2}) {
    Query q;
    ASSERT_TRUE(PrepareQuery(*db, clip, {40, 70}, &q).ok());
    EXPECT_EQ(q.frame_count(), 30u);
    SearchOptions o;
    o.method = SearchMethod::kNoFilter;
    o.dtw_step = step;
    std::vector<SearchHit> hits;
    SearchStats st;
    ASSERT_TRUE(searcher.Search(q, o, &hits, &st).ok());
    ASSERT_FALSE(hits.empty());
    EXPECT_EQ(hits[0].clip, clip);
    EXPECT_EQ(hits[0].dtw, 0.0);
    EXPECT_EQ(hits[0].start_frame, 40u);
    EXPECT_EQ(hits[0].end_frame, 70u);  // as long as the query
  }
}

// A short part of a long clip (the bundled BVH clips joined into one take) is prepared from the
// restart blocks that hold it, as the search matches such a clip in parts: the same query, bit
// for bit, as from the whole clip's values, for far fewer decoded values. A part that is not
// short against its clip decodes the clip whole, through the cache, which the search then reuses.
TEST(PrepareQuery, APartOfALongClipIsDecodedFromItsBlocks) {
  const std::string dir = Temp("prepare_take");
  std::filesystem::remove_all(dir);
  size_t written = 0;
  ASSERT_TRUE(baker::WriteJoinedTakes({testing::Assets("bvh")}, 100, dir, &written).ok());
  ASSERT_GE(written, 1u);
  baker::BakeStats stats;
  ASSERT_TRUE(baker::Bake({dir}, dir + "/take.mocapdb", {}, &stats).ok());
  const auto db = OpenDb(dir + "/take.mocapdb");
  uint32_t clip = 0;
  for (uint32_t c = 0; c < db->clips().size(); ++c) {
    if (db->clips()[c].frame_count > db->clips()[clip].frame_count) clip = c;
  }
  const DatabaseClip& c = db->clips()[clip];
  ASSERT_GE(c.frame_count, 16u * 61);
  std::shared_ptr<const std::vector<float>> whole;
  ASSERT_TRUE(db->DecodedFeatureChannels(clip, &whole).ok());
  const uint32_t skeleton = c.skeleton;
  const uint32_t n = c.frame_count;
  for (const FrameRange range :
       {FrameRange{0, 30}, FrameRange{37, 97}, FrameRange{n - 61, n}, FrameRange{0, n - 1}}) {
    Query expected, part;
    ASSERT_TRUE(PrepareQuery(db->skeletons()[skeleton], db->feature_joints()[skeleton], *whole,
                             c.frame_time, range, db->parameters(), &expected)
                    .ok());
    db->ClearCache();
    const uint64_t before = db->stats().values_decoded;
    ASSERT_TRUE(PrepareQuery(*db, clip, range, &part).ok());
    const uint64_t decoded = db->stats().values_decoded - before;
    const bool short_part = (range.end - range.begin) * Searcher::kPartsFrom <= n;
    if (short_part) {
      EXPECT_LT(decoded, whole->size() / 8) << range.begin;
    } else {
      EXPECT_EQ(db->stats().cache_entries, 1u);  // the whole clip, for the search
    }
    ASSERT_EQ(part.features.size(), expected.features.size());
    EXPECT_EQ(std::memcmp(part.features.data(), expected.features.data(),
                          expected.features.size() * sizeof(float)),
              0);
    EXPECT_EQ(part.index.eigenvalues, expected.index.eigenvalues);
    EXPECT_EQ(part.index.eigenvectors, expected.index.eigenvectors);
    EXPECT_EQ(part.frame_time, expected.frame_time);
  }
  // Past the end, empty and one frame: the same errors as for any range.
  Query q;
  EXPECT_NE(PrepareQuery(*db, clip, {100, n + 1}, &q).message().find("ends past"),
            std::string::npos);
  EXPECT_NE(PrepareQuery(*db, clip, {50, 50}, &q).message().find("empty frame range"),
            std::string::npos);
  EXPECT_NE(PrepareQuery(*db, clip, {50, 51}, &q).message().find("at least 2 frames"),
            std::string::npos);
}

TEST_F(AssetsSearch, EveryMethodAgreesWithTheBruteForceReference) {
  const auto db = OpenDb(path_);
  DecodedStore store;
  ASSERT_TRUE(DecodedStore::Load(*db, &store).ok());
  EXPECT_GT(store.bytes(), 0u);
  Searcher searcher(*db, &store);
  FeatureStore curves;  // what a matcher searches: feature curves held in memory
  ASSERT_TRUE(FeatureStore::Build(*db, &curves).ok());
  Searcher with_curves(*db, nullptr, &curves);
  for (uint32_t c = 0; c < db->clips().size(); c += 3) {
    Query q;
    ASSERT_TRUE(PrepareQuery(*db, c, {}, &q).ok());
    SearchOptions o;
    o.exclude_clip = int(c);
    o.top_k = 6;
    o.dtw_step = 1 + int(c % 2);
    std::vector<SearchHit> hits, again;
    SearchStats st;
    o.method = SearchMethod::kNoFilter;
    ASSERT_TRUE(searcher.Search(q, o, &hits, &st).ok());
    EXPECT_EQ(st.clips_matched, db->clips().size() - 1);
    ExpectSameHits(hits, Reference(*db, q, o));
    for (const SearchHit& h : hits) EXPECT_NE(h.clip, c);  // left out

    // Proposed: the reference over the clips that pass both filters, and nothing else.
    o.method = SearchMethod::kProposed;
    ASSERT_TRUE(searcher.Search(q, o, &hits, &st).ok());
    for (const SearchHit& h : hits) {
      EXPECT_GE(h.score, o.clip_threshold);
      EXPECT_GE(EigenDis(q.index, db->groups()[db->clips()[h.clip].group].center),
                o.group_threshold);
    }
    EXPECT_LE(st.clips_passed, st.clips_scored);
    EXPECT_EQ(st.clips_matched + st.clips_bounded, st.clips_passed);
    // The stored bounds only skip work: without them every candidate is decoded, same hits.
    o.use_bounds = false;
    ASSERT_TRUE(searcher.Search(q, o, &again, &st).ok());
    EXPECT_EQ(st.clips_bounded, 0u);
    EXPECT_EQ(st.clips_matched, st.clips_passed);
    ExpectSameHits(again, hits);
    o.use_bounds = true;
    // LB_Keogh before each window's DTW only prunes: the same hits.
    o.lb_keogh = true;
    ASSERT_TRUE(searcher.Search(q, o, &again, &st).ok());
    ExpectSameHits(again, hits);
    o.lb_keogh = false;
    // Curves held in memory, with the stored bounds and without: the same hits.
    for (const bool bounds : {true, false}) {
      o.use_bounds = bounds;
      ASSERT_TRUE(with_curves.Search(q, o, &again, &st).ok());
      ExpectSameHits(again, hits);
      EXPECT_EQ(st.clips_matched + st.clips_bounded, st.clips_passed);
    }
    // Caps on the cost (a matcher's candidates): exactly the uncapped hits below them, with
    // every method that matches, from decoded clips and from curves in memory, and with a clip
    // playing matched first with its bias (the matcher's setting).
    for (const SearchMethod method : {SearchMethod::kNoFilter, SearchMethod::kProposed}) {
      for (Searcher* s : {&searcher, &with_curves}) {
        for (const int first : {-1, int((c + 1) % db->clips().size())}) {
          SearchOptions full = o;
          full.method = method;
          full.first_clip = first;
          full.first_clip_factor = 0.9;
          std::vector<SearchHit> all;
          ASSERT_TRUE(s->Search(q, full, &all, &st).ok());
          if (all.size() < 2) continue;
          for (const auto& [factor, cap] :
               {std::pair{1.5, std::numeric_limits<double>::infinity()}, std::pair{0.0, all[1].dtw},
                std::pair{3.0, all[all.size() - 1].dtw}}) {
            SearchOptions capped = full;
            capped.cost_factor = factor;
            capped.max_cost = cap;
            std::vector<SearchHit> expected;
            for (const SearchHit& h : all) {
              if (h.dtw < cap && (factor == 0 || h.dtw <= factor * all[0].dtw)) {
                expected.push_back(h);
              }
            }
            ASSERT_TRUE(s->Search(q, capped, &again, &st).ok());
            ExpectSameHits(again, expected);
          }
        }
      }
    }
    // No compression: the same answer from clips held in memory.
    o.method = SearchMethod::kNoCompress;
    ASSERT_TRUE(searcher.Search(q, o, &again, &st).ok());
    ExpectSameHits(again, hits);
    // No DTW: the filtered clips by EigenDis, best first, no decoding.
    o.method = SearchMethod::kNoDtw;
    ASSERT_TRUE(searcher.Search(q, o, &again, &st).ok());
    EXPECT_EQ(st.clips_matched, 0u);
    for (size_t i = 0; i < again.size(); ++i) {
      EXPECT_TRUE(std::isnan(again[i].dtw));
      if (i > 0) {
        EXPECT_GE(again[i - 1].score, again[i].score);
      }
    }
  }
}

TEST_F(AssetsSearch, FiltersThresholdsAndEligibilityLimitTheCandidates) {
  const auto db = OpenDb(path_);
  Searcher searcher(*db);
  Query q;
  ASSERT_TRUE(PrepareQuery(*db, uint32_t(db->FindClip("walk_001")), {}, &q).ok());
  std::vector<SearchHit> hits;
  SearchStats st;
  SearchOptions o;
  o.group_threshold = 1.01;  // no group can pass
  ASSERT_TRUE(searcher.Search(q, o, &hits, &st).ok());
  EXPECT_EQ(st.groups, db->groups().size());
  EXPECT_EQ(st.groups_passed, 0u);
  EXPECT_EQ(st.clips_passed, 0u);
  EXPECT_TRUE(hits.empty());
  o.group_threshold = 0, o.clip_threshold = 1.01;  // every group, no clip
  ASSERT_TRUE(searcher.Search(q, o, &hits, &st).ok());
  EXPECT_EQ(st.groups_passed, db->groups().size());
  EXPECT_EQ(st.clips_scored, db->clips().size());
  EXPECT_EQ(st.clips_passed, 0u);
  o.clip_threshold = 0, o.max_candidates = 3;
  ASSERT_TRUE(searcher.Search(q, o, &hits, &st).ok());
  EXPECT_EQ(st.clips_matched, 3u);
  // Only wave clips are eligible: only wave clips come back.
  std::vector<uint8_t> eligible(db->clips().size());
  for (size_t c = 0; c < eligible.size(); ++c) eligible[c] = Content(db->clips()[c]) == "wave";
  o.max_candidates = 0;
  o.eligible = eligible;
  o.top_k = 10;
  ASSERT_TRUE(searcher.Search(q, o, &hits, &st).ok());
  EXPECT_EQ(hits.size(), 4u);
  for (const SearchHit& h : hits) EXPECT_EQ(Content(db->clips()[h.clip]), "wave");
}

TEST_F(AssetsSearch, BadQueriesAndOptionsAreClearErrors) {
  const auto db = OpenDb(path_);
  Searcher searcher(*db);
  Query q;
  const auto message = [](const Status& s) { return s.ok() ? std::string("ok") : s.message(); };
  EXPECT_NE(message(PrepareQuery(*db, 0, {5, 5}, &q)).find("empty frame range 5:5"),
            std::string::npos);
  EXPECT_NE(message(PrepareQuery(*db, 0, {0, 100000}, &q)).find("ends past"), std::string::npos);
  EXPECT_NE(message(PrepareQuery(*db, 0, {3, 4}, &q)).find("at least 2 frames"), std::string::npos);
  EXPECT_FALSE(PrepareQuery(*db, 999, {}, &q).ok());
  ASSERT_TRUE(PrepareQuery(*db, 0, {}, &q).ok());
  std::vector<SearchHit> hits;
  SearchStats st;
  SearchOptions o;
  o.top_k = 0;
  EXPECT_NE(message(searcher.Search(q, o, &hits, &st)).find("top K"), std::string::npos);
  o.top_k = 5;
  std::vector<uint8_t> wrong(3, 1);
  o.eligible = wrong;
  EXPECT_NE(message(searcher.Search(q, o, &hits, &st)).find("mask"), std::string::npos);
  o.eligible = {};
  for (const double cap : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    o.max_cost = cap;
    EXPECT_NE(message(searcher.Search(q, o, &hits, &st)).find("cost cap"), std::string::npos);
  }
  o.max_cost = std::numeric_limits<double>::infinity();
  for (const double factor : {-1.0, 0.5, std::numeric_limits<double>::infinity()}) {
    o.cost_factor = factor;
    EXPECT_NE(message(searcher.Search(q, o, &hits, &st)).find("cost factor"), std::string::npos);
  }
  o.cost_factor = 0;
  o.method = SearchMethod::kNoCompress;
  EXPECT_NE(message(searcher.Search(q, o, &hits, &st)).find("DecodedStore"), std::string::npos);
  Query empty;
  o.method = SearchMethod::kProposed;
  EXPECT_FALSE(searcher.Search(empty, o, &hits, &st).ok());
  // A query skeleton whose values do not fit.
  const Skeleton& sk = db->skeletons()[0];
  std::vector<float> odd(sk.channel_count() * 3 + 1);
  EXPECT_NE(
      message(PrepareQuery(sk, db->feature_joints()[0], odd, 1.0 / 30, {}, db->parameters(), &q))
          .find("whole frames"),
      std::string::npos);
  // Frames far apart against the database's reference rate: an error, not billions of samples
  // (found by fuzzing a database whose reference period was far below a clip's frame time).
  std::vector<float> still(sk.channel_count() * 3, 0.0f);
  Status s = PrepareQuery(sk, db->feature_joints()[0], still, 1e6, {}, db->parameters(), &q);
  if (s.ok()) s = searcher.Search(q, o, &hits, &st);
  EXPECT_NE(message(s).find("exceed the limit"), std::string::npos) << message(s);
  // Few frames, each over 64 periods long: an error too, not millions of samples of three frames
  // that DTW would compare for hours; at 64 periods, searched.
  const double reference = ReferenceFrameTime(*db);
  for (const double periods : {64.0, 64.5, 1e5}) {
    s = PrepareQuery(sk, db->feature_joints()[0], still, periods * reference, {}, db->parameters(),
                     &q);
    if (s.ok()) s = searcher.Search(q, o, &hits, &st);
    EXPECT_EQ(s.ok(), periods == 64.0) << periods << ": " << message(s);
    if (!s.ok()) {
      EXPECT_NE(message(s).find("64 samples a frame"), std::string::npos) << message(s);
    }
  }
  // Frames 2^-32 of the reference period apart: sample 1 lies past every frame number. It must not
  // wrap round onto frame 0 again (a resampling loop that never ended, found by fuzzing a
  // database whose clip had such a frame time): the three frames are one sample, frame 0.
  EXPECT_EQ(SampleFrame(1, reference, reference / 4294967296.0), UINT32_MAX);
  EXPECT_EQ(SampleFrame(7, 1.0, 0.0), 7u);  // no frame time: every frame a sample
  std::vector<float> curve;
  ASSERT_TRUE(ResampleCurve(std::vector<float>(3 * kFeatureDims, 1.0f), reference / 4294967296.0,
                            reference, &curve)
                  .ok());
  EXPECT_EQ(curve.size(), kFeatureDims);
  ASSERT_TRUE(PrepareQuery(sk, db->feature_joints()[0], still, reference / 4294967296.0, {},
                           db->parameters(), &q)
                  .ok());
  s = searcher.Search(q, o, &hits, &st);
  EXPECT_TRUE(s.ok()) << message(s);
  // A query that is not finite (a glTF clip can hold any float): an error naming its frame with
  // every method, not windows that quietly drop out.
  ASSERT_TRUE(PrepareQuery(*db, 0, {}, &q).ok());
  for (const float bad : {std::numeric_limits<float>::quiet_NaN(), -HUGE_VALF}) {
    for (const SearchMethod method :
         {SearchMethod::kProposed, SearchMethod::kNoFilter, SearchMethod::kNoDtw}) {
      Query damaged = q;
      damaged.features[7 * kFeatureDims + 4] = bad;
      o.method = method;
      EXPECT_NE(message(searcher.Search(damaged, o, &hits, &st)).find("not finite at its frame 7"),
                std::string::npos)
          << SearchMethodName(method);
      EXPECT_TRUE(hits.empty());
      damaged = q;
      damaged.index.eigenvectors[3] = bad;
      EXPECT_NE(message(searcher.Search(damaged, o, &hits, &st)).find("index is not finite"),
                std::string::npos);
    }
  }
  // From a motion's values: a NaN in the root's first channel at frame 1.
  std::vector<float> moving(sk.channel_count() * 3, 0.0f);
  moving[sk.channel_count()] = std::numeric_limits<float>::quiet_NaN();
  o.method = SearchMethod::kProposed;
  s = PrepareQuery(sk, db->feature_joints()[0], moving, reference, {}, db->parameters(), &q);
  if (s.ok()) s = searcher.Search(q, o, &hits, &st);
  EXPECT_NE(message(s).find("not finite at its frame 1"), std::string::npos) << message(s);
}

TEST(Search, ADamagedClipFailsTheSearchWithAClearError) {
  const std::string path = Temp("search_damaged.mocapdb");
  baker::BakeStats stats;
  ASSERT_TRUE(baker::Bake({testing::Assets("bvh")}, path, {}, &stats).ok());
  std::string bytes;
  ASSERT_TRUE(importers::ReadFile(path, 1u << 30, &bytes).ok());
  auto db = OpenDb(path);
  Query q;
  ASSERT_TRUE(PrepareQuery(*db, 0, {}, &q).ok());
  ASSERT_NE(db->FindSection(dbformat::kData), nullptr);
  const DatabaseSection data = *db->FindSection(dbformat::kData);
  const DatabaseClip victim = db->clips()[5];
  db.reset();
  bytes[data.offset + victim.data_offset + victim.data_size / 2] ^= 0x10;
  ASSERT_TRUE(importers::WriteFileAtomic(path, bytes).ok());
  db = OpenDb(path);  // the index is intact: opening works
  Searcher searcher(*db);
  SearchOptions o;
  o.method = SearchMethod::kNoFilter;
  std::vector<SearchHit> hits;
  SearchStats st;
  const Status s = searcher.Search(q, o, &hits, &st);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("damaged"), std::string::npos) << s.message();
}

TEST_F(AssetsSearch, ManyThreadsSearchOneDatabaseWithTheSingleThreadAnswers) {
  const auto db = OpenDb(path_, 200000);  // a small cache: clips are evicted while others search
  // Every clip whole, and six frames of it: a short query, so that long clips are matched in
  // parts (each thread's own buffers, the database's checked clip data shared).
  const uint32_t clips = uint32_t(db->clips().size());
  std::vector<Query> queries(2 * clips);
  std::vector<std::vector<SearchHit>> want(queries.size());
  SearchOptions o;
  o.group_threshold = 0.1;
  Searcher single(*db);
  uint32_t partial = 0;
  for (uint32_t q = 0; q < queries.size(); ++q) {
    const FrameRange range = q < clips ? FrameRange{} : FrameRange{10, 16};
    ASSERT_TRUE(PrepareQuery(*db, q % clips, range, &queries[q]).ok());
    SearchStats st;
    ASSERT_TRUE(single.Search(queries[q], o, &want[q], &st).ok());
    partial += st.clips_partial;
  }
  EXPECT_GT(partial, 0u);
  std::atomic<int> mismatches{0}, failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      Searcher searcher(*db);  // one per thread; the database is shared
      std::vector<SearchHit> hits;
      SearchStats st;
      for (int round = 0; round < 3; ++round) {
        for (size_t c = size_t(t); c < queries.size(); c += 2) {
          if (!searcher.Search(queries[c], o, &hits, &st).ok()) ++failures;
          if (hits.size() != want[c].size()) {
            ++mismatches;
            continue;
          }
          for (size_t i = 0; i < hits.size(); ++i) {
            if (hits[i].clip != want[c][i].clip || hits[i].dtw != want[c][i].dtw) ++mismatches;
          }
        }
      }
    });
  }
  for (std::thread& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(mismatches.load(), 0);
  EXPECT_LE(db->cache_bytes_in_use(), 200000u);
}

}  // namespace
}  // namespace mocapdb::runtime
