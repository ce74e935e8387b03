// The C interface over the runtime. Every entry point validates its arguments, runs inside
// Guard (no exception escapes), and records its error message for mocapdb_last_error.

#include <cstring>

#include "allocator.h"
#include "mocapdb/importers/bvh.h"
#include "mocapdb/runtime/root_motion.h"
#include "mocapdb/runtime/sampling.h"
#include "plugin_internal.h"

using namespace mocapdb::plugin;  // NOLINT: the plugin's internal namespace

namespace {

// Runs the prepared query of `w` and copies the hits out.
mocapdb_status Search(Workspace& w, const mocapdb_search_options* options, mocapdb_search_hit* hits,
                      uint32_t capacity, uint32_t* count, mocapdb_search_stats* stats) {
  rt::SearchStats st;
  const rt::SearchOptions o = ToRuntime(options);
  if (rt::Status s = w.searcher.Search(w.query, o, &w.hits, &st); !s.ok()) {
    return RuntimeFailure(s);
  }
  g_search_details = {sizeof(mocapdb_search_details),
                      st.groups,
                      st.groups_passed,
                      st.clips_scored,
                      st.clips_passed,
                      st.clips_matched,
                      st.clips_bounded,
                      st.clips_partial,
                      st.group_filter_ms,
                      st.clip_filter_ms,
                      st.bounds_ms,
                      st.decode_ms,
                      st.features_ms,
                      st.dtw_ms,
                      st.total_ms};
  if (w.hits.size() > capacity) {
    *count = uint32_t(w.hits.size());
    return Fail(MOCAPDB_ERROR_BUFFER_TOO_SMALL, "search: " + std::to_string(w.hits.size()) +
                                                    " hits, room for " + std::to_string(capacity));
  }
  for (size_t i = 0; i < w.hits.size(); ++i) {
    const rt::SearchHit& h = w.hits[i];
    hits[i] = {h.clip, h.score, h.dtw, h.start_frame, h.end_frame};
  }
  *count = uint32_t(w.hits.size());
  if (stats != nullptr) {
    *stats = {st.group_filter_ms, st.clip_filter_ms, st.decode_ms,    st.dtw_ms,       st.total_ms,
              st.groups,          st.groups_passed,  st.clips_passed, st.clips_matched};
  }
  return MOCAPDB_OK;
}

// Runs `prepare` (which fills w.query) and the search with a pooled workspace.
template <typename Prepare>
mocapdb_status PooledSearch(mocapdb_database* d, const mocapdb_search_options* options,
                            mocapdb_search_hit* hits, uint32_t capacity, uint32_t* count,
                            mocapdb_search_stats* stats, Prepare&& prepare) {
  g_search_details = {};  // until this search has run
  MOCAPDB_REQUIRE(d != nullptr, "search: database is null");
  MOCAPDB_REQUIRE(count != nullptr && (hits != nullptr || capacity == 0),
                  "search: hits or count is null");
  MOCAPDB_REQUIRE(
      ValidOptions(options),
      "search: bad options (struct_size, top_k, method, band, thresholds, dtw_step, flags, "
      "cost caps, eligible)");
  // The search refuses a mask of the wrong size too, but its error would reach the caller as
  // MOCAPDB_ERROR_DAMAGED (RuntimeFailure); it is the caller's argument, as in set_eligible.
  if (options != nullptr && HasMinor11(options) && options->eligible != nullptr) {
    const size_t clips = d->db->clips().size();
    MOCAPDB_REQUIRE(options->eligible_count == clips,
                    "search: eligible has " + std::to_string(options->eligible_count) +
                        " entries, the database " + std::to_string(clips) + " clips");
  }
  std::unique_ptr<Workspace> w = d->Acquire();
  mocapdb_status status = prepare(*w);
  if (status == MOCAPDB_OK) status = Search(*w, options, hits, capacity, count, stats);
  d->Release(std::move(w));
  return status;
}

}  // namespace

extern "C" {

uint32_t mocapdb_version(void) {
  return (MOCAPDB_VERSION_MAJOR << 16) | (MOCAPDB_VERSION_MINOR << 8) | MOCAPDB_VERSION_PATCH;
}

const char* mocapdb_last_error(void) { return g_error; }

mocapdb_status mocapdb_set_allocator(const mocapdb_allocator* allocator) {
  return Guard([&] {
    MOCAPDB_REQUIRE(
        allocator != nullptr && allocator->alloc != nullptr && allocator->free != nullptr,
        "set_allocator: allocator or its functions are null");
    if (!mocapdb::plugin::SetAllocator(*allocator)) {
      return Fail(MOCAPDB_ERROR_STATE,
                  "set_allocator: objects allocated by the previous allocator are alive");
    }
    return MOCAPDB_OK;
  });
}

void mocapdb_default_search_options(mocapdb_search_options* o) {
  if (o == nullptr) return;
  const rt::SearchOptions s;
  *o = {};
  o->struct_size = sizeof(mocapdb_search_options);
  o->method = MOCAPDB_METHOD_PROPOSED;
  o->group_threshold = s.group_threshold;
  o->clip_threshold = s.clip_threshold;
  o->top_k = uint32_t(s.top_k);
  o->band = s.band;
  o->exclude_clip = -1;
  o->max_candidates = uint32_t(s.max_candidates);
  o->dtw_step = uint32_t(s.dtw_step);
  o->flags = (s.use_bounds ? 0 : MOCAPDB_SEARCH_NO_BOUNDS) |
             (s.decode_parts ? 0 : MOCAPDB_SEARCH_WHOLE_CANDIDATES) |
             (s.lb_keogh ? MOCAPDB_SEARCH_LB_KEOGH : 0);
  o->max_cost = s.max_cost;
  o->cost_factor = s.cost_factor;
}

void mocapdb_default_matcher_options(mocapdb_matcher_options* o) {
  if (o == nullptr) return;
  const rt::MatcherOptions m;
  *o = {};
  o->struct_size = sizeof(mocapdb_matcher_options);
  o->window_seconds = m.window_seconds;
  o->interval_frames = 0;
  o->current_clip_bias = m.current_clip_bias;
  mocapdb_default_search_options(&o->search);
}

mocapdb_status mocapdb_clip_count(const mocapdb_database* d, uint32_t* count) {
  MOCAPDB_REQUIRE(d != nullptr && count != nullptr, "clip_count: database or count is null");
  *count = uint32_t(d->db->clips().size());
  return MOCAPDB_OK;
}

mocapdb_status mocapdb_get_clip_info(const mocapdb_database* d, uint32_t clip,
                                     mocapdb_clip_info* info) {
  MOCAPDB_REQUIRE(d != nullptr && info != nullptr, "clip_info: database or info is null");
  MOCAPDB_REQUIRE(clip < d->db->clips().size(), "clip_info: no such clip");
  const rt::DatabaseClip& c = d->db->clips()[clip];
  info->name = c.name.c_str();
  info->skeleton = c.skeleton;
  info->frame_count = c.frame_count;
  info->frame_time = c.frame_time;
  info->duration = c.frame_count > 0 ? double(c.frame_count - 1) * c.frame_time : 0.0;
  info->label_count = uint32_t(d->labels[clip].size());
  info->labels = d->labels[clip].data();
  return MOCAPDB_OK;
}

mocapdb_status mocapdb_find_clip(const mocapdb_database* d, const char* name, uint32_t* clip) {
  return Guard([&] {
    MOCAPDB_REQUIRE(d != nullptr && name != nullptr && clip != nullptr,
                    "find_clip: database, name or clip is null");
    const int found = d->db->FindClip(name);
    if (found < 0)
      return Fail(MOCAPDB_ERROR_NOT_FOUND, std::string("no clip named '") + name + "'");
    *clip = uint32_t(found);
    return MOCAPDB_OK;
  });
}

mocapdb_status mocapdb_skeleton_count(const mocapdb_database* d, uint32_t* count) {
  MOCAPDB_REQUIRE(d != nullptr && count != nullptr, "skeleton_count: database or count is null");
  *count = uint32_t(d->db->skeletons().size());
  return MOCAPDB_OK;
}

mocapdb_status mocapdb_joint_count(const mocapdb_database* d, uint32_t skeleton, uint32_t* count) {
  MOCAPDB_REQUIRE(d != nullptr && count != nullptr, "joint_count: database or count is null");
  MOCAPDB_REQUIRE(skeleton < d->db->skeletons().size(), "joint_count: no such skeleton");
  *count = uint32_t(d->db->skeletons()[skeleton].joint_count());
  return MOCAPDB_OK;
}

mocapdb_status mocapdb_get_joint_info(const mocapdb_database* d, uint32_t skeleton, uint32_t joint,
                                      mocapdb_joint_info* info) {
  MOCAPDB_REQUIRE(d != nullptr && info != nullptr, "joint_info: database or info is null");
  MOCAPDB_REQUIRE(skeleton < d->db->skeletons().size(), "joint_info: no such skeleton");
  const rt::Skeleton& sk = d->db->skeletons()[skeleton];
  MOCAPDB_REQUIRE(joint < uint32_t(sk.joint_count()), "joint_info: no such joint");
  info->name = sk.joint_names[joint].c_str();
  info->parent = sk.parents[joint];
  for (int k = 0; k < 3; ++k) info->rest_translation[k] = sk.rest_translations[joint][k];
  const Eigen::Quaternionf& q = sk.rest_rotations[joint];
  info->rest_rotation[0] = q.x(), info->rest_rotation[1] = q.y();
  info->rest_rotation[2] = q.z(), info->rest_rotation[3] = q.w();
  return MOCAPDB_OK;
}

static_assert(rt::Matcher::kFeaturePoints == 8 && rt::kEndEffectorCount == 5);
static_assert(int(rt::UpAxis::kPosY) == MOCAPDB_UP_POS_Y &&
              int(rt::UpAxis::kNegZ) == MOCAPDB_UP_NEG_Z);

mocapdb_status mocapdb_get_feature_joints(const mocapdb_database* d, uint32_t skeleton,
                                          mocapdb_feature_joints* out) {
  MOCAPDB_REQUIRE(d != nullptr && out != nullptr, "feature_joints: database or output is null");
  MOCAPDB_REQUIRE(skeleton < d->db->skeletons().size(), "feature_joints: no such skeleton");
  const rt::FeatureJoints& f = d->db->feature_joints()[skeleton];
  for (int e = 0; e < rt::kEndEffectorCount; ++e) out->joints[e] = f.effectors[size_t(e)];
  out->joints[5] = f.root, out->joints[6] = f.left_hip, out->joints[7] = f.right_hip;
  out->up_axis = int32_t(f.up);
  out->leg_length = f.leg_length;
  return MOCAPDB_OK;
}

namespace {

// sample_clip and sample_clip_in_place: the pose at `time`, as it is or in place.
mocapdb_status SamplePose(const char* name, mocapdb_database* d, uint32_t clip, double time,
                          mocapdb_transform* out, uint32_t capacity, bool in_place) {
  MOCAPDB_REQUIRE(d != nullptr && out != nullptr,
                  std::string(name) + ": database or output is null");
  MOCAPDB_REQUIRE(clip < d->db->clips().size(), std::string(name) + ": no such clip");
  MOCAPDB_REQUIRE(std::isfinite(time), std::string(name) + ": time is not finite");
  const uint32_t skeleton = d->db->clips()[clip].skeleton;
  const rt::Skeleton& sk = d->db->skeletons()[skeleton];
  if (capacity < uint32_t(sk.joint_count())) {
    return Fail(MOCAPDB_ERROR_BUFFER_TOO_SMALL,
                std::string(name) + ": the skeleton has " + std::to_string(sk.joint_count()) +
                    " joints, room for " + std::to_string(capacity));
  }
  MOCAPDB_REQUIRE(!in_place || d->db->feature_joints()[skeleton].indexed(),
                  std::string(name) + ": the clip's skeleton has no feature joints");
  std::unique_ptr<Workspace> w = d->Acquire();
  w->transforms.resize(size_t(sk.joint_count()));
  rt::Status s;
  if (in_place) {
    w->globals.resize(size_t(sk.joint_count()));
    rt::CharacterFrame frame;
    s = rt::SampleCharacterFrameJob{d->db.get(), clip, time, w->transforms, w->globals, &frame}
            .Run();
    const rt::FeatureJoints& joints = d->db->feature_joints()[skeleton];
    if (s.ok()) rt::MovePose(sk, frame, rt::ReferenceFrame(joints.up), w->transforms);
  } else {
    s = rt::SampleClipJob{d->db.get(), clip, time, w->transforms}.Run();
  }
  if (s.ok()) {
    for (size_t j = 0; j < w->transforms.size(); ++j) {
      const rt::JointTransform& t = w->transforms[j];
      for (int k = 0; k < 3; ++k) out[j].translation[k] = t.translation[k];
      out[j].rotation[0] = t.rotation.x(), out[j].rotation[1] = t.rotation.y();
      out[j].rotation[2] = t.rotation.z(), out[j].rotation[3] = t.rotation.w();
    }
  }
  d->Release(std::move(w));
  return s.ok() ? MOCAPDB_OK : RuntimeFailure(s);
}

}  // namespace

mocapdb_status mocapdb_sample_clip(mocapdb_database* d, uint32_t clip, double time,
                                   mocapdb_transform* out, uint32_t capacity) {
  return Guard([&] { return SamplePose("sample_clip", d, clip, time, out, capacity, false); });
}

mocapdb_status mocapdb_sample_clip_in_place(mocapdb_database* d, uint32_t clip, double time,
                                            mocapdb_transform* out, uint32_t capacity) {
  return Guard(
      [&] { return SamplePose("sample_clip_in_place", d, clip, time, out, capacity, true); });
}

mocapdb_status mocapdb_sample_root_motion(mocapdb_database* d, uint32_t clip, double from_time,
                                          double to_time, mocapdb_root_motion* motion) {
  return Guard([&] {
    MOCAPDB_REQUIRE(d != nullptr && motion != nullptr,
                    "sample_root_motion: database or output is null");
    MOCAPDB_REQUIRE(clip < d->db->clips().size(), "sample_root_motion: no such clip");
    MOCAPDB_REQUIRE(std::isfinite(from_time) && std::isfinite(to_time),
                    "sample_root_motion: a time is not finite");
    const uint32_t skeleton = d->db->clips()[clip].skeleton;
    MOCAPDB_REQUIRE(d->db->feature_joints()[skeleton].indexed(),
                    "sample_root_motion: the clip's skeleton has no feature joints");
    const size_t joints = size_t(d->db->skeletons()[skeleton].joint_count());
    std::unique_ptr<Workspace> w = d->Acquire();
    w->transforms.resize(joints);
    w->globals.resize(joints);
    rt::RootMotion m;
    const rt::Status s = rt::SampleRootMotionJob{d->db.get(),   clip,       from_time, to_time,
                                                 w->transforms, w->globals, &m}
                             .Run();
    d->Release(std::move(w));
    if (!s.ok()) return RuntimeFailure(s);
    *motion = {m.forward, m.left, m.turn};
    return MOCAPDB_OK;
  });
}

mocapdb_status mocapdb_prefetch(mocapdb_database* d, uint32_t clip, double time, double seconds) {
  return Guard([&] {
    MOCAPDB_REQUIRE(d != nullptr, "prefetch: database is null");
    MOCAPDB_REQUIRE(clip < d->db->clips().size(), "prefetch: no such clip");
    if (rt::Status s = rt::PrefetchClip(*d->db, clip, time, seconds); !s.ok()) {
      return RuntimeFailure(s);
    }
    return MOCAPDB_OK;
  });
}

mocapdb_status mocapdb_search_clip(mocapdb_database* d, uint32_t clip, uint32_t first_frame,
                                   uint32_t end_frame, const mocapdb_search_options* options,
                                   mocapdb_search_hit* hits, uint32_t capacity, uint32_t* count,
                                   mocapdb_search_stats* stats) {
  return Guard([&] {
    return PooledSearch(d, options, hits, capacity, count, stats, [&](Workspace& w) {
      MOCAPDB_REQUIRE(clip < d->db->clips().size(), "search_clip: no such clip");
      const rt::FrameRange range{first_frame,
                                 end_frame == 0 ? rt::FrameRange::kAllFrames : end_frame};
      if (rt::Status s = rt::PrepareQuery(*d->db, clip, range, &w.query); !s.ok()) {
        return RuntimeFailure(s, MOCAPDB_ERROR_INVALID_ARGUMENT);
      }
      return MOCAPDB_OK;
    });
  });
}

mocapdb_status mocapdb_search_file(mocapdb_database* d, const char* path,
                                   const mocapdb_search_options* options, mocapdb_search_hit* hits,
                                   uint32_t capacity, uint32_t* count,
                                   mocapdb_search_stats* stats) {
  return Guard([&] {
    return PooledSearch(d, options, hits, capacity, count, stats, [&](Workspace& w) {
      MOCAPDB_REQUIRE(path != nullptr, "search_file: path is null");
      // BVH only: the plugin carries no glTF parser (bake glTF files, or pass their frames).
      rt::Clip clip;
      if (rt::Status s = mocapdb::importers::ReadBvhFile(path, &clip); !s.ok()) {
        return Fail(MOCAPDB_ERROR_IO, s.message());
      }
      if (rt::Status s = rt::PrepareQuery(*d->db, clip, {}, {}, &w.query); !s.ok()) {
        return Fail(MOCAPDB_ERROR_INVALID_ARGUMENT, std::string(path) + ": " + s.message());
      }
      return MOCAPDB_OK;
    });
  });
}

mocapdb_status mocapdb_search_poses(mocapdb_database* d, uint32_t skeleton,
                                    const mocapdb_transform* poses, uint32_t joint_count,
                                    uint32_t frame_count, double frame_time,
                                    const mocapdb_search_options* options, mocapdb_search_hit* hits,
                                    uint32_t capacity, uint32_t* count,
                                    mocapdb_search_stats* stats) {
  return Guard([&] {
    return PooledSearch(d, options, hits, capacity, count, stats, [&](Workspace& w) {
      MOCAPDB_REQUIRE(skeleton < d->db->skeletons().size(), "search_poses: no such skeleton");
      const rt::Skeleton& sk = d->db->skeletons()[skeleton];
      MOCAPDB_REQUIRE(poses != nullptr && joint_count == uint32_t(sk.joint_count()),
                      "search_poses: poses are null or not on the skeleton's joints");
      MOCAPDB_REQUIRE(frame_count >= 2, "search_poses: needs at least 2 poses");
      MOCAPDB_REQUIRE(frame_time > 0 && std::isfinite(frame_time), "search_poses: bad frame time");
      // The poses go through a matcher-style history: features from local transforms.
      rt::FeatureStore none;
      rt::MatcherOptions mo;
      mo.skeleton = skeleton;
      mo.window_seconds = double(frame_count - 1) * frame_time;
      mo.max_pose_rate = 1.0 / frame_time;
      rt::Matcher history(*d->db, none, mo);
      w.transforms.resize(joint_count);
      for (uint32_t f = 0; f < frame_count; ++f) {
        for (uint32_t j = 0; j < joint_count; ++j)
          ToRuntime(poses[size_t(f) * joint_count + j], &w.transforms[j]);
        if (rt::Status s = history.PushPose(w.transforms, f == 0 ? 0.0 : frame_time); !s.ok()) {
          return Fail(MOCAPDB_ERROR_INVALID_ARGUMENT,
                      "search_poses: pose " + std::to_string(f) + ": " + s.message());
        }
      }
      if (rt::Status s = history.WindowQuery(&w.query); !s.ok()) {
        return Fail(MOCAPDB_ERROR_INVALID_ARGUMENT, s.message());
      }
      return MOCAPDB_OK;
    });
  });
}

mocapdb_status mocapdb_last_search_details(mocapdb_search_details* details) {
  return Guard([&] {
    MOCAPDB_REQUIRE(details != nullptr, "last_search_details: details is null");
    MOCAPDB_REQUIRE(details->struct_size >= offsetof(mocapdb_search_details, groups_passed),
                    "last_search_details: struct_size is too small");
    mocapdb_search_details out = g_search_details;
    out.struct_size = details->struct_size;
    // A caller built against an older header has a shorter struct: only what fits is written.
    std::memcpy(details, &out, std::min<size_t>(details->struct_size, sizeof out));
    return MOCAPDB_OK;
  });
}

mocapdb_status mocapdb_get_api(uint32_t api_version, const mocapdb_api** api) {
  static const mocapdb_api table = {mocapdb_version(),
                                    mocapdb_version,
                                    mocapdb_last_error,
                                    mocapdb_set_allocator,
                                    mocapdb_default_search_options,
                                    mocapdb_default_matcher_options,
                                    mocapdb_open,
                                    mocapdb_close,
                                    mocapdb_clip_count,
                                    mocapdb_get_clip_info,
                                    mocapdb_find_clip,
                                    mocapdb_skeleton_count,
                                    mocapdb_joint_count,
                                    mocapdb_get_joint_info,
                                    mocapdb_sample_clip,
                                    mocapdb_prefetch,
                                    mocapdb_search_clip,
                                    mocapdb_search_file,
                                    mocapdb_search_poses,
                                    mocapdb_matcher_create,
                                    mocapdb_matcher_destroy,
                                    mocapdb_matcher_push_pose,
                                    mocapdb_matcher_set_current,
                                    mocapdb_matcher_lookup,
                                    mocapdb_matcher_request,
                                    mocapdb_matcher_result,
                                    mocapdb_get_feature_joints,
                                    mocapdb_matcher_push_points,
                                    mocapdb_open_memory,
                                    mocapdb_open_reader,
                                    mocapdb_get_stats,
                                    mocapdb_trim_cache,
                                    mocapdb_last_search_details,
                                    mocapdb_matcher_set_eligible,
                                    mocapdb_sample_root_motion,
                                    mocapdb_sample_clip_in_place,
                                    mocapdb_matcher_lookup_candidates,
                                    mocapdb_matcher_request_candidates,
                                    mocapdb_matcher_candidates,
                                    mocapdb_matcher_set_interval};
  if (api == nullptr) return Fail(MOCAPDB_ERROR_INVALID_ARGUMENT, "get_api: api is null");
  *api = nullptr;
  const uint32_t major = api_version >> 16, minor = api_version & 0xFFFF;
  if (major != MOCAPDB_VERSION_MAJOR || minor > MOCAPDB_VERSION_MINOR) {
    return Fail(MOCAPDB_ERROR_VERSION, "get_api: the caller wants API " + std::to_string(major) +
                                           "." + std::to_string(minor) + ", this library has " +
                                           std::to_string(MOCAPDB_VERSION_MAJOR) + "." +
                                           std::to_string(MOCAPDB_VERSION_MINOR));
  }
  *api = &table;
  return MOCAPDB_OK;
}

}  // extern "C"
