// Concurrent load on one database: threads decoding, sampling and searching for a bounded time
// give exactly the single-threaded answers, and memory stays within the decoded-clip cache's
// budget (resident memory is checked outside sanitizer builds).
#include <gtest/gtest.h>

#include <malloc.h>
#include <unistd.h>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "mocapdb/baker/bake.h"
#include "mocapdb/runtime/sampling.h"
#include "mocapdb/runtime/search.h"
#include "test_data.h"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define MOCAPDB_SANITIZED 1  // shadow memory and quarantines make resident memory meaningless
#else
#define MOCAPDB_SANITIZED 0
#endif

namespace mocapdb::baker {
namespace {

using runtime::Database;
using runtime::Status;

uint64_t Fnv(const void* data, size_t size) {
  const auto* p = static_cast<const uint8_t*>(data);
  uint64_t h = 1469598103934665603ull;
  for (size_t i = 0; i < size; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

// Resident memory of this process, from /proc/self/statm (pages).
size_t ResidentBytes() {
  FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return 0;
  unsigned long size = 0, resident = 0;
  const int n = std::fscanf(f, "%lu %lu", &size, &resident);
  std::fclose(f);
  return n == 2 ? resident * size_t(sysconf(_SC_PAGESIZE)) : 0;
}

struct SearchCase {
  uint32_t clip;
  runtime::Query query;
  std::vector<runtime::SearchHit> hits;
};
struct SampleCase {
  uint32_t clip;
  double time;
  std::vector<runtime::JointTransform> pose;
};

bool SameHits(const std::vector<runtime::SearchHit>& a, const std::vector<runtime::SearchHit>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].clip != b[i].clip || std::memcmp(&a[i].dtw, &b[i].dtw, sizeof(double)) != 0 ||
        a[i].start_frame != b[i].start_frame || a[i].end_frame != b[i].end_frame)
      return false;
  }
  return true;
}

bool SamePose(const std::vector<runtime::JointTransform>& a,
              const std::vector<runtime::JointTransform>& b) {
  for (size_t j = 0; j < a.size(); ++j) {
    if (a[j].translation != b[j].translation || !(a[j].rotation.coeffs() == b[j].rotation.coeffs()))
      return false;
  }
  return true;
}

TEST(Load, ThreadsDecodingSamplingAndSearchingMatchOneThreadWithinTheCacheBudget) {
  MOCAPDB_REQUIRE_SHARED_DATA("bandai2-normal");
  MOCAPDB_REQUIRE_SHARED_DATA("bandai1");
  const std::string path = ::testing::TempDir() + "/load_both.mocapdb";
  BakeStats stats;
  ASSERT_TRUE(Bake({testing::SharedData("bandai1"), testing::SharedData("bandai2-normal")}, path,
                   {}, &stats)
                  .ok());
  constexpr size_t kBudget = size_t{4} << 20;
  std::unique_ptr<Database> db;
  ASSERT_TRUE(Database::Open(path, {kBudget}, &db).ok());
  const uint32_t clips = uint32_t(db->clips().size());

  // Single-threaded answers: every clip's decoded bits, searches, samples.
  std::vector<uint64_t> decoded(clips);
  uint64_t decoded_bytes = 0;
  for (uint32_t c = 0; c < clips; ++c) {
    std::shared_ptr<const std::vector<float>> v;
    ASSERT_TRUE(db->DecodedClip(c, &v).ok());
    decoded[c] = Fnv(v->data(), v->size() * 4);
    decoded_bytes += v->size() * 4;
  }
  runtime::SearchOptions options;
  options.top_k = 3;
  options.max_candidates = 6;  // bounded cost per search, so every thread gets through many
  std::vector<SearchCase> searches;
  {
    runtime::Searcher searcher(*db);
    for (uint32_t c = 0; c < clips; c += clips / 8) {
      SearchCase s{c, {}, {}};
      ASSERT_TRUE(runtime::PrepareQuery(*db, c, {0, 45}, &s.query).ok());
      runtime::SearchStats st;
      runtime::SearchOptions o = options;
      o.exclude_clip = int(c);
      ASSERT_TRUE(searcher.Search(s.query, o, &s.hits, &st).ok());
      searches.push_back(std::move(s));
    }
  }
  std::vector<SampleCase> samples;
  for (uint32_t k = 0; k < 97; ++k) {
    const uint32_t c = (k * 37) % clips;
    const runtime::DatabaseClip& dc = db->clips()[c];
    SampleCase s{c, dc.frame_count * dc.frame_time * double(k % 10) / 10.0, {}};
    s.pose.resize(db->skeletons()[dc.skeleton].joint_count());
    ASSERT_TRUE((runtime::SampleClipJob{db.get(), c, s.time, s.pose}).Run().ok());
    samples.push_back(std::move(s));
  }
  db->ClearCache();

  const char* env = std::getenv("MOCAPDB_LOAD_SECONDS");
  const double seconds = env != nullptr ? std::atof(env) : 3.0;
  constexpr int kThreads = 4;
  std::atomic<bool> stop{false};
  std::atomic<long> mismatches{0}, errors{0};
  std::vector<long> operations(kThreads * 3, 0);
  // Resident memory should show what is live, not what glibc keeps: blocks of a decoded clip's
  // size come from mmap and go back on free (glibc's default threshold rises to the size of
  // the largest block freed, after which such blocks stay in the arenas, and a loaded machine's
  // schedule decided how much: the check failed now and then under ctest -j2), and heap tops
  // above 1 MB are trimmed.
  mallopt(M_MMAP_THRESHOLD, 256 << 10);
  mallopt(M_TRIM_THRESHOLD, 1 << 20);
  malloc_trim(0);  // freed memory back to the system: "before" is what is live
  const size_t resident_before = ResidentBytes();
  size_t resident_peak = resident_before, cache_peak = 0;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      runtime::Searcher searcher(*db);
      std::vector<runtime::SearchHit> hits;
      std::vector<runtime::JointTransform> pose;
      for (uint32_t i = uint32_t(t); !stop; ++i) {
        const int kind = int(i % 3);
        Status s;
        bool same = true;
        if (kind == 0) {  // decode a clip: every clip in turn, far more than the cache holds
          const uint32_t c = (i / 3 * kThreads + uint32_t(t)) % clips;
          std::shared_ptr<const std::vector<float>> v;
          s = db->DecodedClip(c, &v);
          same = s.ok() && Fnv(v->data(), v->size() * 4) == decoded[c];
        } else if (kind == 1) {
          const SearchCase& q = searches[(i / 3) % searches.size()];
          runtime::SearchStats st;
          runtime::SearchOptions o = options;
          o.exclude_clip = int(q.clip);
          s = searcher.Search(q.query, o, &hits, &st);
          same = s.ok() && SameHits(hits, q.hits);
        } else {
          const SampleCase& q = samples[(i / 3) % samples.size()];
          pose.resize(q.pose.size());
          s = runtime::SampleClipJob{db.get(), q.clip, q.time, pose}.Run();
          same = s.ok() && SamePose(pose, q.pose);
        }
        errors += !s.ok();
        mismatches += !same;
        ++operations[size_t(t * 3 + kind)];
      }
    });
  }
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() <
         seconds) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    resident_peak = std::max(resident_peak, ResidentBytes());
    cache_peak = std::max(cache_peak, db->cache_bytes_in_use());
  }
  stop = true;
  for (std::thread& t : threads) t.join();

  EXPECT_EQ(errors.load(), 0);
  EXPECT_EQ(mismatches.load(), 0);
  for (int t = 0; t < kThreads * 3; ++t) EXPECT_GT(operations[size_t(t)], 0) << t;
  EXPECT_LE(cache_peak, kBudget);
  // Without eviction the decodes alone would keep every clip: far above the allowance.
  constexpr size_t kAllowance = kBudget + (size_t{16} << 20);  // thread stacks, malloc arenas
  ASSERT_GT(decoded_bytes, 2 * kAllowance);
  long total = 0;
  for (long n : operations) total += n;
  std::printf(
      "load: %d threads, %.1f s, %ld operations, cache peak %.2f MB of %.2f MB, resident "
      "%.1f -> %.1f MB (decoded clips %.1f MB)\n",
      kThreads, seconds, total, double(cache_peak) / 1e6, double(kBudget) / 1e6,
      double(resident_before) / 1e6, double(resident_peak) / 1e6, double(decoded_bytes) / 1e6);
  if (!MOCAPDB_SANITIZED) {
    EXPECT_LE(resident_peak, resident_before + kAllowance);
  }
}

}  // namespace
}  // namespace mocapdb::baker
