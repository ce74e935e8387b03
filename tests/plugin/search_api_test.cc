// The C interface's searches: by clip, file and poses, the thread's last search details, and the
// search options of every minor version, against the bundled assets' database.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <filesystem>
#include <thread>
#include <vector>

#include "mocapdb/importers/file_io.h"

#include "mocapdb/mocapdb.h"
#include "plugin_test_support.h"
#include "test_data.h"

namespace {

using mocapdb::plugin_testing::Plugin;

TEST_F(Plugin, SearchByClipFileAndPoses) {
  mocapdb_search_options o;
  mocapdb_default_search_options(&o);
  EXPECT_EQ(o.top_k, 5u);
  EXPECT_EQ(o.group_threshold, 0.2);
  mocapdb_search_hit hits[8];
  uint32_t count = 0;
  mocapdb_search_stats st{};
  ASSERT_EQ(mocapdb_search_clip(db_, clip_, 20, 50, &o, hits, 8, &count, &st), MOCAPDB_OK)
      << mocapdb_last_error();
  ASSERT_GE(count, 1u);
  EXPECT_EQ(hits[0].clip, clip_);
  EXPECT_EQ(hits[0].start_frame, 20u);
  EXPECT_EQ(hits[0].end_frame, 50u);
  EXPECT_GE(st.total_ms, 0.0);
  EXPECT_GE(st.clips_matched, 1u);  // the others were skipped by their stored bounds
  EXPECT_LE(st.clips_matched, st.clips_passed);
  // A file (BVH).
  ASSERT_EQ(mocapdb_search_file(db_, mocapdb::testing::Assets("bvh/kick_002.bvh").c_str(), nullptr,
                                hits, 8, &count, nullptr),
            MOCAPDB_OK)
      << mocapdb_last_error();
  ASSERT_GE(count, 1u);
  EXPECT_EQ(hits[0].clip, clip_);
  EXPECT_EQ(hits[0].dtw, 0.0);
  // The caller's poses: one second of the clip, sampled at 60 Hz.
  std::vector<mocapdb_transform> poses;
  for (int f = 0; f <= 60; ++f) {
    const auto p = Pose(0.5 + f / 60.0);
    poses.insert(poses.end(), p.begin(), p.end());
  }
  ASSERT_EQ(mocapdb_search_poses(db_, info_.skeleton, poses.data(), joints_, 61, 1.0 / 60, &o, hits,
                                 8, &count, nullptr),
            MOCAPDB_OK)
      << mocapdb_last_error();
  ASSERT_GE(count, 1u);
  EXPECT_EQ(hits[0].clip, clip_);
  EXPECT_NEAR(double(hits[0].start_frame), 0.5 / info_.frame_time, 2.0);
  // No DTW: EigenDis only, dtw is NaN.
  o.method = MOCAPDB_METHOD_NODTW;
  ASSERT_EQ(mocapdb_search_clip(db_, clip_, 0, 0, &o, hits, 8, &count, nullptr), MOCAPDB_OK);
  EXPECT_TRUE(std::isnan(hits[0].dtw));
  o.method = MOCAPDB_METHOD_NOFILTER;
  o.exclude_clip = int32_t(clip_);
  ASSERT_EQ(mocapdb_search_clip(db_, clip_, 0, 0, &o, hits, 8, &count, nullptr), MOCAPDB_OK);
  for (uint32_t i = 0; i < count; ++i) EXPECT_NE(hits[i].clip, clip_);
  // Errors: a buffer too small says how many there are; bad options, ranges, files, poses.
  EXPECT_EQ(mocapdb_search_clip(db_, clip_, 0, 0, &o, hits, 1, &count, nullptr),
            MOCAPDB_ERROR_BUFFER_TOO_SMALL);
  EXPECT_EQ(count, 5u);
  mocapdb_search_options bad = o;
  bad.struct_size = 4;
  EXPECT_EQ(mocapdb_search_clip(db_, clip_, 0, 0, &bad, hits, 8, &count, nullptr),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  bad = o;
  bad.top_k = 0;
  EXPECT_EQ(mocapdb_search_clip(db_, clip_, 0, 0, &bad, hits, 8, &count, nullptr),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_search_clip(db_, clip_, 30, 30, &o, hits, 8, &count, nullptr),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(mocapdb_last_error()).find("empty frame range"), std::string::npos);
  EXPECT_EQ(mocapdb_search_clip(db_, 99, 0, 0, &o, hits, 8, &count, nullptr),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_search_clip(nullptr, 0, 0, 0, &o, hits, 8, &count, nullptr),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_search_clip(db_, 0, 0, 0, &o, hits, 8, nullptr, nullptr),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_search_file(db_, "/nonexistent.bvh", &o, hits, 8, &count, nullptr),
            MOCAPDB_ERROR_IO);
  EXPECT_EQ(mocapdb_search_file(db_, nullptr, &o, hits, 8, &count, nullptr),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_search_poses(db_, info_.skeleton, poses.data(), joints_ - 1, 61, 1.0 / 60, &o,
                                 hits, 8, &count, nullptr),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_search_poses(db_, info_.skeleton, poses.data(), joints_, 1, 1.0 / 60, &o, hits,
                                 8, &count, nullptr),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_search_poses(db_, info_.skeleton, poses.data(), joints_, 61, 0, &o, hits, 8,
                                 &count, nullptr),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_search_poses(db_, 7, poses.data(), joints_, 61, 1.0 / 60, &o, hits, 8, &count,
                                 nullptr),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  poses[size_t(joints_) * 12].rotation[2] = NAN;  // pose 12's root
  EXPECT_EQ(mocapdb_search_poses(db_, info_.skeleton, poses.data(), joints_, 61, 1.0 / 60, &o, hits,
                                 8, &count, nullptr),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(mocapdb_last_error()).find("pose 12: matcher: the pose's features are not"),
            std::string::npos)
      << mocapdb_last_error();
}

namespace {
// The hits of one search, as comparable values.
std::vector<std::tuple<uint32_t, double, uint32_t, uint32_t>> Hits(const mocapdb_search_hit* h,
                                                                   uint32_t count) {
  std::vector<std::tuple<uint32_t, double, uint32_t, uint32_t>> out;
  for (uint32_t i = 0; i < count; ++i) {
    out.emplace_back(h[i].clip, h[i].dtw, h[i].start_frame, h[i].end_frame);
  }
  return out;
}
}  // namespace

// API 0.5's fields reach the search, and a struct from an older header (shorter struct_size, its
// padding anything) gets their defaults.
TEST_F(Plugin, LastSearchDetailsGiveEveryStepOfTheThreadsLastSearch) {
  const auto details = [] {
    mocapdb_search_details d;
    std::memset(&d, 0xAB, sizeof d);
    d.struct_size = sizeof d;
    EXPECT_EQ(mocapdb_last_search_details(&d), MOCAPDB_OK) << mocapdb_last_error();
    return d;
  };
  std::thread([&] {  // a thread that has not searched: zeros
    const mocapdb_search_details d = details();
    EXPECT_EQ(d.struct_size, sizeof d);
    EXPECT_EQ(d.clips_passed, 0u);
    EXPECT_EQ(d.total_ms, 0.0);
  })
      .join();
  // Every clip a candidate, one hit: most are skipped by their bounds.
  mocapdb_search_options o;
  mocapdb_default_search_options(&o);
  o.group_threshold = 0, o.clip_threshold = 0, o.top_k = 1;
  mocapdb_search_hit hits[4];
  uint32_t count = 0;
  mocapdb_search_stats st{};
  ASSERT_EQ(mocapdb_search_clip(db_, clip_, 20, 50, &o, hits, 4, &count, &st), MOCAPDB_OK)
      << mocapdb_last_error();
  mocapdb_search_details d = details();
  EXPECT_EQ(d.groups, st.groups);
  EXPECT_EQ(d.groups_passed, st.groups_passed);
  EXPECT_EQ(d.clips_passed, st.clips_passed);
  EXPECT_EQ(d.clips_matched, st.clips_matched);
  EXPECT_EQ(d.total_ms, st.total_ms);
  EXPECT_EQ(d.decode_ms, st.decode_ms);
  EXPECT_EQ(d.dtw_ms, st.dtw_ms);
  EXPECT_EQ(d.group_filter_ms, st.group_filter_ms);
  EXPECT_EQ(d.clip_filter_ms, st.clip_filter_ms);
  EXPECT_GE(d.clips_scored, d.clips_passed);
  EXPECT_GT(d.clips_bounded, 0u);
  EXPECT_EQ(d.clips_matched + d.clips_bounded, d.clips_passed);
  EXPECT_EQ(d.clips_partial, 0u);  // no clip of the assets is much longer than the query
  EXPECT_GT(d.bounds_ms, 0.0);
  EXPECT_GT(d.features_ms, 0.0);
  EXPECT_LE(d.bounds_ms + d.decode_ms + d.features_ms + d.dtw_ms, d.total_ms + 1e-9);
  // Another thread's search leaves this thread's details alone.
  std::thread([&] {
    mocapdb_search_hit there[8];
    uint32_t n = 0;
    mocapdb_search_stats st2{};
    ASSERT_EQ(mocapdb_search_clip(db_, clip_, 0, 0, nullptr, there, 8, &n, &st2), MOCAPDB_OK);
    EXPECT_EQ(details().total_ms, st2.total_ms);
  }).join();
  EXPECT_EQ(details().total_ms, d.total_ms);
  EXPECT_EQ(details().clips_bounded, d.clips_bounded);
  // A search whose hits do not fit still ran; one that failed leaves zeros.
  o.top_k = 3;
  EXPECT_EQ(mocapdb_search_clip(db_, clip_, 20, 50, &o, hits, 1, &count, nullptr),
            MOCAPDB_ERROR_BUFFER_TOO_SMALL);
  EXPECT_GT(details().clips_matched, 0u);
  EXPECT_EQ(mocapdb_search_clip(db_, 1u << 30, 0, 0, &o, hits, 4, &count, nullptr),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(details().clips_passed, 0u);
  EXPECT_EQ(details().total_ms, 0.0);
  // A host built against an older header: only its struct is written.
  ASSERT_EQ(mocapdb_search_clip(db_, clip_, 20, 50, &o, hits, 4, &count, nullptr), MOCAPDB_OK);
  mocapdb_search_details old;
  std::memset(&old, 0xAB, sizeof old);
  old.struct_size = uint32_t(offsetof(mocapdb_search_details, clips_scored));
  ASSERT_EQ(mocapdb_last_search_details(&old), MOCAPDB_OK);
  EXPECT_EQ(old.groups_passed, details().groups_passed);
  EXPECT_EQ(old.clips_scored, 0xABABABABu);
  old.struct_size = 4;
  EXPECT_EQ(mocapdb_last_search_details(&old), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_last_search_details(nullptr), MOCAPDB_ERROR_INVALID_ARGUMENT);
}

TEST_F(Plugin, SearchOptionsOfMinor5AndOfOlderHeaders) {
  mocapdb_search_options o;
  mocapdb_default_search_options(&o);
  EXPECT_EQ(o.max_candidates, 0u);
  EXPECT_EQ(o.dtw_step, 2u);
  EXPECT_EQ(o.flags, 0u);
  o.exclude_clip = int32_t(clip_);
  o.clip_threshold = 0;  // every clip a candidate, so that the cap and the bounds show
  o.group_threshold = 0;
  mocapdb_search_hit hits[8];
  uint32_t count = 0;
  mocapdb_search_stats st{};
  auto search = [&](const mocapdb_search_options& options) {
    count = 0;
    st = {};
    return mocapdb_search_clip(db_, clip_, 0, 0, &options, hits, 8, &count, &st);
  };
  ASSERT_EQ(search(o), MOCAPDB_OK) << mocapdb_last_error();
  const auto base = Hits(hits, count);
  const mocapdb_search_stats base_stats = st;
  ASSERT_GE(base_stats.clips_passed, 3u);
  ASSERT_LT(base_stats.clips_matched, base_stats.clips_passed);  // the bounds skip some

  mocapdb_search_options x = o;
  x.max_candidates = 1;
  ASSERT_EQ(search(x), MOCAPDB_OK) << mocapdb_last_error();
  EXPECT_EQ(count, 1u);
  EXPECT_EQ(st.clips_matched, 1u);
  x = o;
  x.flags = MOCAPDB_SEARCH_NO_BOUNDS;
  ASSERT_EQ(search(x), MOCAPDB_OK) << mocapdb_last_error();
  EXPECT_EQ(st.clips_matched, st.clips_passed);
  EXPECT_EQ(Hits(hits, count), base);
  for (uint32_t flags : {MOCAPDB_SEARCH_WHOLE_CANDIDATES, MOCAPDB_SEARCH_LB_KEOGH}) {
    x.flags = flags;
    ASSERT_EQ(search(x), MOCAPDB_OK) << mocapdb_last_error();
    EXPECT_EQ(Hits(hits, count), base) << flags;
  }
  x = o;
  x.dtw_step = 1;  // every frame compared: other costs
  ASSERT_EQ(search(x), MOCAPDB_OK) << mocapdb_last_error();
  ASSERT_GE(count, 1u);
  EXPECT_NE(Hits(hits, count), base);

  // A struct from a minor-4 header: as long as the fields it has (the x86-64 sizeof, padding
  // included, or just past exclude_clip), whatever lies beyond is not read.
  for (uint32_t size : {48u, uint32_t(offsetof(mocapdb_search_options, reserved))}) {
    x = o;
    x.struct_size = size;
    x.reserved = 0xdeadbeef, x.max_candidates = 1, x.dtw_step = 0, x.flags = 0xff;
    ASSERT_EQ(search(x), MOCAPDB_OK) << size << ": " << mocapdb_last_error();
    EXPECT_EQ(Hits(hits, count), base) << size;
    EXPECT_EQ(st.clips_matched, base_stats.clips_matched) << size;
  }
  // Bad values of the new fields.
  for (int bad = 0; bad < 4; ++bad) {
    x = o;
    if (bad == 0) x.reserved = 1;
    if (bad == 1) x.dtw_step = 0;
    if (bad == 2) x.dtw_step = 65;
    if (bad == 3) x.flags = 8;
    EXPECT_EQ(search(x), MOCAPDB_ERROR_INVALID_ARGUMENT) << bad;
    EXPECT_NE(std::string(mocapdb_last_error()).find("bad options"), std::string::npos);
  }

  // The matcher's options end with the search options, so an older header makes both shorter.
  mocapdb_matcher_options mo;
  mocapdb_default_matcher_options(&mo);
  mo.skeleton = info_.skeleton;
  mo.search.struct_size = 48;
  mo.struct_size = uint32_t(offsetof(mocapdb_matcher_options, search)) + 48;
  mocapdb_matcher* m = nullptr;
  ASSERT_EQ(mocapdb_matcher_create(db_, &mo, &m), MOCAPDB_OK) << mocapdb_last_error();
  EXPECT_EQ(mocapdb_matcher_destroy(m), MOCAPDB_OK);
  m = nullptr;
  mo.search.struct_size = sizeof(mocapdb_search_options);  // more than the struct holds
  EXPECT_EQ(mocapdb_matcher_create(db_, &mo, &m), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(m, nullptr);
}

// API 0.9's cost caps: exactly the uncapped hits below them, and ignored in an older header's
// struct (shorter struct_size), whatever lies there.
TEST_F(Plugin, SearchOptionsCostCapsOfMinor9) {
  mocapdb_search_options o;
  mocapdb_default_search_options(&o);
  EXPECT_EQ(o.max_cost, INFINITY);
  EXPECT_EQ(o.cost_factor, 0.0);
  o.exclude_clip = int32_t(clip_);
  o.clip_threshold = 0;
  o.group_threshold = 0;
  o.top_k = 8;
  mocapdb_search_hit hits[8];
  uint32_t count = 0;
  auto search = [&](const mocapdb_search_options& options) {
    count = 0;
    return mocapdb_search_clip(db_, clip_, 0, 0, &options, hits, 8, &count, nullptr);
  };
  ASSERT_EQ(search(o), MOCAPDB_OK) << mocapdb_last_error();
  const auto base = Hits(hits, count);
  ASSERT_GE(base.size(), 4u);
  const double best = std::get<1>(base[0]);
  const auto below = [&](double max_cost, double factor) {
    std::vector<std::tuple<uint32_t, double, uint32_t, uint32_t>> kept;
    for (const auto& h : base) {
      if (std::get<1>(h) < max_cost && (factor == 0 || std::get<1>(h) <= factor * best)) {
        kept.push_back(h);
      }
    }
    return kept;
  };
  for (const auto& [max_cost, factor] :
       {std::pair{std::get<1>(base[2]), 0.0}, std::pair{double(INFINITY), 1.2},
        std::pair{std::get<1>(base[3]), 2.0}}) {
    mocapdb_search_options x = o;
    x.max_cost = max_cost;
    x.cost_factor = factor;
    ASSERT_EQ(search(x), MOCAPDB_OK) << mocapdb_last_error();
    EXPECT_EQ(Hits(hits, count), below(max_cost, factor)) << max_cost << " " << factor;
  }
  mocapdb_search_options x = o;
  x.max_cost = std::get<1>(base[1]);
  ASSERT_EQ(search(x), MOCAPDB_OK);
  EXPECT_EQ(Hits(hits, count), below(x.max_cost, 0));  // not the one costing what the cap is
  EXPECT_LT(count, 2u);
  // A minor-5 struct: the caps' bytes are not read.
  x.cost_factor = -7;
  x.struct_size = uint32_t(offsetof(mocapdb_search_options, flags) + sizeof(uint32_t));
  ASSERT_EQ(search(x), MOCAPDB_OK) << mocapdb_last_error();
  EXPECT_EQ(Hits(hits, count), base);
  for (const auto& [max_cost, factor] :
       {std::pair{0.0, 0.0}, std::pair{-1.0, 0.0}, std::pair{double(NAN), 0.0},
        std::pair{double(INFINITY), 0.5}, std::pair{double(INFINITY), -1.0},
        std::pair{double(INFINITY), double(INFINITY)}, std::pair{double(INFINITY), double(NAN)}}) {
    x = o;
    x.max_cost = max_cost;
    x.cost_factor = factor;
    EXPECT_EQ(search(x), MOCAPDB_ERROR_INVALID_ARGUMENT) << max_cost << " " << factor;
    EXPECT_NE(std::string(mocapdb_last_error()).find("cost caps"), std::string::npos);
  }
}

// API 0.11's eligible clips: a search among one label's clips finds what the unrestricted
// ranking has first among them, with every method; an older header's struct is not read there,
// and a mask of the wrong size, or one in a matcher's options, is refused.
TEST_F(Plugin, SearchOptionsEligibleClipsOfMinor11) {
  uint32_t clips = 0;
  ASSERT_EQ(mocapdb_clip_count(db_, &clips), MOCAPDB_OK);
  std::vector<uint8_t> walks(clips, 0);
  for (uint32_t c = 0; c < clips; ++c) {
    mocapdb_clip_info ci{};
    ASSERT_EQ(mocapdb_get_clip_info(db_, c, &ci), MOCAPDB_OK);
    for (uint32_t l = 0; l < ci.label_count; ++l) {
      walks[c] |= std::strcmp(ci.labels[l].key, "content") == 0 &&
                  std::strcmp(ci.labels[l].value, "walk") == 0;
    }
  }
  ASSERT_GE(std::count(walks.begin(), walks.end(), 1), 4);
  ASSERT_EQ(walks[clip_], 0);  // the query, a kick, is not among them
  std::vector<mocapdb_search_hit> hits(clips);
  uint32_t count = 0;
  auto search = [&](const mocapdb_search_options& options) {
    count = 0;
    return mocapdb_search_clip(db_, clip_, 0, 0, &options, hits.data(), clips, &count, nullptr);
  };
  // Clip, score and frames: NODTW's dtw is NaN, which compares unequal to itself.
  auto ranked = [&] {
    std::vector<std::tuple<uint32_t, double, uint32_t, uint32_t>> out;
    for (uint32_t i = 0; i < count; ++i) {
      out.emplace_back(hits[i].clip, hits[i].score, hits[i].start_frame, hits[i].end_frame);
    }
    return out;
  };
  for (const mocapdb_method method :
       {MOCAPDB_METHOD_PROPOSED, MOCAPDB_METHOD_NOFILTER, MOCAPDB_METHOD_NODTW}) {
    mocapdb_search_options o;
    mocapdb_default_search_options(&o);
    EXPECT_EQ(o.eligible, nullptr);
    o.method = method;
    o.top_k = clips;
    ASSERT_EQ(search(o), MOCAPDB_OK) << mocapdb_last_error();
    auto first = ranked();
    std::erase_if(first, [&](const auto& h) { return walks[std::get<0>(h)] == 0; });
    ASSERT_GE(first.size(), 2u) << method;
    first.resize(2);
    o.top_k = 2;
    o.eligible = walks.data();
    o.eligible_count = clips;
    ASSERT_EQ(search(o), MOCAPDB_OK) << mocapdb_last_error();
    EXPECT_EQ(ranked(), first) << method;
  }
  mocapdb_search_options o;
  mocapdb_default_search_options(&o);
  ASSERT_EQ(search(o), MOCAPDB_OK);
  const auto base = Hits(hits.data(), count);
  EXPECT_EQ(std::get<0>(base[0]), clip_);
  // A minor-9 struct: whatever lies where the mask would be is not read.
  mocapdb_search_options x = o;
  x.eligible = reinterpret_cast<const uint8_t*>(&x);  // NOLINT: an address never read
  x.eligible_count = 3;
  x.struct_size = uint32_t(offsetof(mocapdb_search_options, cost_factor) + sizeof(double));
  ASSERT_EQ(search(x), MOCAPDB_OK) << mocapdb_last_error();
  EXPECT_EQ(Hits(hits.data(), count), base);
  // The wrong size, or a count without a mask.
  for (const auto& [mask, n] : {std::pair{walks.data(), clips - 1}, std::pair{walks.data(), 0u},
                                std::pair{static_cast<uint8_t*>(nullptr), clips}}) {
    x = o;
    x.eligible = mask;
    x.eligible_count = n;
    EXPECT_EQ(search(x), MOCAPDB_ERROR_INVALID_ARGUMENT) << n;
    EXPECT_NE(std::string(mocapdb_last_error()).find("eligible"), std::string::npos)
        << mocapdb_last_error();
  }
  // No clip eligible: no hits, not an error.
  const std::vector<uint8_t> none(clips, 0);
  x = o;
  x.eligible = none.data();
  x.eligible_count = clips;
  ASSERT_EQ(search(x), MOCAPDB_OK) << mocapdb_last_error();
  EXPECT_EQ(count, 0u);
  // A matcher would keep the caller's pointer: refused, with what to use instead.
  mocapdb_matcher_options mo = DefaultMatcherOptions();
  mo.skeleton = info_.skeleton;
  mo.search.eligible = walks.data();
  mo.search.eligible_count = clips;
  mocapdb_matcher* m = nullptr;
  EXPECT_EQ(mocapdb_matcher_create(db_, &mo, &m), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(mocapdb_last_error()).find("matcher_set_eligible"), std::string::npos);
  EXPECT_EQ(m, nullptr);
}

// A clip whose skeleton has no hands, feet and head (a two-bone prop, stored unindexed) plays
// like any clip, but searches from it, a matcher on its skeleton and its root motion are errors,
// not crashes.
TEST(PluginUnindexed, PlaysButIsNeverSearched) {
  const std::string dir = mocapdb::plugin_testing::Temp("plugin_unindexed");
  std::filesystem::create_directories(dir);
  std::string bvh =
      "HIERARCHY\nROOT box\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n"
      " JOINT lid\n {\n  OFFSET 0 1 0\n  CHANNELS 1 Zrotation\n  End Site\n  {\n   OFFSET 0 0 1"
      "\n  }\n }\n}\nMOTION\nFrames: 30\nFrame Time: 0.0333333\n";
  for (int f = 0; f < 30; ++f) bvh += std::to_string(f) + " 0 0 " + std::to_string(f * 3) + "\n";
  ASSERT_TRUE(mocapdb::importers::WriteFileAtomic(dir + "/prop.bvh", bvh).ok());
  mocapdb::baker::BakeStats stats;
  const std::string path = dir + "/db.mocapdb";
  ASSERT_TRUE(
      mocapdb::baker::Bake({dir + "/prop.bvh", mocapdb::testing::Assets("bvh/walk_001.bvh")}, path,
                           {}, &stats)
          .ok());
  mocapdb_database* db = nullptr;
  ASSERT_EQ(mocapdb_open(path.c_str(), nullptr, &db), MOCAPDB_OK) << mocapdb_last_error();
  uint32_t prop = 0;
  ASSERT_EQ(mocapdb_find_clip(db, "prop", &prop), MOCAPDB_OK);
  mocapdb_clip_info info{};
  ASSERT_EQ(mocapdb_get_clip_info(db, prop, &info), MOCAPDB_OK);
  mocapdb_feature_joints joints{};
  ASSERT_EQ(mocapdb_get_feature_joints(db, info.skeleton, &joints), MOCAPDB_OK);
  for (const int32_t j : joints.joints) EXPECT_EQ(j, -1);
  EXPECT_EQ(joints.leg_length, 0.0f);
  uint32_t joint_count = 0;
  ASSERT_EQ(mocapdb_joint_count(db, info.skeleton, &joint_count), MOCAPDB_OK);
  ASSERT_EQ(joint_count, 3u);  // box, lid and the lid's end site
  mocapdb_transform pose[3];
  ASSERT_EQ(mocapdb_sample_clip(db, prop, 0.5, pose, 3), MOCAPDB_OK) << mocapdb_last_error();
  EXPECT_NEAR(pose[0].translation[0], 15.0f, 1e-3f);

  mocapdb_search_hit hits[4];
  uint32_t count = 0;
  EXPECT_EQ(mocapdb_search_clip(db, prop, 0, 0, nullptr, hits, 4, &count, nullptr),
            MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::strstr(mocapdb_last_error(), "has no motion index"), nullptr)
      << mocapdb_last_error();
  const mocapdb_transform poses[6] = {pose[0], pose[1], pose[2], pose[0], pose[1], pose[2]};
  EXPECT_NE(mocapdb_search_poses(db, info.skeleton, poses, 3, 2, 1.0 / 30, nullptr, hits, 4, &count,
                                 nullptr),
            MOCAPDB_OK);
  EXPECT_NE(std::strstr(mocapdb_last_error(), "has no feature joints"), nullptr)
      << mocapdb_last_error();
  mocapdb_matcher_options mo;
  mocapdb_default_matcher_options(&mo);
  mo.skeleton = info.skeleton;
  mocapdb_matcher* m = nullptr;
  EXPECT_EQ(mocapdb_matcher_create(db, &mo, &m), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(m, nullptr);
  // Nor has it root motion: no pelvis and hips to stand on.
  mocapdb_root_motion motion{};
  EXPECT_EQ(mocapdb_sample_root_motion(db, prop, 0, 0.5, &motion), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::strstr(mocapdb_last_error(), "has no feature joints"), nullptr)
      << mocapdb_last_error();
  EXPECT_EQ(mocapdb_sample_clip_in_place(db, prop, 0.5, pose, 3), MOCAPDB_ERROR_INVALID_ARGUMENT);
  // The walk beside it is found as ever, and the prop never.
  uint32_t walk = 0;
  ASSERT_EQ(mocapdb_find_clip(db, "walk_001", &walk), MOCAPDB_OK);
  mocapdb_search_options o;
  mocapdb_default_search_options(&o);
  o.method = MOCAPDB_METHOD_NOFILTER;
  ASSERT_EQ(mocapdb_search_clip(db, walk, 0, 0, &o, hits, 4, &count, nullptr), MOCAPDB_OK)
      << mocapdb_last_error();
  ASSERT_EQ(count, 1u);
  EXPECT_EQ(hits[0].clip, walk);
  EXPECT_EQ(mocapdb_close(db), MOCAPDB_OK);
  std::filesystem::remove_all(dir);
}

}  // namespace
