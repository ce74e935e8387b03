/* mocapdb engine plugin: a stable C interface over the runtime (docs/integration.md).
 *
 * C99. Opaque handles; every function returns a mocapdb_status; mocapdb_last_error() gives the
 * calling thread's last error message. No C++ exception crosses this interface. Strings and
 * arrays returned by the library stay valid while their database is open.
 *
 * Load it with dlopen/LoadLibrary and call mocapdb_get_api(MOCAPDB_API_VERSION, &api): the
 * table of function pointers is returned only when the library implements that API version
 * (same major, at least that minor); link it directly and call the functions by name otherwise.
 */
#ifndef MOCAPDB_MOCAPDB_H_
#define MOCAPDB_MOCAPDB_H_

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define MOCAPDB_VERSION_MAJOR 0
/* Minor 2: feature joints, matcher_push_points; 3: open_memory, open_reader; 4: get_stats,
 * trim_cache; 5: search options max_candidates, dtw_step and flags; 6: last_search_details;
 * 7: matcher_set_eligible; 8: sample_root_motion, sample_clip_in_place,
 * matcher_lookup_candidates; 9: search options max_cost and cost_factor,
 * matcher_request_candidates, matcher_candidates; 10: matcher_set_interval, and
 * matcher_candidates on a matcher without a worker; 11: search options eligible and
 * eligible_count. */
#define MOCAPDB_VERSION_MINOR 11
#define MOCAPDB_VERSION_PATCH 0
/* major << 16 | minor: what a caller built against this header asks for. */
#define MOCAPDB_API_VERSION ((MOCAPDB_VERSION_MAJOR << 16) | MOCAPDB_VERSION_MINOR)

#if defined(_WIN32)
#define MOCAPDB_EXPORT __declspec(dllexport)
#else
#define MOCAPDB_EXPORT __attribute__((visibility("default")))
#endif

typedef enum mocapdb_status {
  MOCAPDB_OK = 0,
  MOCAPDB_ERROR_INVALID_ARGUMENT = 1, /* null handle or pointer, index out of range, bad value */
  MOCAPDB_ERROR_VERSION = 2,          /* the library does not implement the requested API */
  MOCAPDB_ERROR_IO = 3,               /* a file could not be opened or read */
  MOCAPDB_ERROR_DAMAGED = 4,          /* a database or file failed its checks */
  MOCAPDB_ERROR_BUFFER_TOO_SMALL = 5, /* the caller's buffer cannot hold the result */
  MOCAPDB_ERROR_NOT_FOUND = 6,        /* no such clip, or no result yet */
  MOCAPDB_ERROR_OUT_OF_MEMORY = 7,    /* the allocator returned null */
  MOCAPDB_ERROR_STATE = 8,            /* a call that is not valid now (allocator after open...) */
  MOCAPDB_ERROR_INTERNAL = 9
} mocapdb_status;

/* The engine's allocator. Set it before anything else; the library then allocates only through
 * it (except the operating system's own thread and file structures). alloc must return memory
 * aligned to `alignment` (a power of two, at most 4096) or NULL. Both functions are called from
 * any thread that calls the library and from matcher worker threads: they must be thread-safe. */
typedef struct mocapdb_allocator {
  void* (*alloc)(void* user, size_t size, size_t alignment);
  void (*free)(void* user, void* pointer);
  void* user;
} mocapdb_allocator;

typedef struct mocapdb_database mocapdb_database;
typedef struct mocapdb_matcher mocapdb_matcher;

typedef struct mocapdb_open_options {
  size_t cache_bytes; /* decoded-clip cache budget; 0: 64 MiB */
} mocapdb_open_options;

/* A database behind the engine's own file system (API 0.3). The library reads the index when
 * the database opens and a clip's compressed data when the clip is decoded, from every thread
 * that uses the database and from matcher workers, at once: `read` must be thread-safe. Every
 * byte read is checked against the database's hashes. */
typedef struct mocapdb_reader {
  uint64_t size; /* bytes of the database */
  /* Copies `count` bytes at `offset` (always within `size`) to `out`; 0 on success, anything
   * else fails the call that needed them with MOCAPDB_ERROR_IO. */
  int (*read)(void* user, uint64_t offset, uint64_t count, void* out);
  /* Called once, when the database is closed or its open fails (may be NULL). */
  void (*release)(void* user);
  void* user;
} mocapdb_reader;

typedef struct mocapdb_label {
  const char* key;
  const char* value;
} mocapdb_label;

typedef struct mocapdb_clip_info {
  const char* name;
  uint32_t skeleton;
  uint32_t frame_count;
  double frame_time; /* seconds */
  double duration;   /* seconds: (frame_count - 1) * frame_time */
  uint32_t label_count;
  const mocapdb_label* labels;
} mocapdb_clip_info;

typedef struct mocapdb_joint_info {
  const char* name;
  int32_t parent; /* -1 for a root; parents come before children */
  float rest_translation[3];
  float rest_rotation[4]; /* quaternion x, y, z, w */
} mocapdb_joint_info;

/* The world's up direction in a skeleton's model space. */
typedef enum mocapdb_up_axis {
  MOCAPDB_UP_POS_X = 0,
  MOCAPDB_UP_POS_Y = 1,
  MOCAPDB_UP_POS_Z = 2,
  MOCAPDB_UP_NEG_X = 3,
  MOCAPDB_UP_NEG_Y = 4,
  MOCAPDB_UP_NEG_Z = 5
} mocapdb_up_axis;

/* What a database skeleton's features are measured on (docs/motion_index.md): its joints (indices)
 * left hand, right hand, left foot, right foot, head, pelvis (the features' origin), left hip and
 * right hip, in that order; its up axis (mocapdb_up_axis); its leg length, the features' unit
 * (pelvis to foot along the bones, in the skeleton's units). A skeleton on which the baker found
 * no hands, feet and head (a prop, a camera) has all eight joints -1 and leg length 0: its clips
 * play and stream but are never searched, and a matcher on it cannot be created. */
typedef struct mocapdb_feature_joints {
  int32_t joints[8];
  int32_t up_axis;
  float leg_length;
} mocapdb_feature_joints;

/* A joint's local transform: translation and unit quaternion (x, y, z, w). */
typedef struct mocapdb_transform {
  float translation[3];
  float rotation[4];
} mocapdb_transform;

/* How a character moves between two times of a clip (API 0.8), in its own terms at the first:
 * over the ground `forward` and `left` (the skeleton's units) and `turn` radians about the up
 * axis, counterclockwise seen from above (positive turns left), in [-pi, pi]. */
typedef struct mocapdb_root_motion {
  float forward;
  float left;
  float turn;
} mocapdb_root_motion;

typedef enum mocapdb_method {
  MOCAPDB_METHOD_PROPOSED = 0, /* group filter, clip filter, DTW on the candidates */
  MOCAPDB_METHOD_NOFILTER = 1, /* DTW against every clip */
  MOCAPDB_METHOD_NODTW = 2     /* the filters alone, ranked by EigenDis */
} mocapdb_method;

typedef struct mocapdb_search_options {
  uint32_t struct_size; /* sizeof(mocapdb_search_options): lets the struct grow compatibly */
  mocapdb_method method;
  double group_threshold; /* FilterThrLel1, 0.2 */
  double clip_threshold;  /* FilterThrLel2, 0.45 */
  uint32_t top_k;         /* 5 */
  double band;            /* Sakoe-Chiba radius, fraction of the matched length: 0.1 */
  int32_t exclude_clip;   /* -1: none */
  /* Minor 5. Read only when struct_size covers all four (a struct from an older header gets
   * their defaults), so what was padding in minor 4 never counts. */
  uint32_t reserved;       /* 0 */
  uint32_t max_candidates; /* at most this many candidates, the best EigenDis scores, reach DTW;
                            * 0: all that pass the thresholds. The latency knob (README,
                            * configuration "fast") */
  uint32_t dtw_step;       /* DTW compares every dtw_step-th frame of the shorter curve, 1 to
                            * 64 (others are refused): 2 */
  uint32_t flags;          /* MOCAPDB_SEARCH_*: 0 */
  /* Minor 9. Read only when struct_size covers both (the 4 bytes before them are padding). The
   * hits are exactly the uncapped ones below the caps; the caps let the bounds and DTW give up
   * on clips early, so a capped search does less work (docs/search.md, "Cost caps"). */
  double max_cost;    /* only hits whose DTW cost is below this, above 0: INFINITY (no cap) */
  double cost_factor; /* only hits costing at most this many times the best one, at least 1;
                       * 0: no cap */
  /* Minor 11. Read only when struct_size covers both. One byte per clip of the database, 0 =
   * never a hit (a search among one label's clips: mocapdb_get_clip_info has the labels), and
   * eligible_count the clip count; NULL and 0: every clip. Read during the call only. Not in a
   * matcher's options (matcher_create refuses it): a matcher has label_key and
   * matcher_set_eligible. */
  const uint8_t* eligible;
  uint32_t eligible_count;
} mocapdb_search_options;

/* mocapdb_search_options.flags. The defaults give the hits plain DTW gives; NO_BOUNDS and
 * WHOLE_CANDIDATES only cost time (to measure what the bounds and partial decoding buy), and
 * LB_KEOGH adds a bound before each window's DTW (the same hits; slower on the Bandai sets). */
#define MOCAPDB_SEARCH_NO_BOUNDS 1u        /* decode every candidate: no stored-bound skipping */
#define MOCAPDB_SEARCH_WHOLE_CANDIDATES 2u /* decode long candidates whole, not in parts */
#define MOCAPDB_SEARCH_LB_KEOGH 4u         /* LB_Keogh before each window's DTW */

typedef struct mocapdb_search_hit {
  uint32_t clip;
  double score; /* EigenDis */
  double dtw;   /* per compared frame, squared leg lengths; NaN for MOCAPDB_METHOD_NODTW */
  uint32_t start_frame, end_frame;
} mocapdb_search_hit;

/* clips_matched: candidates decoded and matched by DTW; the other clips_passed - clips_matched
 * were skipped by the feature bounds stored in the database, never decoded. */
typedef struct mocapdb_search_stats {
  double group_filter_ms, clip_filter_ms, decode_ms, dtw_ms, total_ms;
  uint32_t groups, groups_passed, clips_passed, clips_matched;
} mocapdb_search_stats;

/* The calling thread's last search, every step (API 0.6): what mocapdb_search_stats holds and
 * what it has no room for (it has no struct_size, so it cannot grow). Set struct_size to
 * sizeof(mocapdb_search_details): a later library appends fields and writes only those that fit.
 * Each mocapdb_search_clip, _file and _poses call sets it, to its search's numbers when the
 * search ran (also when its hits did not fit the buffer), to zeros when it failed; zeros before
 * the first. Matchers' lookups do not set it. */
typedef struct mocapdb_search_details {
  uint32_t struct_size;
  uint32_t groups, groups_passed; /* in the index; kept by the group filter */
  uint32_t clips_scored;          /* clips of the kept groups, scored by the clip filter */
  uint32_t clips_passed;          /* candidates: kept by both filters */
  uint32_t clips_matched;         /* decoded (whole or in parts) and matched by DTW */
  uint32_t clips_bounded;         /* skipped by the bounds stored in the database, never decoded */
  uint32_t clips_partial;         /* of clips_matched, long ones matched only in parts */
  double group_filter_ms, clip_filter_ms, bounds_ms, decode_ms, features_ms, dtw_ms, total_ms;
} mocapdb_search_details;

typedef struct mocapdb_matcher_options {
  uint32_t struct_size;     /* sizeof(mocapdb_matcher_options) */
  uint32_t skeleton;        /* the database skeleton the poses are on: 0 */
  double window_seconds;    /* 1.0 */
  uint32_t interval_frames; /* look up every N pushed poses; 0: only on request */
  int32_t use_worker;       /* 1: lookups run on a thread the matcher owns, results polled */
  double current_clip_bias; /* cost factor for the clip playing: 0.9 */
  const char* label_key;    /* with label_value: only clips with that label (NULL: all) */
  const char* label_value;
  mocapdb_search_options search;
} mocapdb_matcher_options;

typedef struct mocapdb_match {
  int32_t found;
  uint32_t clip;
  uint32_t frame; /* the clip frame that matches the newest pose */
  double cost;
  double search_ms;
  uint64_t sequence; /* increases with every finished lookup */
} mocapdb_match;

/* Library */
MOCAPDB_EXPORT uint32_t mocapdb_version(void); /* major << 16 | minor << 8 | patch */
MOCAPDB_EXPORT const char* mocapdb_last_error(void);
MOCAPDB_EXPORT mocapdb_status mocapdb_set_allocator(const mocapdb_allocator* allocator);
MOCAPDB_EXPORT void mocapdb_default_search_options(mocapdb_search_options* options);
MOCAPDB_EXPORT void mocapdb_default_matcher_options(mocapdb_matcher_options* options);

/* Databases */
MOCAPDB_EXPORT mocapdb_status mocapdb_open(const char* path, const mocapdb_open_options* options,
                                           mocapdb_database** database);
/* A database in memory, an asset the engine loaded or mapped (API 0.3): `data` must stay valid
 * and unchanged until mocapdb_close. They are not copied: opening copies the index out of them,
 * clips are decoded from them in place (after their hashes are checked). */
MOCAPDB_EXPORT mocapdb_status mocapdb_open_memory(const void* data, size_t size,
                                                  const mocapdb_open_options* options,
                                                  mocapdb_database** database);
/* A database read through the engine's reader (API 0.3); `*reader` is copied. */
MOCAPDB_EXPORT mocapdb_status mocapdb_open_reader(const mocapdb_reader* reader,
                                                  const mocapdb_open_options* options,
                                                  mocapdb_database** database);
MOCAPDB_EXPORT mocapdb_status mocapdb_close(mocapdb_database* database);
MOCAPDB_EXPORT mocapdb_status mocapdb_clip_count(const mocapdb_database* database, uint32_t* count);
MOCAPDB_EXPORT mocapdb_status mocapdb_get_clip_info(const mocapdb_database* database, uint32_t clip,
                                                    mocapdb_clip_info* info);
MOCAPDB_EXPORT mocapdb_status mocapdb_find_clip(const mocapdb_database* database, const char* name,
                                                uint32_t* clip);
MOCAPDB_EXPORT mocapdb_status mocapdb_skeleton_count(const mocapdb_database* database,
                                                     uint32_t* count);
MOCAPDB_EXPORT mocapdb_status mocapdb_joint_count(const mocapdb_database* database,
                                                  uint32_t skeleton, uint32_t* count);
MOCAPDB_EXPORT mocapdb_status mocapdb_get_joint_info(const mocapdb_database* database,
                                                     uint32_t skeleton, uint32_t joint,
                                                     mocapdb_joint_info* info);
MOCAPDB_EXPORT mocapdb_status mocapdb_get_feature_joints(const mocapdb_database* database,
                                                         uint32_t skeleton,
                                                         mocapdb_feature_joints* joints);

/* Streaming playback: the pose at `time` seconds, interpolated, decoding only the blocks that
 * hold it (through the cache); `capacity` transforms at `out`, at least the joint count. */
MOCAPDB_EXPORT mocapdb_status mocapdb_sample_clip(mocapdb_database* database, uint32_t clip,
                                                  double time, mocapdb_transform* out,
                                                  uint32_t capacity);
MOCAPDB_EXPORT mocapdb_status mocapdb_prefetch(mocapdb_database* database, uint32_t clip,
                                               double time, double seconds);

/* Root motion (API 0.8), for a character moved by its motion: where it stands is its pelvis (the
 * feature root) on the ground, which way it faces is across its hips (mocapdb_feature_joints).
 * sample_root_motion gives the step from `from_time` to `to_time` (the times as sample_clip
 * takes them: add it to the character's transform each tick); sample_clip_in_place gives the
 * pose at `time` standing at the origin on the ground, facing the skeleton's reference forward
 * (+Z for +Y up, docs/integration.md). At a transition the next clip's in-place pose then starts
 * where the character stands. A skeleton without feature joints is an invalid argument. */
MOCAPDB_EXPORT mocapdb_status mocapdb_sample_root_motion(mocapdb_database* database, uint32_t clip,
                                                         double from_time, double to_time,
                                                         mocapdb_root_motion* motion);
MOCAPDB_EXPORT mocapdb_status mocapdb_sample_clip_in_place(mocapdb_database* database,
                                                           uint32_t clip, double time,
                                                           mocapdb_transform* out,
                                                           uint32_t capacity);

/* What an open database has done since it opened and what it holds (API 0.4), for an engine's
 * memory and I/O counters. Set struct_size to sizeof(mocapdb_database_stats): a later library
 * appends fields and writes only those that fit. Each counter is exact; read while other
 * threads use the database, they are read one after the other, not as one snapshot. */
typedef struct mocapdb_database_stats {
  uint32_t struct_size;
  uint32_t reserved;       /* written as 0 */
  uint64_t reads;          /* calls to the file or reader (index, clip data, format records);
                              open_memory's clips are decoded in place, not read */
  uint64_t bytes_read;     /* what those calls returned */
  uint64_t decodes;        /* whole clips, search channels and restart blocks decoded into
                              the cache, and parts of long clips a search decodes (the
                              matchers' feature curves, decoded once from every clip, show in
                              reads and feature_bytes) */
  uint64_t values_decoded; /* the floats those decodes wrote */
  uint64_t cache_hits;     /* decoded values served from the cache instead */
  uint64_t evictions;      /* cache entries pushed out by the budget or trim_cache */
  uint64_t cache_bytes;    /* the cache's use now: decoded values and checked clip data */
  uint64_t cache_entries;
  uint64_t cache_budget;  /* mocapdb_open_options.cache_bytes */
  uint64_t feature_bytes; /* the matchers' feature curves (built by the first matcher_create) */
  uint64_t scratch_bytes; /* decoder scratch kept for the next decodes (trim_cache(db, 0) frees
                             it) */
} mocapdb_database_stats;
MOCAPDB_EXPORT mocapdb_status mocapdb_get_stats(const mocapdb_database* database,
                                                mocapdb_database_stats* stats);
/* Evicts the least recently used cache entries until at most `max_bytes` are in use (0: all,
 * and the pooled decoder scratch), for memory pressure; the budget stays. What was already
 * returned is not affected. */
MOCAPDB_EXPORT mocapdb_status mocapdb_trim_cache(mocapdb_database* database, size_t max_bytes);

/* Search (the three-step query). Results: at most `capacity` hits at `hits`, `*count` written;
 * `stats` may be NULL. The query is frames [first_frame, end_frame) of a database clip
 * (end_frame 0: to its end), a motion file (BVH; its feature joints and up axis found as
 * `mocapdb query` finds them), or the caller's frames: `frame_count` poses of `joint_count` local
 * transforms each, on a database skeleton, `frame_time` seconds apart. */
MOCAPDB_EXPORT mocapdb_status mocapdb_search_clip(mocapdb_database* database, uint32_t clip,
                                                  uint32_t first_frame, uint32_t end_frame,
                                                  const mocapdb_search_options* options,
                                                  mocapdb_search_hit* hits, uint32_t capacity,
                                                  uint32_t* count, mocapdb_search_stats* stats);
MOCAPDB_EXPORT mocapdb_status mocapdb_search_file(mocapdb_database* database, const char* path,
                                                  const mocapdb_search_options* options,
                                                  mocapdb_search_hit* hits, uint32_t capacity,
                                                  uint32_t* count, mocapdb_search_stats* stats);
MOCAPDB_EXPORT mocapdb_status mocapdb_search_poses(mocapdb_database* database, uint32_t skeleton,
                                                   const mocapdb_transform* poses,
                                                   uint32_t joint_count, uint32_t frame_count,
                                                   double frame_time,
                                                   const mocapdb_search_options* options,
                                                   mocapdb_search_hit* hits, uint32_t capacity,
                                                   uint32_t* count, mocapdb_search_stats* stats);

MOCAPDB_EXPORT mocapdb_status mocapdb_last_search_details(mocapdb_search_details* details);

/* Motion matching. Feed the character's pose (local transforms on the skeleton) every frame. */
MOCAPDB_EXPORT mocapdb_status mocapdb_matcher_create(mocapdb_database* database,
                                                     const mocapdb_matcher_options* options,
                                                     mocapdb_matcher** matcher);
MOCAPDB_EXPORT mocapdb_status mocapdb_matcher_destroy(mocapdb_matcher* matcher);
MOCAPDB_EXPORT mocapdb_status mocapdb_matcher_push_pose(mocapdb_matcher* matcher,
                                                        const mocapdb_transform* pose,
                                                        uint32_t joint_count, double dt);
/* A pose of a character on a rig of its own, with no retargeting to the database skeleton: the
 * model-space positions (x, y, z: 24 floats) of its eight points in mocapdb_feature_joints'
 * order, its leg length in the same units and its up axis. The features are in leg lengths, so
 * the rig, its size and its units need not be the database's. Non-finite points are an error. */
MOCAPDB_EXPORT mocapdb_status mocapdb_matcher_push_points(mocapdb_matcher* matcher,
                                                          const float* points, float leg_length,
                                                          int32_t up_axis, double dt);
/* The clip playing (-1: none) and its frame now (-1: unknown): the bias goes to that clip, and
 * the window ending at that frame is matched first, which bounds every other match early. */
MOCAPDB_EXPORT mocapdb_status mocapdb_matcher_set_current(mocapdb_matcher* matcher, int32_t clip,
                                                          int32_t frame);
/* Which clips the matcher's lookups may return (API 0.7): `clip_count` entries, one per clip of
 * the database, 0 = never (clips the creation's label filter leaves out stay out); NULL: every
 * clip the label filter allows. Copied, so the host may reuse its buffer, and a lookup already
 * running on the worker keeps the mask it started with. For example, near the end of the clip
 * playing, that clip: its own best window is the one playing, with nothing after it. */
MOCAPDB_EXPORT mocapdb_status mocapdb_matcher_set_eligible(mocapdb_matcher* matcher,
                                                           const uint8_t* eligible,
                                                           uint32_t clip_count);
/* Looks up now, on the calling thread. */
MOCAPDB_EXPORT mocapdb_status mocapdb_matcher_lookup(mocapdb_matcher* matcher,
                                                     mocapdb_match* result);
/* Looks up now, on the calling thread, the best continuations (API 0.8): up to `capacity` (1 to
 * 64) matches, best first, one per clip (each its best window), `*count` of them found, all with
 * one new sequence number; the first is what matcher_lookup gives. With `cost_factor` >= 1 only
 * those costing at most that many times the best one (2: twice its cost), which is much faster
 * than the capacity-th best alone (the search prunes against the cap once it has a match); 0:
 * the matcher's search options' cost_factor (by default none). For a game that chooses among the
 * close ones by a goal of its own, such as where each goes: sample_root_motion from the match's
 * frame a moment ahead. */
MOCAPDB_EXPORT mocapdb_status mocapdb_matcher_lookup_candidates(mocapdb_matcher* matcher,
                                                                double cost_factor,
                                                                mocapdb_match* results,
                                                                uint32_t capacity, uint32_t* count);
/* Asks the worker to look up now (use_worker matchers). */
MOCAPDB_EXPORT mocapdb_status mocapdb_matcher_request(mocapdb_matcher* matcher);
/* The latest finished lookup (from push_pose's interval or a request); found = 0 before any. */
MOCAPDB_EXPORT mocapdb_status mocapdb_matcher_result(mocapdb_matcher* matcher,
                                                     mocapdb_match* result);
/* matcher_lookup_candidates on the worker (API 0.9, use_worker matchers): asks it to look up the
 * best `capacity` (1 to 64) continuations of the window now, with `cost_factor` as there, so that
 * a game that steers need not wait for them on its own thread. */
MOCAPDB_EXPORT mocapdb_status mocapdb_matcher_request_candidates(mocapdb_matcher* matcher,
                                                                 double cost_factor,
                                                                 uint32_t capacity);
/* The latest finished lookup's matches, best first (API 0.9): up to `capacity`, `*count` of
 * them, as many as that lookup found (one for matcher_request or matcher_lookup, as many as an
 * interval lookup asks for: matcher_set_interval); 0 before any. A use_worker matcher gives its
 * worker's latest; one without a worker (API 0.10; before, MOCAPDB_ERROR_STATE) the latest on
 * the calling thread: matcher_lookup's, matcher_lookup_candidates' or push_pose's interval
 * lookup's. Their sequence, the same for all, tells whether they are new; matcher_result gives
 * the first. */
MOCAPDB_EXPORT mocapdb_status mocapdb_matcher_candidates(mocapdb_matcher* matcher,
                                                         mocapdb_match* results, uint32_t capacity,
                                                         uint32_t* count);
/* What push_pose's interval lookups look for (API 0.10): every `interval_frames` pushed poses
 * (0: none; the options' interval_frames is the setting until this is called) the best
 * `candidates` (1 to 64) continuations, with `cost_factor` as in matcher_lookup_candidates, on the
 * worker of a use_worker matcher and on the calling thread otherwise; matcher_candidates reads
 * them, matcher_result the first. The options' setting is (interval_frames, 1, 0). */
MOCAPDB_EXPORT mocapdb_status mocapdb_matcher_set_interval(mocapdb_matcher* matcher,
                                                           uint32_t interval_frames,
                                                           uint32_t candidates, double cost_factor);

/* The function table, for hosts that load the library at run time. */
typedef struct mocapdb_api {
  uint32_t version; /* the library's mocapdb_version() */
  uint32_t (*version_fn)(void);
  const char* (*last_error)(void);
  mocapdb_status (*set_allocator)(const mocapdb_allocator*);
  void (*default_search_options)(mocapdb_search_options*);
  void (*default_matcher_options)(mocapdb_matcher_options*);
  mocapdb_status (*open)(const char*, const mocapdb_open_options*, mocapdb_database**);
  mocapdb_status (*close)(mocapdb_database*);
  mocapdb_status (*clip_count)(const mocapdb_database*, uint32_t*);
  mocapdb_status (*clip_info)(const mocapdb_database*, uint32_t, mocapdb_clip_info*);
  mocapdb_status (*find_clip)(const mocapdb_database*, const char*, uint32_t*);
  mocapdb_status (*skeleton_count)(const mocapdb_database*, uint32_t*);
  mocapdb_status (*joint_count)(const mocapdb_database*, uint32_t, uint32_t*);
  mocapdb_status (*joint_info)(const mocapdb_database*, uint32_t, uint32_t, mocapdb_joint_info*);
  mocapdb_status (*sample_clip)(mocapdb_database*, uint32_t, double, mocapdb_transform*, uint32_t);
  mocapdb_status (*prefetch)(mocapdb_database*, uint32_t, double, double);
  mocapdb_status (*search_clip)(mocapdb_database*, uint32_t, uint32_t, uint32_t,
                                const mocapdb_search_options*, mocapdb_search_hit*, uint32_t,
                                uint32_t*, mocapdb_search_stats*);
  mocapdb_status (*search_file)(mocapdb_database*, const char*, const mocapdb_search_options*,
                                mocapdb_search_hit*, uint32_t, uint32_t*, mocapdb_search_stats*);
  mocapdb_status (*search_poses)(mocapdb_database*, uint32_t, const mocapdb_transform*, uint32_t,
                                 uint32_t, double, const mocapdb_search_options*,
                                 mocapdb_search_hit*, uint32_t, uint32_t*, mocapdb_search_stats*);
  mocapdb_status (*matcher_create)(mocapdb_database*, const mocapdb_matcher_options*,
                                   mocapdb_matcher**);
  mocapdb_status (*matcher_destroy)(mocapdb_matcher*);
  mocapdb_status (*matcher_push_pose)(mocapdb_matcher*, const mocapdb_transform*, uint32_t, double);
  mocapdb_status (*matcher_set_current)(mocapdb_matcher*, int32_t, int32_t);
  mocapdb_status (*matcher_lookup)(mocapdb_matcher*, mocapdb_match*);
  mocapdb_status (*matcher_request)(mocapdb_matcher*);
  mocapdb_status (*matcher_result)(mocapdb_matcher*, mocapdb_match*);
  /* API 0.2 */
  mocapdb_status (*feature_joints)(const mocapdb_database*, uint32_t, mocapdb_feature_joints*);
  mocapdb_status (*matcher_push_points)(mocapdb_matcher*, const float*, float, int32_t, double);
  /* API 0.3 */
  mocapdb_status (*open_memory)(const void*, size_t, const mocapdb_open_options*,
                                mocapdb_database**);
  mocapdb_status (*open_reader)(const mocapdb_reader*, const mocapdb_open_options*,
                                mocapdb_database**);
  /* API 0.4 */
  mocapdb_status (*get_stats)(const mocapdb_database*, mocapdb_database_stats*);
  mocapdb_status (*trim_cache)(mocapdb_database*, size_t);
  /* API 0.6 */
  mocapdb_status (*last_search_details)(mocapdb_search_details*);
  /* API 0.7 */
  mocapdb_status (*matcher_set_eligible)(mocapdb_matcher*, const uint8_t*, uint32_t);
  /* API 0.8 */
  mocapdb_status (*sample_root_motion)(mocapdb_database*, uint32_t, double, double,
                                       mocapdb_root_motion*);
  mocapdb_status (*sample_clip_in_place)(mocapdb_database*, uint32_t, double, mocapdb_transform*,
                                         uint32_t);
  mocapdb_status (*matcher_lookup_candidates)(mocapdb_matcher*, double, mocapdb_match*, uint32_t,
                                              uint32_t*);
  /* API 0.9 */
  mocapdb_status (*matcher_request_candidates)(mocapdb_matcher*, double, uint32_t);
  mocapdb_status (*matcher_candidates)(mocapdb_matcher*, mocapdb_match*, uint32_t, uint32_t*);
  /* API 0.10 */
  mocapdb_status (*matcher_set_interval)(mocapdb_matcher*, uint32_t, uint32_t, double);
} mocapdb_api;

/* The table for `api_version` (MOCAPDB_API_VERSION), or MOCAPDB_ERROR_VERSION when this library
 * has a different major version or an older minor one. */
MOCAPDB_EXPORT mocapdb_status mocapdb_get_api(uint32_t api_version, const mocapdb_api** api);
typedef mocapdb_status (*mocapdb_get_api_fn)(uint32_t api_version, const mocapdb_api** api);

#ifdef __cplusplus
}
#endif

#endif /* MOCAPDB_MOCAPDB_H_ */
