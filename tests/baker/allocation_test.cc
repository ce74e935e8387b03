// A search in steady state allocates nothing (docs/search.md, "Memory"): once a Searcher's
// scratch has grown to the curves it meets and the database's cache holds the clips, searching
// again makes no heap allocation, whatever the method. Counted by replacing the global operator
// new of this test executable (counting only on a thread that asks for it, or on every thread
// for the matcher's worker).

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <new>
#include <span>
#include <thread>
#include <vector>

#include "database_bytes.h"
#include "mocapdb/baker/bake.h"
#include "mocapdb/baker/takes.h"
#include "mocapdb/importers/import.h"
#include "mocapdb/runtime/clip_codec.h"
#include "mocapdb/runtime/matcher.h"
#include "mocapdb/runtime/root_motion.h"
#include "mocapdb/runtime/sampling.h"
#include "mocapdb/runtime/search.h"
#include "search_reference.h"
#include "test_data.h"

namespace {
thread_local bool t_counting = false;
thread_local long t_allocations = 0;
std::atomic<bool> g_counting{false};  // every thread's, for work on threads the code owns
std::atomic<long> g_allocations{0};
}  // namespace

// The replacements pair malloc with free, which GCC cannot tell once it inlines them.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  if (t_counting) ++t_allocations;
  if (g_counting.load(std::memory_order_relaxed)) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  }
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return ::operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace mocapdb::runtime {
namespace {

using testing::OpenDb;
using testing::Temp;

// Heap allocations counted in `counter` while `counting` is set and `f` runs.
template <typename Flag, typename Counter, typename F>
long CountedWhile(Flag& counting, Counter& counter, F&& f) {
  counter = 0;
  counting = true;
  f();
  counting = false;
  return counter;
}
// Heap allocations made by `f` on this thread.
template <typename F>
long AllocationsOf(F&& f) {
  return CountedWhile(t_counting, t_allocations, f);
}
// Heap allocations made by any thread while `f` runs.
template <typename F>
long AllocationsOnAnyThreadOf(F&& f) {
  return CountedWhile(g_counting, g_allocations, f);
}

// The counter itself, or the tests below could not fail. (A new-expression whose result is unused
// may be elided; a call of the operator may not, nor a vector that escapes.)
TEST(Allocations, CountedHere) {
  EXPECT_EQ(AllocationsOf([] { ::operator delete(::operator new(64)); }), 1);
  std::vector<float> escapes;
  EXPECT_EQ(AllocationsOf([&] { escapes.resize(1000); }), 1);
  EXPECT_EQ(AllocationsOf([&] { escapes.resize(500); }), 0);
  // Another thread's allocations count on any thread, not on this one (starting a thread
  // allocates its state here).
  const auto thread_allocating = [](int n) {
    return [n] {
      std::thread([n] {
        for (int i = 0; i < n; ++i) ::operator delete(::operator new(64));
      }).join();
    };
  };
  EXPECT_EQ(AllocationsOnAnyThreadOf(thread_allocating(3)) -
                AllocationsOnAnyThreadOf(thread_allocating(0)),
            3);
  EXPECT_EQ(AllocationsOf(thread_allocating(3)), AllocationsOf(thread_allocating(0)));
}

// The decoder, whole clips and windows, all channels or the lead ones: nothing, from the first
// job on (its memory is the caller's scratch and output).
TEST(Allocations, DecodingFramesAllocatesNothing) {
  for (const char* file : {"bvh/walk_001.bvh", "gltf/walk_004.gltf"}) {
    std::vector<importers::ImportedClip> imported;
    ASSERT_TRUE(importers::ImportFile(testing::Assets(file), {}, &imported).ok());
    std::vector<uint8_t> blob;
    ASSERT_TRUE(EncodeClip(imported[0].clip, {}, &blob).ok());
    CodecInfo info;
    ASSERT_TRUE(ReadCodecInfo(blob, &info).ok());
    std::vector<float> out(size_t{info.frame_count} * info.channel_count);
    std::vector<uint8_t> scratch(info.scratch_bytes);
    const uint32_t window = std::min<uint32_t>(info.frame_count, 30);
    const auto decode = [&] {
      for (const bool lead : {false, true}) {
        ASSERT_TRUE((DecodeFramesJob{blob, 0, info.frame_count, out, scratch, lead}.Run().ok()));
        for (uint32_t first = 0; first + window <= info.frame_count; first += 7) {
          const std::span<float> part(out.data(), size_t{window} * info.channel_count);
          ASSERT_TRUE((DecodeFramesJob{blob, first, window, part, scratch, lead}.Run().ok()));
        }
      }
    };
    EXPECT_EQ(AllocationsOf(decode), 0) << file;
  }
}

// Every clip of a database as a query, whole and by a short part, searched with each method.
void ExpectSteadySearchesAllocateNothing(const Database& db) {
  std::vector<Query> queries;
  for (uint32_t c = 0; c < db.clips().size(); ++c) {
    if (!db.indexed(c)) continue;
    const uint32_t frames = db.clips()[c].frame_count;
    for (const FrameRange range : {FrameRange{}, FrameRange{frames / 3, frames / 3 + 30}}) {
      if (range.end != FrameRange::kAllFrames && range.end > frames) continue;
      queries.emplace_back();
      ASSERT_TRUE(PrepareQuery(db, c, range, &queries.back()).ok());
    }
  }
  ASSERT_FALSE(queries.empty());
  DecodedStore store;
  ASSERT_TRUE(DecodedStore::Load(db, &store).ok());
  for (const SearchMethod method : {SearchMethod::kProposed, SearchMethod::kNoFilter,
                                    SearchMethod::kNoDtw, SearchMethod::kNoCompress}) {
    Searcher searcher(db, method == SearchMethod::kNoCompress ? &store : nullptr);
    SearchOptions options;
    options.method = method;
    std::vector<SearchHit> hits;
    SearchStats stats;
    const auto search_all = [&] {
      for (const Query& q : queries) ASSERT_TRUE(searcher.Search(q, options, &hits, &stats).ok());
    };
    // The first pass grows the scratch (and the cache decodes): counted, as a library's are.
    EXPECT_GT(AllocationsOf(search_all), 0) << SearchMethodName(method);
    EXPECT_EQ(AllocationsOf(search_all), 0) << SearchMethodName(method);
  }
}

TEST(Allocations, SteadyStateSearchesAllocateNothing) {
  const std::string path = Temp("allocations.mocapdb");
  baker::BakeStats stats;
  ASSERT_TRUE(baker::Bake({testing::Assets("")}, path, {}, &stats).ok());
  ExpectSteadySearchesAllocateNothing(*OpenDb(path));
}

// A long take, which a short query matches in parts (the part buffer kept by the searcher).
TEST(Allocations, SteadyStateSearchesOfALongTakeAllocateNothing) {
  const std::string dir = Temp("allocations_take");
  std::filesystem::remove_all(dir);
  size_t written = 0;
  ASSERT_TRUE(baker::WriteJoinedTakes({testing::Assets("bvh")}, 100, dir, &written).ok());
  baker::BakeStats stats;
  ASSERT_TRUE(baker::Bake({dir}, dir + "/take.mocapdb", {}, &stats).ok());
  ExpectSteadySearchesAllocateNothing(*OpenDb(dir + "/take.mocapdb"));
}

// A matcher on the first indexed clip of the bundled assets' database, and that clip played.
class MatchingAllocations : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string path = Temp("allocations_matching.mocapdb");
    baker::BakeStats stats;
    ASSERT_TRUE(baker::Bake({testing::Assets("")}, path, {}, &stats).ok());
    db_ = OpenDb(path);
    ASSERT_TRUE(FeatureStore::Build(*db_, &store_).ok());
    while (clip_ < db_->clips().size() && !db_->indexed(clip_)) ++clip_;
    ASSERT_LT(clip_, db_->clips().size());
    options_.skeleton = db_->clips()[clip_].skeleton;
    others_.assign(db_->clips().size(), 1);
    others_[clip_] = 0;
  }

  std::unique_ptr<Database> db_;
  FeatureStore store_;
  uint32_t clip_ = 0;
  MatcherOptions options_;
  std::vector<uint8_t> others_;  // every clip but the one played
};

// Gameplay: a clip played (SampleClipJob, from the cached blocks; its root motion and in-place
// pose: SampleCharacterFrameJob, RootMotionBetween, MovePose), each pose pushed into a
// matcher, a lookup every fifth frame with the clip and frame playing and one with that clip left
// out (where to go on after it), then the best five candidates, as docs/integration.md describes;
// the first two passes over the clip fill the history, the cache and the search memory, the
// third allocates nothing.
TEST_F(MatchingAllocations, SteadyStatePlaybackAndMatchingAllocateNothing) {
  const uint32_t clip = clip_;
  const DatabaseClip& c = db_->clips()[clip];
  const Database* db = db_.get();
  Matcher matcher(*db, store_, options_);
  ASSERT_TRUE(matcher.Validate().ok());
  const Skeleton& skeleton = db->skeletons()[c.skeleton];
  std::vector<JointTransform> pose(size_t(skeleton.joint_count())), placed(pose.size());
  std::vector<Eigen::Affine3f> globals(pose.size());
  const CharacterFrame reference = ReferenceFrame(db->feature_joints()[c.skeleton].up);
  CharacterFrame before, now;
  double walked = 0;
  MatchResult result;
  std::array<MatchResult, 5> candidates;
  uint64_t found = 0;
  const auto play = [&] {
    for (uint32_t f = 0; f < c.frame_count; ++f) {
      // The character moved by the clip's root motion, its pose played in place.
      ASSERT_TRUE(
          (SampleCharacterFrameJob{db, clip, f * c.frame_time, placed, globals, &now}.Run().ok()));
      walked += RootMotionBetween(before, now).forward;
      before = now;
      MovePose(skeleton, now, reference, placed);
      ASSERT_TRUE((SampleClipJob{db, clip, f * c.frame_time, pose}.Run().ok()));
      ASSERT_TRUE(matcher.PushPose(pose, c.frame_time).ok());
      if (f % 5 != 0 || matcher.pose_count() < 2) continue;
      matcher.SetCurrent(int(clip), int64_t(f));
      ASSERT_TRUE(matcher.Lookup(&result).ok());
      found += result.found;
      // Where to go on after it: the clip left out, no clip playing (the stored bounds used).
      matcher.SetEligible(others_);
      matcher.SetCurrent(-1);
      ASSERT_TRUE(matcher.Lookup(&result).ok());
      found += result.found;
      matcher.SetEligible({});
      // The best few, to choose among by where each goes.
      size_t count = 0;
      ASSERT_TRUE(matcher.LookupCandidates(candidates, &count).ok());
      found += count;
    }
  };
  EXPECT_GT(AllocationsOf(play), 0);
  play();
  EXPECT_EQ(AllocationsOf(play), 0);
  EXPECT_GT(found, 0u);    // the lookups searched
  EXPECT_NE(walked, 0.0);  // and the character moved
  // What the matcher refuses before any work (or any allocation on its worker): more candidates
  // than a lookup returns, a cost factor that would cut even the best.
  std::array<MatchResult, Matcher::kMaxCandidates + 1> many;
  size_t count = 0;
  EXPECT_FALSE(matcher.LookupCandidates(many, &count).ok());
  EXPECT_FALSE(matcher.LookupCandidates(candidates, &count, 0.5).ok());
  EXPECT_FALSE(matcher.RequestLookup(Matcher::kMaxCandidates + 1).ok());
  EXPECT_FALSE(matcher.RequestLookup(0).ok());
  EXPECT_TRUE(matcher.RequestLookup(Matcher::kMaxCandidates).ok());
}

// The same lookups on the matcher's worker (RequestLookup, then Poll until it has finished),
// counted on every thread: the worker's memory (its query, the request's eligible clips, its
// search and results) grows over the first two passes to the largest request, five candidates
// with the clip played left out on every other lookup, and then stays.
TEST_F(MatchingAllocations, SteadyStateLookupsOnTheWorkerAllocateNothing) {
  const DatabaseClip& c = db_->clips()[clip_];
  Matcher matcher(*db_, store_, options_);
  ASSERT_TRUE(matcher.Validate().ok());
  std::vector<JointTransform> pose(size_t(db_->skeletons()[c.skeleton].joint_count()));
  std::array<MatchResult, 5> candidates;
  MatchResult result;
  uint64_t sequence = 0, lookups = 0, found = 0;
  const auto play = [&] {
    for (uint32_t f = 0; f < c.frame_count; ++f) {
      ASSERT_TRUE((SampleClipJob{db_.get(), clip_, f * c.frame_time, pose}.Run().ok()));
      ASSERT_TRUE(matcher.PushPose(pose, c.frame_time).ok());
      if (f % 5 != 0 || matcher.pose_count() < 2) continue;
      const bool elsewhere = f % 10 == 0;  // where to go on after the clip
      matcher.SetCurrent(elsewhere ? -1 : int(clip_), elsewhere ? -1 : int64_t(f));
      matcher.SetEligible(elsewhere ? std::span<const uint8_t>(others_)
                                    : std::span<const uint8_t>());
      ASSERT_TRUE(matcher.RequestLookup(elsewhere ? candidates.size() : 1).ok());
      do {  // a lookup that found nothing has a new sequence too
        std::this_thread::yield();
        ASSERT_TRUE(matcher.Poll(&result).ok());
      } while (result.sequence == sequence);
      sequence = result.sequence;
      size_t count = 0;
      ASSERT_TRUE(matcher.PollCandidates(candidates, &count).ok());
      EXPECT_LE(count, elsewhere ? candidates.size() : 1);
      found += count;
      ++lookups;
    }
  };
  EXPECT_GT(AllocationsOnAnyThreadOf(play), 0);  // the worker's thread and memory
  play();
  const uint64_t warm = lookups;
  EXPECT_EQ(AllocationsOnAnyThreadOf(play), 0);
  EXPECT_EQ(sequence, lookups);  // every request answered, one at a time
  EXPECT_GT(lookups, warm);
  EXPECT_GT(found, lookups);  // some lookups returned several candidates
}

}  // namespace
}  // namespace mocapdb::runtime
