// A database baked on x86-64 Linux, opened, decoded, searched and matched wherever the runtime
// runs: the runtime's tests are also built for 64-bit ARM (scripts/test_aarch64.sh) and Windows
// (scripts/test_windows.sh), where no baker is built, so the database is committed:
// tests/data/runtime/four_clips.mocapdb, four bundled BVH clips. Their decoded values are checked
// against the text of the BVH files themselves, bit for bit.
// After a change of the database format, bake it again from the repository's root with
// `build/baker/mocapdb bake tests/data/runtime/four_clips.mocapdb assets/bvh/walk_001.bvh
// assets/bvh/run_001.bvh assets/bvh/kick_001.bvh assets/bvh/wave_001.bvh --labels
// assets/labels.csv` and say why in the commit.

#include <gtest/gtest.h>

#include <charconv>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "mocapdb/runtime/database.h"
#include "mocapdb/runtime/matcher.h"
#include "mocapdb/runtime/sampling.h"
#include "mocapdb/runtime/search.h"
#include "test_data.h"

namespace mocapdb::runtime {
namespace {

const std::string& DatabasePath() {
  static const std::string path = testing::TestData("runtime/four_clips.mocapdb");
  return path;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The values of a BVH file's MOTION section, frame after frame, as float32: what the importer
// reads and the codec must give back exactly (the numbers here are plain decimals).
std::vector<float> BvhMotion(const std::string& path) {
  const std::string text = ReadText(path);
  size_t at = text.find("Frame Time:");
  EXPECT_NE(at, std::string::npos) << path;
  at = text.find('\n', at);
  std::vector<float> values;
  const char* p = text.data() + at;
  const char* end = text.data() + text.size();
  while (p < end) {
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n')) ++p;
    if (p == end) break;
    float v = 0;
    const auto [next, ec] = std::from_chars(p, end, v);
    EXPECT_EQ(ec, std::errc()) << path << " at byte " << (p - text.data());
    if (ec != std::errc()) break;
    values.push_back(v);
    p = next;
  }
  return values;
}

bool SameBits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

std::unique_ptr<Database> OpenFile() {
  std::unique_ptr<Database> db;
  const Status s = Database::Open(DatabasePath(), {}, &db);
  EXPECT_TRUE(s.ok()) << s.message();
  return db;
}

TEST(DatabasePortability, ClipsDecodeToTheBitsOfTheirBvhText) {
  const auto db = OpenFile();
  ASSERT_NE(db, nullptr);
  ASSERT_EQ(db->clips().size(), 4u);
  EXPECT_TRUE(db->VerifySections().ok());
  // The same database from memory, decoded in place.
  const std::string bytes = ReadText(DatabasePath());
  std::unique_ptr<Database> in_memory;
  ASSERT_TRUE(
      Database::Open(MemorySource({reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()},
                                  "four_clips"),
                     {}, &in_memory)
          .ok());
  for (uint32_t c = 0; c < db->clips().size(); ++c) {
    const DatabaseClip& clip = db->clips()[c];
    SCOPED_TRACE(clip.name);
    const std::string* content = FindLabel(clip.labels, "content");
    ASSERT_NE(content, nullptr);
    EXPECT_EQ(clip.name.rfind(*content + "_", 0), 0u);  // walk_001 is a walk
    const std::vector<float> want = BvhMotion(testing::Assets("bvh/" + clip.name + ".bvh"));
    ASSERT_EQ(want.size(),
              size_t(clip.frame_count) * size_t(db->skeletons()[clip.skeleton].channel_count()));
    std::shared_ptr<const std::vector<float>> got, got_in_memory;
    ASSERT_TRUE(db->DecodedClip(c, &got).ok());
    ASSERT_TRUE(in_memory->DecodedClip(c, &got_in_memory).ok());
    EXPECT_TRUE(SameBits(*got, want));
    EXPECT_TRUE(SameBits(*got_in_memory, want));
  }
}

// Each clip finds itself first, at cost 0, with every method; a query made from its values (a
// caller's frames on the database's skeleton) has the hits of the query made from the database.
TEST(DatabasePortability, EveryClipFindsItselfFirst) {
  const auto db = OpenFile();
  ASSERT_NE(db, nullptr);
  Searcher searcher(*db);
  std::vector<SearchHit> hits, again;
  SearchStats stats;
  for (uint32_t c = 0; c < db->clips().size(); ++c) {
    SCOPED_TRACE(db->clips()[c].name);
    Query query;
    ASSERT_TRUE(PrepareQuery(*db, c, {}, &query).ok());
    for (const SearchMethod method :
         {SearchMethod::kProposed, SearchMethod::kNoFilter, SearchMethod::kNoDtw}) {
      SearchOptions o;
      o.method = method;
      o.top_k = 4;
      ASSERT_TRUE(searcher.Search(query, o, &hits, &stats).ok());
      ASSERT_FALSE(hits.empty());
      EXPECT_EQ(hits[0].clip, c);
      if (method != SearchMethod::kNoDtw) {
        EXPECT_EQ(hits[0].dtw, 0.0);
      }
    }
    // The query from the clip's values, as a caller's frames on the database's skeleton.
    const DatabaseClip& clip = db->clips()[c];
    std::shared_ptr<const std::vector<float>> values;
    ASSERT_TRUE(db->DecodedClip(c, &values).ok());
    Query from_values;
    ASSERT_TRUE(PrepareQuery(db->skeletons()[clip.skeleton], db->feature_joints()[clip.skeleton],
                             *values, clip.frame_time, {}, db->parameters(), &from_values)
                    .ok());
    SearchOptions o;
    o.top_k = 4;
    ASSERT_TRUE(searcher.Search(query, o, &hits, &stats).ok());
    ASSERT_TRUE(searcher.Search(from_values, o, &again, &stats).ok());
    ASSERT_EQ(hits.size(), again.size());
    for (size_t i = 0; i < hits.size(); ++i) {
      EXPECT_EQ(hits[i].clip, again[i].clip);
      EXPECT_EQ(hits[i].dtw, again[i].dtw);
    }
  }
}

// A clip played into a matcher, lookups on the calling thread and on the matcher's worker
// thread: both find the clip being played, at the frame playing.
TEST(DatabasePortability, AMatcherFindsTheClipPlayingHereAndOnItsWorker) {
  const auto db = OpenFile();
  ASSERT_NE(db, nullptr);
  FeatureStore store;
  ASSERT_TRUE(FeatureStore::Build(*db, &store).ok());
  const uint32_t clip = 0;
  const DatabaseClip& c = db->clips()[clip];
  MatcherOptions options;
  options.skeleton = c.skeleton;
  Matcher matcher(*db, store, options);
  ASSERT_TRUE(matcher.Validate().ok());
  std::vector<JointTransform> pose(size_t(db->skeletons()[c.skeleton].joint_count()));
  uint32_t here = 0, worker = 0, lookups = 0;
  for (uint32_t f = 0; f < c.frame_count; ++f) {
    ASSERT_TRUE((SampleClipJob{db.get(), clip, f * c.frame_time, pose}.Run().ok()));
    ASSERT_TRUE(matcher.PushPose(pose, f == 0 ? 0.0 : c.frame_time).ok());
    if (f < 30 || f % 10 != 0) continue;  // a window's worth of history first
    ++lookups;
    MatchResult result;
    ASSERT_TRUE(matcher.Lookup(&result).ok());
    here += result.found && result.clip == clip && result.frame == f;
    ASSERT_TRUE(matcher.RequestLookup().ok());
    MatchResult polled;  // the worker's, once it has finished the lookup asked for
    do {
      std::this_thread::yield();
      ASSERT_TRUE(matcher.Poll(&polled).ok());
    } while (polled.sequence <= result.sequence);
    worker += polled.found && polled.clip == clip && polled.frame == f;
  }
  ASSERT_GT(lookups, 0u);
  EXPECT_EQ(here, lookups);
  EXPECT_EQ(worker, lookups);
}

}  // namespace
}  // namespace mocapdb::runtime
