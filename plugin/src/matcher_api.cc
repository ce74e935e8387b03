// The C interface's motion matching: matchers on an open database, fed the character's poses.

#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <string>

#include "plugin_internal.h"

using namespace mocapdb::plugin;  // NOLINT: the plugin's internal namespace

namespace {
constexpr const char* kCandidatesRule =
    "capacity must be 1 to 64, cost_factor 0 or finite and at least 1";
bool ValidCandidates(double cost_factor, uint32_t capacity) {
  return capacity >= 1 && capacity <= rt::Matcher::kMaxCandidates &&
         rt::ValidCostFactor(cost_factor);
}
void ToC(const rt::MatchResult& r, mocapdb_match* out) {
  *out = {r.found ? 1 : 0, r.clip, r.frame, r.cost, r.search_ms, r.sequence};
}
// A lookup on the calling thread of up to `capacity` continuations; what matcher_result and
// matcher_candidates give on a matcher without a worker. A failed one leaves the latest as it was.
rt::Status LookupHere(mocapdb_matcher* m, uint32_t capacity, double cost_factor) {
  size_t found = 0;
  const rt::Status s = m->matcher->LookupCandidates(
      std::span<rt::MatchResult>(m->candidates).first(capacity), &found, cost_factor);
  if (s.ok()) {
    m->found = found;
    m->last = m->candidates[0];
  }
  return s;
}
// After a pose went in: every `interval` poses, a lookup (on the worker, if it has one).
mocapdb_status Pushed(mocapdb_matcher* m, const rt::Status& pushed) {
  if (!pushed.ok()) return Fail(MOCAPDB_ERROR_INVALID_ARGUMENT, pushed.message());
  ++m->pushed;
  if (m->interval == 0 || m->pushed % m->interval != 0 || m->matcher->pose_count() < 2) {
    return MOCAPDB_OK;
  }
  const rt::Status s =
      m->worker ? m->matcher->RequestLookup(m->interval_candidates, m->interval_cost_factor)
                : LookupHere(m, m->interval_candidates, m->interval_cost_factor);
  return s.ok() ? MOCAPDB_OK : RuntimeFailure(s);
}

}  // namespace

extern "C" {

mocapdb_status mocapdb_matcher_create(mocapdb_database* d, const mocapdb_matcher_options* options,
                                      mocapdb_matcher** matcher) {
  return Guard([&] {
    MOCAPDB_REQUIRE(d != nullptr && options != nullptr && matcher != nullptr,
                    "matcher_create: database, options or matcher is null");
    // The search options end the struct: a caller's older header makes both shorter.
    constexpr size_t search_at = offsetof(mocapdb_matcher_options, search);
    MOCAPDB_REQUIRE(options->struct_size >= search_at + kSearchOptionsMinSize &&
                        options->search.struct_size <= options->struct_size - search_at &&
                        ValidOptions(&options->search),
                    "matcher_create: bad options (struct_size, search)");
    MOCAPDB_REQUIRE(options->search.method != MOCAPDB_METHOD_NODTW,
                    "matcher_create: the matcher ranks by DTW (method proposed or nofilter)");
    // Its search options live in the caller's struct, which the matcher outlives.
    MOCAPDB_REQUIRE(!HasMinor11(&options->search) || options->search.eligible == nullptr,
                    "matcher_create: search.eligible is for searches; a matcher takes label_key "
                    "or matcher_set_eligible");
    *matcher = nullptr;
    rt::MatcherOptions mo;
    mo.skeleton = options->skeleton;
    mo.window_seconds = options->window_seconds;
    mo.current_clip_bias = options->current_clip_bias;
    mo.search = ToRuntime(&options->search);
    {
      std::lock_guard<std::mutex> lock(d->mutex);
      if (d->features == nullptr) {  // the feature curves of every clip, once per database
        auto store = std::make_unique<rt::FeatureStore>();
        if (rt::Status s = rt::FeatureStore::Build(*d->db, store.get()); !s.ok()) {
          return RuntimeFailure(s);
        }
        d->features = std::move(store);
      }
    }
    auto m = std::make_unique<mocapdb_matcher>();
    m->database = d;
    m->matcher = std::make_unique<rt::Matcher>(*d->db, *d->features, mo);
    if (rt::Status s = m->matcher->Validate(); !s.ok()) {
      return Fail(MOCAPDB_ERROR_INVALID_ARGUMENT, s.message());
    }
    if (options->label_key != nullptr && options->label_value != nullptr) {
      d->db->ClipsWithLabel(options->label_key, options->label_value, &m->label_eligible);
      m->eligible = m->label_eligible;
      m->matcher->SetEligible(m->eligible);
    }
    m->pose.resize(size_t(d->db->skeletons()[options->skeleton].joint_count()));
    m->interval = options->interval_frames;
    m->worker = options->use_worker != 0;
    *matcher = m.release();
    return MOCAPDB_OK;
  });
}

mocapdb_status mocapdb_matcher_destroy(mocapdb_matcher* m) {
  return Guard([&] {
    MOCAPDB_REQUIRE(m != nullptr, "matcher_destroy: matcher is null");
    delete m;
    return MOCAPDB_OK;
  });
}

mocapdb_status mocapdb_matcher_push_pose(mocapdb_matcher* m, const mocapdb_transform* pose,
                                         uint32_t joint_count, double dt) {
  return Guard([&] {
    MOCAPDB_REQUIRE(m != nullptr && pose != nullptr, "matcher_push_pose: matcher or pose is null");
    MOCAPDB_REQUIRE(joint_count == m->pose.size(),
                    "matcher_push_pose: the pose has " + std::to_string(joint_count) +
                        " joints, the skeleton " + std::to_string(m->pose.size()));
    for (uint32_t j = 0; j < joint_count; ++j) ToRuntime(pose[j], &m->pose[j]);
    return Pushed(m, m->matcher->PushPose(m->pose, dt));
  });
}

mocapdb_status mocapdb_matcher_push_points(mocapdb_matcher* m, const float* points,
                                           float leg_length, int32_t up_axis, double dt) {
  return Guard([&] {
    MOCAPDB_REQUIRE(m != nullptr && points != nullptr,
                    "matcher_push_points: matcher or points is null");
    MOCAPDB_REQUIRE(up_axis >= 0 && up_axis < rt::kUpAxisCount,
                    "matcher_push_points: no such up axis");
    std::array<Eigen::Vector3f, rt::Matcher::kFeaturePoints> p;
    for (size_t k = 0; k < p.size(); ++k) {
      p[k] = Eigen::Vector3f(points[3 * k], points[3 * k + 1], points[3 * k + 2]);
    }
    return Pushed(m, m->matcher->PushPoints(p, leg_length, rt::UpAxis(up_axis), dt));
  });
}

mocapdb_status mocapdb_matcher_set_current(mocapdb_matcher* m, int32_t clip, int32_t frame) {
  MOCAPDB_REQUIRE(m != nullptr, "matcher_set_current: matcher is null");
  MOCAPDB_REQUIRE(clip < int32_t(m->database->db->clips().size()),
                  "matcher_set_current: no such clip");
  m->matcher->SetCurrent(clip, clip >= 0 ? frame : -1);
  return MOCAPDB_OK;
}

mocapdb_status mocapdb_matcher_set_eligible(mocapdb_matcher* m, const uint8_t* eligible,
                                            uint32_t clip_count) {
  return Guard([&] {
    MOCAPDB_REQUIRE(m != nullptr, "matcher_set_eligible: matcher is null");
    const size_t clips = m->database->db->clips().size();
    MOCAPDB_REQUIRE(eligible == nullptr || clip_count == clips,
                    "matcher_set_eligible: " + std::to_string(clip_count) +
                        " entries for the database's " + std::to_string(clips) + " clips");
    if (eligible == nullptr) {
      m->eligible = m->label_eligible;  // same size as before: no allocation after the first
    } else {
      m->eligible.resize(clips);
      for (size_t c = 0; c < clips; ++c) {
        m->eligible[c] = eligible[c] != 0 && (m->label_eligible.empty() || m->label_eligible[c]);
      }
    }
    m->matcher->SetEligible(m->eligible);
    return MOCAPDB_OK;
  });
}

mocapdb_status mocapdb_matcher_lookup(mocapdb_matcher* m, mocapdb_match* result) {
  return Guard([&] {
    MOCAPDB_REQUIRE(m != nullptr && result != nullptr, "matcher_lookup: matcher or result is null");
    if (rt::Status s = LookupHere(m, 1, 0); !s.ok()) return Fail(MOCAPDB_ERROR_STATE, s.message());
    ToC(m->last, result);
    return MOCAPDB_OK;
  });
}

mocapdb_status mocapdb_matcher_lookup_candidates(mocapdb_matcher* m, double cost_factor,
                                                 mocapdb_match* results, uint32_t capacity,
                                                 uint32_t* count) {
  return Guard([&] {
    MOCAPDB_REQUIRE(m != nullptr && results != nullptr && count != nullptr,
                    "matcher_lookup_candidates: matcher, results or count is null");
    MOCAPDB_REQUIRE(ValidCandidates(cost_factor, capacity),
                    "matcher_lookup_candidates: " + std::string(kCandidatesRule));
    *count = 0;
    if (rt::Status s = LookupHere(m, capacity, cost_factor); !s.ok()) {
      return Fail(MOCAPDB_ERROR_STATE, s.message());
    }
    for (size_t i = 0; i < m->found; ++i) ToC(m->candidates[i], &results[i]);
    *count = uint32_t(m->found);
    return MOCAPDB_OK;
  });
}

mocapdb_status mocapdb_matcher_request(mocapdb_matcher* m) {
  return Guard([&] {
    MOCAPDB_REQUIRE(m != nullptr, "matcher_request: matcher is null");
    if (!m->worker) return Fail(MOCAPDB_ERROR_STATE, "matcher_request: the matcher has no worker");
    if (rt::Status s = m->matcher->RequestLookup(); !s.ok()) {
      return Fail(MOCAPDB_ERROR_STATE, s.message());
    }
    return MOCAPDB_OK;
  });
}

mocapdb_status mocapdb_matcher_request_candidates(mocapdb_matcher* m, double cost_factor,
                                                  uint32_t capacity) {
  return Guard([&] {
    MOCAPDB_REQUIRE(m != nullptr, "matcher_request_candidates: matcher is null");
    MOCAPDB_REQUIRE(ValidCandidates(cost_factor, capacity),
                    "matcher_request_candidates: " + std::string(kCandidatesRule));
    if (!m->worker) {
      return Fail(MOCAPDB_ERROR_STATE, "matcher_request_candidates: the matcher has no worker");
    }
    if (rt::Status s = m->matcher->RequestLookup(capacity, cost_factor); !s.ok()) {
      return Fail(MOCAPDB_ERROR_STATE, s.message());
    }
    return MOCAPDB_OK;
  });
}

mocapdb_status mocapdb_matcher_candidates(mocapdb_matcher* m, mocapdb_match* results,
                                          uint32_t capacity, uint32_t* count) {
  return Guard([&] {
    MOCAPDB_REQUIRE(m != nullptr && results != nullptr && count != nullptr,
                    "matcher_candidates: matcher, results or count is null");
    MOCAPDB_REQUIRE(capacity >= 1 && capacity <= rt::Matcher::kMaxCandidates,
                    "matcher_candidates: capacity must be 1 to 64");
    *count = 0;
    if (m->worker) {
      if (rt::Status s = m->matcher->PollCandidates(m->candidates, &m->found); !s.ok()) {
        return RuntimeFailure(s);
      }
    }
    *count = uint32_t(std::min<size_t>(m->found, capacity));
    for (uint32_t i = 0; i < *count; ++i) ToC(m->candidates[i], &results[i]);
    return MOCAPDB_OK;
  });
}

mocapdb_status mocapdb_matcher_set_interval(mocapdb_matcher* m, uint32_t interval_frames,
                                            uint32_t candidates, double cost_factor) {
  return Guard([&] {
    MOCAPDB_REQUIRE(m != nullptr, "matcher_set_interval: matcher is null");
    MOCAPDB_REQUIRE(ValidCandidates(cost_factor, candidates),
                    "matcher_set_interval: candidates must be 1 to 64, cost_factor 0 or finite "
                    "and at least 1");
    m->interval = interval_frames;
    m->interval_candidates = candidates;
    m->interval_cost_factor = cost_factor;
    return MOCAPDB_OK;
  });
}

mocapdb_status mocapdb_matcher_result(mocapdb_matcher* m, mocapdb_match* result) {
  return Guard([&] {
    MOCAPDB_REQUIRE(m != nullptr && result != nullptr, "matcher_result: matcher or result is null");
    if (m->worker) {
      if (rt::Status s = m->matcher->Poll(&m->last); !s.ok()) {
        return RuntimeFailure(s);
      }
    }
    ToC(m->last, result);
    return MOCAPDB_OK;
  });
}

}  // extern "C"
