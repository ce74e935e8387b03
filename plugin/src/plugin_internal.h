// What the C interface's translation units share: error reporting (mocapdb_last_error), the
// objects behind the handles, and the conversions of the C structs.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <mutex>
#include <new>
#include <span>
#include <string>
#include <vector>

#include "mocapdb/mocapdb.h"
#include "mocapdb/runtime/matcher.h"
#include "mocapdb/runtime/search.h"

namespace rt = mocapdb::runtime;

namespace mocapdb::plugin {

// A fixed buffer per thread: no allocation and no destructor to register.
inline thread_local char g_error[1024];
// The thread's last search (mocapdb_last_search_details); trivial, as g_error.
inline thread_local mocapdb_search_details g_search_details;

inline mocapdb_status Fail(mocapdb_status code, const std::string& message) {
  std::snprintf(g_error, sizeof g_error, "%s", message.c_str());
  return code;
}
inline mocapdb_status Fail(mocapdb_status code, const char* message) {
  std::snprintf(g_error, sizeof g_error, "%s", message);
  return code;
}

// A runtime error of the call: I/O when a read of the database's source failed (the runtime
// keeps that code through every layer), else `otherwise` (the database failed a check, or the
// input did).
inline mocapdb_status RuntimeFailure(const rt::Status& s,
                                     mocapdb_status otherwise = MOCAPDB_ERROR_DAMAGED) {
  return Fail(s.code() == rt::StatusCode::kIo ? MOCAPDB_ERROR_IO : otherwise, s.message());
}

template <typename F>
mocapdb_status Guard(F&& body) {
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return Fail(MOCAPDB_ERROR_OUT_OF_MEMORY, "out of memory (the allocator returned null)");
  } catch (...) {
    return Fail(MOCAPDB_ERROR_INTERNAL, "internal error");
  }
}

#define MOCAPDB_REQUIRE(condition, message) \
  if (!(condition)) return ::mocapdb::plugin::Fail(MOCAPDB_ERROR_INVALID_ARGUMENT, message)

// Per-call working memory, pooled per database so that steady-state calls allocate nothing.
struct Workspace {
  explicit Workspace(const rt::Database& db) : searcher(db) {}
  rt::Searcher searcher;
  rt::Query query;
  std::vector<rt::SearchHit> hits;
  std::vector<rt::JointTransform> transforms;
  std::vector<Eigen::Affine3f> globals;  // sample_clip_in_place, sample_root_motion
  std::vector<float> values;
};

}  // namespace mocapdb::plugin

struct mocapdb_database {
  std::unique_ptr<rt::Database> db;
  std::vector<std::vector<mocapdb_label>> labels;  // point into db's strings
  mutable std::mutex mutex;                        // guards the pool and the feature store
  std::vector<std::unique_ptr<mocapdb::plugin::Workspace>> pool;
  std::unique_ptr<rt::FeatureStore> features;

  std::unique_ptr<mocapdb::plugin::Workspace> Acquire() {
    std::lock_guard<std::mutex> lock(mutex);
    if (pool.empty()) return std::make_unique<mocapdb::plugin::Workspace>(*db);
    std::unique_ptr<mocapdb::plugin::Workspace> w = std::move(pool.back());
    pool.pop_back();
    return w;
  }
  void Release(std::unique_ptr<mocapdb::plugin::Workspace> w) {
    std::lock_guard<std::mutex> lock(mutex);
    pool.push_back(std::move(w));
  }
};

struct mocapdb_matcher {
  mocapdb_database* database = nullptr;
  std::unique_ptr<rt::Matcher> matcher;
  std::vector<uint8_t> label_eligible;  // the creation's label filter (empty: none)
  std::vector<uint8_t> eligible;        // what lookups read: that filter and the host's mask
  std::vector<rt::JointTransform> pose;
  uint32_t interval = 0, pushed = 0;
  uint32_t interval_candidates = 1;  // matcher_set_interval's
  double interval_cost_factor = 0;
  bool worker = false;
  rt::MatchResult last;  // the latest lookup's best (a worker's as last polled)
  // The latest lookup on the calling thread (its first `found`), or a worker poll's scratch;
  // kMaxCandidates from the start, so that no lookup allocates here.
  std::vector<rt::MatchResult> candidates =
      std::vector<rt::MatchResult>(rt::Matcher::kMaxCandidates);
  size_t found = 0;
};

namespace mocapdb::plugin {

inline void ToRuntime(const mocapdb_transform& t, rt::JointTransform* out) {
  out->translation = Eigen::Vector3f(t.translation[0], t.translation[1], t.translation[2]);
  out->rotation = Eigen::Quaternionf(t.rotation[3], t.rotation[0], t.rotation[1], t.rotation[2]);
  out->scale = Eigen::Vector3f::Ones();
}

// The smallest options struct a caller may pass (minor 4's fields; its sizeof was larger where
// padding followed exclude_clip), and the size that holds minor 5's fields.
inline constexpr size_t kSearchOptionsMinSize = offsetof(mocapdb_search_options, reserved);
inline constexpr size_t kSearchOptionsMinor5Size =
    offsetof(mocapdb_search_options, flags) + sizeof(uint32_t);
inline constexpr uint32_t kSearchFlags =
    MOCAPDB_SEARCH_NO_BOUNDS | MOCAPDB_SEARCH_WHOLE_CANDIDATES | MOCAPDB_SEARCH_LB_KEOGH;
// A larger step compares too few frames to rank anything.
inline constexpr uint32_t kMaxDtwStep = 64;

inline constexpr size_t kSearchOptionsMinor9Size =
    offsetof(mocapdb_search_options, cost_factor) + sizeof(double);

inline constexpr size_t kSearchOptionsMinor11Size =
    offsetof(mocapdb_search_options, eligible_count) + sizeof(uint32_t);

inline bool HasMinor5(const mocapdb_search_options* o) {
  return o->struct_size >= kSearchOptionsMinor5Size;
}
inline bool HasMinor9(const mocapdb_search_options* o) {
  return o->struct_size >= kSearchOptionsMinor9Size;
}
inline bool HasMinor11(const mocapdb_search_options* o) {
  return o->struct_size >= kSearchOptionsMinor11Size;
}

inline rt::SearchOptions ToRuntime(const mocapdb_search_options* o) {
  rt::SearchOptions s;
  if (o == nullptr) return s;
  s.method = o->method == MOCAPDB_METHOD_NOFILTER ? rt::SearchMethod::kNoFilter
             : o->method == MOCAPDB_METHOD_NODTW  ? rt::SearchMethod::kNoDtw
                                                  : rt::SearchMethod::kProposed;
  s.group_threshold = o->group_threshold;
  s.clip_threshold = o->clip_threshold;
  s.top_k = int(o->top_k);
  s.band = o->band;
  s.exclude_clip = o->exclude_clip;
  if (HasMinor5(o)) {
    s.max_candidates = int(o->max_candidates);
    s.dtw_step = int(o->dtw_step);
    s.use_bounds = (o->flags & MOCAPDB_SEARCH_NO_BOUNDS) == 0;
    s.decode_parts = (o->flags & MOCAPDB_SEARCH_WHOLE_CANDIDATES) == 0;
    s.lb_keogh = (o->flags & MOCAPDB_SEARCH_LB_KEOGH) != 0;
  }
  if (HasMinor9(o)) {
    s.max_cost = o->max_cost;
    s.cost_factor = o->cost_factor;
  }
  // PooledSearch has checked the count against the database's clips.
  if (HasMinor11(o) && o->eligible != nullptr) {
    s.eligible = std::span<const uint8_t>(o->eligible, o->eligible_count);
  }
  return s;
}

// The limits keep the int conversions above exact.
inline bool ValidOptions(const mocapdb_search_options* o) {
  if (o == nullptr) return true;
  if (o->struct_size < kSearchOptionsMinSize || o->top_k < 1 || o->top_k > INT32_MAX ||
      o->method > MOCAPDB_METHOD_NODTW || !(o->band >= 0) || !std::isfinite(o->group_threshold) ||
      !std::isfinite(o->clip_threshold)) {
    return false;
  }
  if (HasMinor5(o) && (o->reserved != 0 || o->max_candidates > INT32_MAX || o->dtw_step < 1 ||
                       o->dtw_step > kMaxDtwStep || (o->flags & ~kSearchFlags) != 0)) {
    return false;
  }
  if (HasMinor9(o) && !(o->max_cost > 0 && rt::ValidCostFactor(o->cost_factor))) {  // NaN: no
    return false;
  }
  return !HasMinor11(o) || o->eligible != nullptr || o->eligible_count == 0;
}

}  // namespace mocapdb::plugin
