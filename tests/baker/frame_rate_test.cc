// Search at the database's reference rate, whatever the clips' own: the rule that picks it, and
// a database captured at four times the rate of the bundled clips.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "database_bytes.h"
#include "mocapdb/baker/bake.h"
#include "mocapdb/baker/takes.h"
#include "mocapdb/importers/bvh.h"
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

// A 120 Hz database (the bundled BVH clips at four times their rate, rotations by slerp in between)
// is compared every fourth frame: its bounds are stored at that period, every method gives the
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

// The rotation of a joint's Euler channels (degrees, ZXY as the file below lists them).
Eigen::Quaterniond ZxyRotation(const float* v) {
  constexpr double r = M_PI / 180;
  return Eigen::AngleAxisd(v[0] * r, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(v[1] * r, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(v[2] * r, Eigen::Vector3d::UnitY());
}

// A faster clip keeps the source frames bit for bit and turns each joint between them as a
// rotation: a channel that wraps past 180 degrees goes the short way, and an Euler flip (the same
// rotation written as x + 180, 180 - y, z + 180) does not swing the joint at all.
TEST(FasterClips, RotationsGoTheShortWay) {
  const std::string dir = Temp("faster_rotations"), out = dir + "/out";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir + "/turns.bvh");
    f << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n"
         "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
         "  End Site\n  {\n    OFFSET 0 10 0\n  }\n}\nMOTION\nFrames: 3\nFrame Time: 0.0333333\n"
         "0 90 0 170 10 -20\n"
         "4 90 0 -170 10 -20\n"  // Zrotation wraps
         "8 90 0 10 170 160\n";  // the rotation of (-170, 10, -20) written the other way
  }
  size_t written = 0;
  ASSERT_TRUE(baker::WriteFasterClips({dir + "/turns.bvh"}, 4, out, &written).ok());
  ASSERT_EQ(written, 1u);
  Clip source, faster;
  ASSERT_TRUE(importers::ReadBvhFile(dir + "/turns.bvh", &source).ok());
  ASSERT_TRUE(importers::ReadBvhFile(out + "/turns.bvh", &faster).ok());
  ASSERT_EQ(faster.frame_count, 9);
  EXPECT_NEAR(faster.frame_time, 0.0333333 / 4, 1e-9);
  for (int f = 0; f < 3; ++f) {
    for (int c = 0; c < 6; ++c) EXPECT_EQ(faster.frame(4 * f)[c], source.frame(f)[c]);
  }
  for (int f = 1; f < 8; ++f) {
    const float* v = faster.frame(f).data();
    EXPECT_NEAR(v[0], f, 1e-4);  // translations linearly
    const int a = f / 4;
    const double w = (f % 4) / 4.0;
    const Eigen::Quaterniond expected = ZxyRotation(source.frame(a).data() + 3)
                                            .slerp(w, ZxyRotation(source.frame(a + 1).data() + 3));
    EXPECT_NEAR(ZxyRotation(v + 3).angularDistance(expected), 0, 1e-5) << "frame " << f;
  }
  // Angle by angle the wrap would have passed through 0, and the flip through (-80, 90, 70).
  EXPECT_NEAR(faster.frame(2)[3], 180, 1e-4);
}

}  // namespace
}  // namespace mocapdb::runtime
