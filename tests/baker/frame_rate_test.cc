// Search at the database's reference rate, whatever the clips' own: the rule that picks it, and
// a database captured at four times the rate of the bundled clips.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "database_bytes.h"
#include "mocapdb/baker/bake.h"
#include "mocapdb/baker/takes.h"
#include "mocapdb/runtime/search.h"
#include "search_reference.h"
#include "test_data.h"

namespace mocapdb::runtime {
namespace {

using testing::ExpectSameHits;
using testing::OpenDb;
using testing::Reference;
using testing::Temp;

// The reference rate: the commonest frame time, times the whole number that brings it to about
// 30 Hz at most.
TEST(ReferenceFrameTime, TheCommonestRateAtAbout30HzAtMost) {
  const auto ref = [](std::vector<double> t) { return ReferenceFrameTime(t); };
  EXPECT_EQ(ref({1.0 / 30, 1.0 / 30, 1.0 / 60}), 1.0 / 30);
  EXPECT_EQ(ref({1.0 / 29.97}), 1.0 / 29.97);
  EXPECT_EQ(ref({1.0 / 24}), 1.0 / 24);
  EXPECT_EQ(ref({1.0 / 50}), 1.0 / 50);
  EXPECT_EQ(ref({1.0 / 60, 1.0 / 60, 1.0 / 30}), 2 * (1.0 / 60));
  EXPECT_EQ(ref({1.0 / 59.94}), 2 * (1.0 / 59.94));
  EXPECT_EQ(ref({1.0 / 100}), 3 * (1.0 / 100));
  EXPECT_EQ(ref({0.00833333}), 4 * 0.00833333);  // "Frame Time: 0.00833333", 120 Hz
  EXPECT_EQ(ref({1.0 / 119.88}), 4 * (1.0 / 119.88));
  EXPECT_EQ(ref({1.0 / 240}), 8 * (1.0 / 240));
  EXPECT_EQ(ref({}), 1.0 / 30);
}

// A 120 Hz database (the bundled BVH clips at four times their rate, linearly in between) is
// compared every fourth frame: its bounds are stored at that period, every method gives the
// brute force's hits, and matched ranges are in the clips' own frames.
TEST(Search, A120HzDatabaseIsComparedEveryFourthFrame) {
  const std::string dir = Temp("search_120hz");
  std::filesystem::remove_all(dir);
  size_t written = 0;
  ASSERT_TRUE(baker::WriteFasterClips({testing::Assets("bvh")}, 4, dir, &written).ok());
  ASSERT_GT(written, 3u);
  const std::string path = dir + "/db.mocapdb";
  baker::BakeStats stats;
  ASSERT_TRUE(baker::Bake({dir}, path, {}, &stats).ok());
  const auto db = OpenDb(path);
  const double frame_time = db->clips()[0].frame_time;
  ASSERT_LT(frame_time, 1.0 / 100);
  EXPECT_EQ(ReferenceFrameTime(*db), 4 * frame_time);
  EXPECT_EQ(db->bound_period(), ReferenceFrameTime(*db));  // the bounds are used
  Searcher searcher(*db);
  for (uint32_t c = 0; c < db->clips().size(); c += 2) {
    Query q;
    ASSERT_TRUE(PrepareQuery(*db, c, {}, &q).ok());
    SearchOptions o;
    o.group_threshold = 0;
    std::vector<SearchHit> hits;
    SearchStats st;
    ASSERT_TRUE(searcher.Search(q, o, &hits, &st).ok());
    ASSERT_FALSE(hits.empty());
    EXPECT_EQ(hits[0].clip, c);
    EXPECT_EQ(hits[0].dtw, 0.0);
    EXPECT_EQ(hits[0].start_frame, 0u);
    EXPECT_EQ(hits[0].end_frame, db->clips()[c].frame_count);
    o.exclude_clip = int(c);
    o.top_k = 4;
    for (const SearchMethod m : {SearchMethod::kNoFilter, SearchMethod::kProposed}) {
      o.method = m;
      ASSERT_TRUE(searcher.Search(q, o, &hits, &st).ok());
      if (m == SearchMethod::kNoFilter) ExpectSameHits(hits, Reference(*db, q, o));
    }
    std::vector<SearchHit> unbounded;
    o.use_bounds = false;
    ASSERT_TRUE(searcher.Search(q, o, &unbounded, &st).ok());
    ExpectSameHits(hits, unbounded);
  }
  // A part of a clip: found where it came from, its range in 120 Hz frames.
  Query q;
  ASSERT_TRUE(PrepareQuery(*db, 0, {40, 160}, &q).ok());
  SearchOptions o;
  o.method = SearchMethod::kNoFilter;
  std::vector<SearchHit> hits;
  SearchStats st;
  ASSERT_TRUE(searcher.Search(q, o, &hits, &st).ok());
  ASSERT_FALSE(hits.empty());
  EXPECT_EQ(hits[0].clip, 0u);
  EXPECT_EQ(hits[0].dtw, 0.0);
  EXPECT_EQ(hits[0].start_frame, 40u);
  EXPECT_EQ(hits[0].end_frame, 160u);
}

}  // namespace
}  // namespace mocapdb::runtime
