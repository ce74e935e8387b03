// The C interface's databases: opening from a path, from memory and through the engine's reader,
// what each failure is reported as, the counters, and a damaged clip.

#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "mocapdb/baker/bake.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/mocapdb.h"
#include "mocapdb/runtime/database.h"
#include "mocapdb/runtime/database_format.h"
#include "plugin_test_support.h"
#include "test_data.h"

namespace {

using mocapdb::plugin_testing::AssetsDb;
using mocapdb::plugin_testing::Temp;

TEST(PluginApi, OpenRejectsMissingForeignAndDamagedFiles) {
  mocapdb_database* db = nullptr;
  EXPECT_EQ(mocapdb_open(nullptr, nullptr, &db), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_open("x", nullptr, nullptr), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_open("/nonexistent/x.mocapdb", nullptr, &db), MOCAPDB_ERROR_IO);
  EXPECT_EQ(mocapdb_open(mocapdb::testing::Assets("bvh/walk_001.bvh").c_str(), nullptr, &db),
            MOCAPDB_ERROR_DAMAGED);
  std::string bytes;
  ASSERT_TRUE(mocapdb::importers::ReadFile(AssetsDb(), 1 << 30, &bytes).ok());
  bytes.resize(bytes.size() / 2);
  ASSERT_TRUE(mocapdb::importers::WriteFileAtomic(Temp("half.mocapdb"), bytes).ok());
  EXPECT_EQ(mocapdb_open(Temp("half.mocapdb").c_str(), nullptr, &db), MOCAPDB_ERROR_DAMAGED);
  EXPECT_NE(std::string(mocapdb_last_error()).find("half.mocapdb"), std::string::npos);
  EXPECT_EQ(db, nullptr);
}

// The engine's reader for the tests: a buffer, a count of reads and releases, and a read from
// which on every read fails.
struct TestReader {
  std::string bytes;
  std::atomic<int> reads{0}, releases{0};
  int fail_from = -1;  // the read (0-based) from which on reads fail; -1: never
  static int Read(void* user, uint64_t offset, uint64_t count, void* out) {
    auto* r = static_cast<TestReader*>(user);
    const int n = r->reads++;
    if (r->fail_from >= 0 && n >= r->fail_from) return 5;
    if (offset > r->bytes.size() || count > r->bytes.size() - offset) return 7;  // never asked
    std::memcpy(out, r->bytes.data() + offset, count);
    return 0;
  }
  static void Release(void* user) { ++static_cast<TestReader*>(user)->releases; }
  mocapdb_reader Reader() {
    return {uint64_t(bytes.size()), &TestReader::Read, &TestReader::Release, this};
  }
};

// What every way of opening gives: the clip count and names, a pose, and the hits of a search.
std::string Summary(mocapdb_database* db) {
  std::string out;
  uint32_t clips = 0;
  EXPECT_EQ(mocapdb_clip_count(db, &clips), MOCAPDB_OK);
  for (uint32_t c = 0; c < clips; ++c) {
    mocapdb_clip_info info{};
    EXPECT_EQ(mocapdb_get_clip_info(db, c, &info), MOCAPDB_OK);
    out += std::string(info.name) + ";";
  }
  std::vector<mocapdb_transform> pose(64);
  EXPECT_EQ(mocapdb_sample_clip(db, 0, 0.25, pose.data(), 64), MOCAPDB_OK) << mocapdb_last_error();
  for (int k = 0; k < 4; ++k) out += std::to_string(pose[1].rotation[k]) + ",";
  std::vector<mocapdb_search_hit> hits(10);
  uint32_t count = 0;
  EXPECT_EQ(mocapdb_search_clip(db, 0, 0, 0, nullptr, hits.data(), 10, &count, nullptr), MOCAPDB_OK)
      << mocapdb_last_error();
  for (uint32_t i = 0; i < count; ++i) out += ";" + std::to_string(hits[i].clip);
  return out;
}

TEST(PluginApi, MemoryAndReaderOpenTheDatabaseAsItsFile) {
  mocapdb_database* db = nullptr;
  ASSERT_EQ(mocapdb_open(AssetsDb().c_str(), nullptr, &db), MOCAPDB_OK);
  const std::string expected = Summary(db);
  ASSERT_EQ(mocapdb_close(db), MOCAPDB_OK);
  ASSERT_NE(expected.find(';'), std::string::npos);

  std::string bytes;
  ASSERT_TRUE(mocapdb::importers::ReadFile(AssetsDb(), 1 << 30, &bytes).ok());
  ASSERT_EQ(mocapdb_open_memory(bytes.data(), bytes.size(), nullptr, &db), MOCAPDB_OK)
      << mocapdb_last_error();
  EXPECT_EQ(Summary(db), expected);
  EXPECT_EQ(mocapdb_close(db), MOCAPDB_OK);

  TestReader r;
  r.bytes = bytes;
  const mocapdb_reader reader = r.Reader();
  ASSERT_EQ(mocapdb_open_reader(&reader, nullptr, &db), MOCAPDB_OK) << mocapdb_last_error();
  const int at_open = r.reads.load();
  EXPECT_GT(at_open, 0);
  EXPECT_EQ(Summary(db), expected);
  EXPECT_GT(r.reads.load(), at_open);  // clips are read when they are decoded
  EXPECT_EQ(r.releases.load(), 0);
  EXPECT_EQ(mocapdb_close(db), MOCAPDB_OK);
  EXPECT_EQ(r.releases.load(), 1);
}

// The reader is called from every thread that uses the database at once (ThreadSanitizer runs
// this: the name holds "ManyThreads").
TEST(PluginApi, ReaderServesManyThreadsAtOnce) {
  mocapdb_database* db = nullptr;
  ASSERT_EQ(mocapdb_open(AssetsDb().c_str(), nullptr, &db), MOCAPDB_OK);
  const std::string expected = Summary(db);
  ASSERT_EQ(mocapdb_close(db), MOCAPDB_OK);
  TestReader r;
  ASSERT_TRUE(mocapdb::importers::ReadFile(AssetsDb(), 1 << 30, &r.bytes).ok());
  const mocapdb_reader reader = r.Reader();
  mocapdb_open_options small{1};  // a one-byte cache: every call reads its clips again
  ASSERT_EQ(mocapdb_open_reader(&reader, &small, &db), MOCAPDB_OK);
  std::vector<std::string> seen(4);
  std::vector<std::thread> threads;
  for (size_t t = 0; t < seen.size(); ++t) {
    threads.emplace_back([&, t] {
      for (int k = 0; k < 3; ++k) seen[t] = Summary(db);
    });
  }
  for (std::thread& t : threads) t.join();
  for (const std::string& s : seen) EXPECT_EQ(s, expected);
  EXPECT_EQ(mocapdb_close(db), MOCAPDB_OK);
  EXPECT_EQ(r.releases.load(), 1);
}

// The counters reach the C struct (only as much of it as the caller's struct_size says), and
// trim_cache empties the cache without touching the budget.
TEST(PluginApi, StatsAndTrimCache) {
  mocapdb_database* db = nullptr;
  ASSERT_EQ(mocapdb_open(AssetsDb().c_str(), nullptr, &db), MOCAPDB_OK);
  mocapdb_database_stats s{};
  s.struct_size = sizeof s;
  ASSERT_EQ(mocapdb_get_stats(db, &s), MOCAPDB_OK);
  EXPECT_EQ(s.struct_size, sizeof s);
  EXPECT_GT(s.reads, 0u);  // the index
  EXPECT_GT(s.bytes_read, 0u);
  EXPECT_EQ(s.decodes, 0u);
  EXPECT_EQ(s.cache_bytes, 0u);
  EXPECT_EQ(s.cache_budget, uint64_t{64} << 20);
  EXPECT_EQ(s.feature_bytes, 0u);
  const uint64_t reads_at_open = s.reads;
  std::vector<mocapdb_transform> pose(64);
  ASSERT_EQ(mocapdb_sample_clip(db, 0, 0.0, pose.data(), 64), MOCAPDB_OK);
  ASSERT_EQ(mocapdb_get_stats(db, &s), MOCAPDB_OK);
  EXPECT_EQ(s.reads, reads_at_open + 1);  // the clip's data, once
  EXPECT_EQ(s.decodes, 1u);               // the block that holds frames 0 and 1
  EXPECT_GT(s.values_decoded, 0u);
  EXPECT_EQ(s.cache_entries, 2u);  // the block and the clip's checked data
  EXPECT_GT(s.cache_bytes, 0u);
  EXPECT_GT(s.scratch_bytes, 0u);  // the decoder's, kept for the next block
  const uint64_t hits = s.cache_hits;
  ASSERT_EQ(mocapdb_sample_clip(db, 0, 0.0, pose.data(), 64), MOCAPDB_OK);
  ASSERT_EQ(mocapdb_get_stats(db, &s), MOCAPDB_OK);
  EXPECT_GT(s.cache_hits, hits);
  EXPECT_EQ(s.decodes, 1u);
  ASSERT_EQ(mocapdb_trim_cache(db, 0), MOCAPDB_OK);
  ASSERT_EQ(mocapdb_get_stats(db, &s), MOCAPDB_OK);
  EXPECT_EQ(s.cache_bytes, 0u);
  EXPECT_EQ(s.cache_entries, 0u);
  EXPECT_EQ(s.evictions, 2u);
  EXPECT_EQ(s.scratch_bytes, 0u);
  EXPECT_EQ(s.cache_budget, uint64_t{64} << 20);
  ASSERT_EQ(mocapdb_sample_clip(db, 0, 0.0, pose.data(), 64), MOCAPDB_OK);
  ASSERT_EQ(mocapdb_get_stats(db, &s), MOCAPDB_OK);
  EXPECT_EQ(s.reads, reads_at_open + 2);
  EXPECT_EQ(s.decodes, 2u);
  mocapdb_matcher_options mo;
  mocapdb_default_matcher_options(&mo);
  mocapdb_matcher* matcher = nullptr;
  ASSERT_EQ(mocapdb_matcher_create(db, &mo, &matcher), MOCAPDB_OK) << mocapdb_last_error();
  ASSERT_EQ(mocapdb_get_stats(db, &s), MOCAPDB_OK);
  EXPECT_GT(s.feature_bytes, 0u);
  EXPECT_EQ(mocapdb_matcher_destroy(matcher), MOCAPDB_OK);

  // A caller built against a header that ended after `reads` gets that much written, no more.
  mocapdb_database_stats old;
  std::memset(&old, 0xAB, sizeof old);
  old.struct_size = uint32_t(offsetof(mocapdb_database_stats, bytes_read));
  ASSERT_EQ(mocapdb_get_stats(db, &old), MOCAPDB_OK);
  EXPECT_EQ(old.reads, s.reads);
  EXPECT_EQ(old.bytes_read, 0xABABABABABABABABu);
  old.struct_size = 4;
  EXPECT_EQ(mocapdb_get_stats(db, &old), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_get_stats(db, nullptr), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_get_stats(nullptr, &s), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_trim_cache(nullptr, 0), MOCAPDB_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(mocapdb_close(db), MOCAPDB_OK);
}

TEST(PluginApi, ReaderFailuresAreIoErrorsAndTheReaderIsReleasedOnce) {
  std::string bytes;
  ASSERT_TRUE(mocapdb::importers::ReadFile(AssetsDb(), 1 << 30, &bytes).ok());
  mocapdb_database* db = nullptr;
  {  // fails while opening
    TestReader r;
    r.bytes = bytes;
    r.fail_from = 1;
    const mocapdb_reader reader = r.Reader();
    EXPECT_EQ(mocapdb_open_reader(&reader, nullptr, &db), MOCAPDB_ERROR_IO);
    EXPECT_NE(std::string(mocapdb_last_error()).find("the reader returned 5"), std::string::npos)
        << mocapdb_last_error();
    EXPECT_EQ(db, nullptr);
    EXPECT_EQ(r.releases.load(), 1);
  }
  {  // fails once open: the calls that need clip data fail, the index still answers
    TestReader r;
    r.bytes = bytes;
    mocapdb_reader reader = r.Reader();
    ASSERT_EQ(mocapdb_open_reader(&reader, nullptr, &db), MOCAPDB_OK);
    r.fail_from = r.reads.load();
    std::vector<mocapdb_transform> pose(64);
    EXPECT_EQ(mocapdb_sample_clip(db, 0, 0.1, pose.data(), 64), MOCAPDB_ERROR_IO);
    uint32_t count = 0;
    std::vector<mocapdb_search_hit> hits(10);
    EXPECT_EQ(mocapdb_search_clip(db, 0, 0, 0, nullptr, hits.data(), 10, &count, nullptr),
              MOCAPDB_ERROR_IO);
    EXPECT_EQ(mocapdb_prefetch(db, 1, 0.0, 1.0), MOCAPDB_ERROR_IO);
    mocapdb_matcher_options mo;  // its feature store decodes every clip
    mocapdb_default_matcher_options(&mo);
    mocapdb_matcher* matcher = nullptr;
    EXPECT_EQ(mocapdb_matcher_create(db, &mo, &matcher), MOCAPDB_ERROR_IO);
    EXPECT_EQ(matcher, nullptr);
    EXPECT_EQ(mocapdb_clip_count(db, &count), MOCAPDB_OK);
    r.fail_from = -1;  // the reader is back: the same calls work
    EXPECT_EQ(mocapdb_sample_clip(db, 0, 0.1, pose.data(), 64), MOCAPDB_OK) << mocapdb_last_error();
    EXPECT_EQ(mocapdb_search_clip(db, 0, 0, 0, nullptr, hits.data(), 10, &count, nullptr),
              MOCAPDB_OK);
    ASSERT_EQ(mocapdb_matcher_create(db, &mo, &matcher), MOCAPDB_OK) << mocapdb_last_error();
    EXPECT_EQ(mocapdb_matcher_destroy(matcher), MOCAPDB_OK);
    EXPECT_EQ(mocapdb_close(db), MOCAPDB_OK);
    EXPECT_EQ(r.releases.load(), 1);
  }
  {  // damaged bytes are damaged, not I/O, whatever their source
    std::string cut = bytes.substr(0, bytes.size() / 2);
    EXPECT_EQ(mocapdb_open_memory(cut.data(), cut.size(), nullptr, &db), MOCAPDB_ERROR_DAMAGED);
    EXPECT_EQ(mocapdb_open_memory(nullptr, 0, nullptr, &db), MOCAPDB_ERROR_DAMAGED);
    TestReader r;
    r.bytes = cut;
    const mocapdb_reader reader = r.Reader();
    EXPECT_EQ(mocapdb_open_reader(&reader, nullptr, &db), MOCAPDB_ERROR_DAMAGED);
    EXPECT_EQ(r.releases.load(), 1);
    EXPECT_EQ(db, nullptr);
  }
  {  // bad arguments
    TestReader r;
    mocapdb_reader reader = r.Reader();
    reader.read = nullptr;
    EXPECT_EQ(mocapdb_open_reader(&reader, nullptr, &db), MOCAPDB_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(r.releases.load(), 1);
    EXPECT_EQ(mocapdb_open_reader(nullptr, nullptr, &db), MOCAPDB_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mocapdb_open_memory(nullptr, 10, nullptr, &db), MOCAPDB_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mocapdb_open_memory(bytes.data(), bytes.size(), nullptr, nullptr),
              MOCAPDB_ERROR_INVALID_ARGUMENT);
  }
}

TEST(PluginDamage, ADamagedClipIsAnErrorNotACrash) {
  const std::string path = Temp("plugin_damaged.mocapdb");
  mocapdb::baker::BakeStats stats;
  ASSERT_TRUE(mocapdb::baker::Bake({mocapdb::testing::Assets("bvh")}, path, {}, &stats).ok());
  std::string bytes;
  ASSERT_TRUE(mocapdb::importers::ReadFile(path, 1 << 30, &bytes).ok());
  uint64_t data_offset = 0, clip_offset = 0, clip_size = 0;
  {
    std::unique_ptr<mocapdb::runtime::Database> db;
    ASSERT_TRUE(mocapdb::runtime::Database::Open(path, {}, &db).ok());
    data_offset = db->FindSection(mocapdb::runtime::dbformat::kData)->offset;
    clip_offset = db->clips()[0].data_offset;
    clip_size = db->clips()[0].data_size;
  }
  bytes[data_offset + clip_offset + clip_size / 2] ^= 0x01;
  ASSERT_TRUE(mocapdb::importers::WriteFileAtomic(path, bytes).ok());
  mocapdb_database* db = nullptr;
  ASSERT_EQ(mocapdb_open(path.c_str(), nullptr, &db), MOCAPDB_OK);  // the index is intact
  std::vector<mocapdb_transform> pose(64);
  EXPECT_EQ(mocapdb_sample_clip(db, 0, 0.1, pose.data(), 64), MOCAPDB_ERROR_DAMAGED);
  EXPECT_NE(std::string(mocapdb_last_error()).find("checksum"), std::string::npos)
      << mocapdb_last_error();
  EXPECT_EQ(mocapdb_prefetch(db, 0, 0, 1), MOCAPDB_ERROR_DAMAGED);
  mocapdb_matcher_options o;
  mocapdb_default_matcher_options(&o);
  mocapdb_matcher* m = nullptr;
  EXPECT_EQ(mocapdb_matcher_create(db, &o, &m), MOCAPDB_ERROR_DAMAGED);  // builds the curves
  EXPECT_EQ(mocapdb_close(db), MOCAPDB_OK);
}

}  // namespace
