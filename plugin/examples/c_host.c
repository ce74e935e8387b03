/* A host program in plain C, as an engine would be: it loads the plugin at run time, checks the
 * API version, hands in its own allocator, opens a database, plays a clip by sampling it at 60 Hz
 * for its whole duration, feeds every pose to a matcher and checks that the lookups find the clip
 * being played near the frame being played. It also checks that the library allocates only
 * through the allocator (malloc is interposed below), nothing at all in the per-frame calls once
 * warm, and gives back everything it took. At the clip's end it asks where to go on, with the
 * clip playing left out of the lookup. Last, it opens the same database through a reader of
 * its own (as an engine's pak file system would serve it) and checks that it plays the same.
 *
 * usage: mocapdb_c_host LIBRARY DATABASE CLIP */
#define _POSIX_C_SOURCE 200112L /* posix_memalign */
#include <dlfcn.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mocapdb/mocapdb.h"

#ifdef MOCAPDB_HOST_KEEPS_MALLOC /* sanitizer builds: the sanitizer owns malloc */
#define HostMalloc malloc
#define HostFree free
static void* HostMemalign(size_t alignment, size_t size) {
  void* p = NULL;
  if (alignment < sizeof(void*)) alignment = sizeof(void*);
  return posix_memalign(&p, alignment, size) == 0 ? p : NULL;
}
#else
/* glibc's allocator under the interposed names below. */
#define HostMalloc __libc_malloc
#define HostMemalign __libc_memalign
#define HostFree __libc_free
extern void* __libc_malloc(size_t size);
extern void* __libc_calloc(size_t count, size_t size);
extern void* __libc_realloc(void* pointer, size_t size);
extern void* __libc_memalign(size_t alignment, size_t size);
extern void __libc_free(void* pointer);
#endif

static int g_in_library = 0; /* set around calls into the library */
static long g_direct = 0;    /* malloc-family calls made while in the library */
#ifndef MOCAPDB_HOST_KEEPS_MALLOC
void* malloc(size_t size) {
  if (g_in_library) ++g_direct;
  return __libc_malloc(size);
}
void* calloc(size_t count, size_t size) {
  if (g_in_library) ++g_direct;
  return __libc_calloc(count, size);
}
void* realloc(void* pointer, size_t size) {
  if (g_in_library) ++g_direct;
  return __libc_realloc(pointer, size);
}
int posix_memalign(void** pointer, size_t alignment, size_t size) {
  if (g_in_library) ++g_direct;
  *pointer = __libc_memalign(alignment, size);
  return *pointer != NULL ? 0 : ENOMEM;
}
void free(void* pointer) { __libc_free(pointer); }
#endif

/* The engine's allocator: counts what the library takes and gives back. */
static long g_allocs = 0, g_frees = 0;
static void* EngineAlloc(void* user, size_t size, size_t alignment) {
  (void)user;
  ++g_allocs;
  return HostMemalign(alignment, size == 0 ? 1 : size);
}
static void EngineFree(void* user, void* pointer) {
  (void)user;
  if (pointer != NULL) ++g_frees;
  HostFree(pointer);
}

/* The engine's file system, reduced to a buffer it loaded: the library calls this from any thread
 * that uses the database, so it must not keep a file position of its own. */
typedef struct EngineFile {
  unsigned char* bytes;
  size_t size;
} EngineFile;
static int EngineRead(void* user, uint64_t offset, uint64_t count, void* out) {
  const EngineFile* file = (const EngineFile*)user;
  if (offset > file->size || count > file->size - offset) return 1;
  memcpy(out, file->bytes + offset, (size_t)count);
  return 0;
}
static int g_releases = 0;
static void EngineRelease(void* user) {
  (void)user;
  ++g_releases;
}
static int LoadFile(const char* path, EngineFile* file) {
  FILE* f = fopen(path, "rb");
  long size;
  if (f == NULL) return 0;
  if (fseek(f, 0, SEEK_END) != 0 || (size = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
    fclose(f);
    return 0;
  }
  file->size = (size_t)size;
  file->bytes = (unsigned char*)HostMalloc(file->size + 1);
  const int ok = file->bytes != NULL && fread(file->bytes, 1, file->size, f) == file->size;
  fclose(f);
  return ok;
}

static const mocapdb_api* api;
static int g_failures = 0;
#define CHECK(condition, ...)                                                \
  do {                                                                       \
    if (!(condition)) {                                                      \
      fprintf(stderr, "FAILED %s:%d: ", __FILE__, __LINE__);                 \
      fprintf(stderr, __VA_ARGS__);                                          \
      fprintf(stderr, " (last error: %s)\n", api ? api->last_error() : "-"); \
      ++g_failures;                                                          \
    }                                                                        \
  } while (0)
#define CALL(expression) (g_in_library = 1, expression)
#define DONE() (g_in_library = 0)

int main(int argc, char** argv) {
  if (argc != 4) {
    fprintf(stderr, "usage: %s LIBRARY DATABASE CLIP\n", argv[0]);
    return 2;
  }
  void* library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
  if (library == NULL) {
    fprintf(stderr, "dlopen: %s\n", dlerror());
    return 1;
  }
  mocapdb_get_api_fn get_api;
  *(void**)(&get_api) = dlsym(library, "mocapdb_get_api");
  if (get_api == NULL) {
    fprintf(stderr, "dlsym: %s\n", dlerror());
    return 1;
  }
  /* Versions: another major or a newer minor is refused, this header's is served. */
  CHECK(get_api(MOCAPDB_API_VERSION + (1 << 16), &api) == MOCAPDB_ERROR_VERSION && api == NULL,
        "a different major version was accepted");
  CHECK(get_api(MOCAPDB_API_VERSION + 1, &api) == MOCAPDB_ERROR_VERSION,
        "a newer minor was accepted");
  if (get_api(MOCAPDB_API_VERSION, &api) != MOCAPDB_OK) {
    fprintf(stderr, "mocapdb_get_api refused version %x\n", MOCAPDB_API_VERSION);
    return 1;
  }
  CHECK((api->version >> 16) == MOCAPDB_VERSION_MAJOR && api->version_fn() == api->version,
        "library version %x", api->version);
  printf("mocapdb %u.%u.%u loaded\n", api->version >> 16, (api->version >> 8) & 0xFF,
         api->version & 0xFF);

  const mocapdb_allocator allocator = {EngineAlloc, EngineFree, NULL};
  CHECK(CALL(api->set_allocator(&allocator)) == MOCAPDB_OK, "set_allocator");
  DONE();

  mocapdb_database* db = NULL;
  CHECK(CALL(api->open(argv[2], NULL, &db)) == MOCAPDB_OK, "open %s", argv[2]);
  DONE();
  if (db == NULL) return 1;
  uint32_t clip = 0, joints = 0;
  mocapdb_clip_info info;
  CHECK(CALL(api->find_clip(db, argv[3], &clip)) == MOCAPDB_OK, "find_clip %s", argv[3]);
  CHECK(CALL(api->clip_info(db, clip, &info)) == MOCAPDB_OK, "clip_info");
  CHECK(CALL(api->joint_count(db, info.skeleton, &joints)) == MOCAPDB_OK, "joint_count");
  DONE();
  printf("playing %s: %u frames, %.3f s, %u joints\n", info.name, info.frame_count, info.duration,
         joints);
  /* Which joints the database measures motion on (a rig of the engine's own hands its points
   * to matcher_push_points in this order, in leg lengths of its own). */
  mocapdb_feature_joints features;
  CHECK(CALL(api->feature_joints(db, info.skeleton, &features)) == MOCAPDB_OK,
        "get_feature_joints");
  DONE();
  CHECK(features.leg_length > 0 && features.joints[0] >= 0 && (uint32_t)features.joints[0] < joints,
        "feature joints: leg length %g, first joint %d", features.leg_length, features.joints[0]);
  printf("feature joints: hands %d %d, feet %d %d, head %d; up axis %d, legs %g\n",
         features.joints[0], features.joints[1], features.joints[2], features.joints[3],
         features.joints[4], features.up_axis, features.leg_length);
  mocapdb_transform* pose = (mocapdb_transform*)HostMalloc(sizeof(mocapdb_transform) * joints);

  mocapdb_matcher_options options;
  api->default_matcher_options(&options);
  options.skeleton = info.skeleton;
  mocapdb_matcher* matcher = NULL;
  CHECK(CALL(api->matcher_create(db, &options, &matcher)) == MOCAPDB_OK, "matcher_create");
  DONE();
  if (matcher == NULL) return 1;
  /* As a game does: the clip playing is preferred when others match about as well. */
  CHECK(CALL(api->matcher_set_current(matcher, (int32_t)clip, -1)) == MOCAPDB_OK, "set_current");
  DONE();

  /* Two passes at 60 Hz: the first warms the caches, the second must not allocate at all. The
   * character is moved by the clip's root motion (API 0.8) and its pose played in place, as a
   * game moves a capsule: `walked` is where it stands, in its first frame's terms. */
  const double dt = 1.0 / 60.0;
  int lookups = 0, found_clip = 0;
  double worst_frame_error = 0;
  long allocs_before_second = 0;
  mocapdb_transform* placed = (mocapdb_transform*)HostMalloc(sizeof(mocapdb_transform) * joints);
  double walked[3] = {0, 0, 0}; /* forward, left, heading (radians) */
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) allocs_before_second = g_allocs;
    const int steps = (int)floor(info.duration / dt + 1e-9);
    for (int step = 0; step <= steps; ++step) {
      const double t = step * dt;
      CHECK(CALL(api->sample_clip(db, clip, t, pose, joints)) == MOCAPDB_OK, "sample t=%f", t);
      mocapdb_root_motion m = {0, 0, 0};
      CHECK(CALL(api->sample_clip_in_place(db, clip, t, placed, joints)) == MOCAPDB_OK &&
                (step == 0 || CALL(api->sample_root_motion(db, clip, t - dt, t, &m)) == MOCAPDB_OK),
            "root motion t=%f", t);
      if (pass == 1) {
        walked[0] += cos(walked[2]) * m.forward - sin(walked[2]) * m.left;
        walked[1] += sin(walked[2]) * m.forward + cos(walked[2]) * m.left;
        walked[2] += m.turn;
      }
      CHECK(CALL(api->matcher_push_pose(matcher, pose, joints, step == 0 ? 0.0 : dt)) == MOCAPDB_OK,
            "push_pose t=%f", t);
      DONE();
      if (t >= options.window_seconds && step % 15 == 0) { /* four lookups a second */
        mocapdb_match match;
        CHECK(CALL(api->matcher_lookup(matcher, &match)) == MOCAPDB_OK, "lookup t=%f", t);
        DONE();
        const double frame = t / info.frame_time;
        ++lookups;
        if (match.found && match.clip == clip) {
          ++found_clip;
          if (fabs(match.frame - frame) > worst_frame_error)
            worst_frame_error = fabs(match.frame - frame);
        }
      }
    }
  }
  const long steady_allocs = g_allocs - allocs_before_second;
  printf(
      "%d lookups, %d found the playing clip, worst frame error %.1f, %ld allocations in the "
      "warm pass\n",
      lookups, found_clip, worst_frame_error, steady_allocs);
  CHECK(lookups > 0, "no lookups: the clip is shorter than the window");
  CHECK(found_clip == lookups, "%d of %d lookups found another clip", lookups - found_clip,
        lookups);
  CHECK(worst_frame_error <= 3.0, "frame off by %.1f", worst_frame_error);
  CHECK(steady_allocs == 0, "%ld allocations in the warm pass", steady_allocs);
  /* Tick by tick, the character arrives where the clip's whole root motion takes it. */
  mocapdb_root_motion whole;
  const double last = floor(info.duration / dt + 1e-9) * dt;
  CHECK(CALL(api->sample_root_motion(db, clip, 0.0, last, &whole)) == MOCAPDB_OK, "root motion");
  DONE();
  printf(
      "root motion over the clip: %.2f forward, %.2f left, turned %.1f degrees (in one step: "
      "%.2f, %.2f, %.1f)\n",
      walked[0], walked[1], walked[2] * 180 / 3.14159265358979, whole.forward, whole.left,
      whole.turn * 180 / 3.14159265358979);
  CHECK(fabs(walked[0] - whole.forward) < 1e-2 && fabs(walked[1] - whole.left) < 1e-2,
        "the steps add up to %g %g, not %g %g", walked[0], walked[1], whole.forward, whole.left);
  HostFree(placed);

  /* At the clip's end, where to go on (API 0.7): the clip playing is left out, since its own best
   * window is the one playing, with nothing after it; the lookup finds another clip. */
  uint32_t clip_count = 0;
  CHECK(CALL(api->clip_count(db, &clip_count)) == MOCAPDB_OK, "clip_count");
  DONE();
  uint8_t* eligible = (uint8_t*)HostMalloc(clip_count);
  memset(eligible, 1, clip_count);
  eligible[clip] = 0;
  mocapdb_match next;
  CHECK(CALL(api->matcher_set_eligible(matcher, eligible, clip_count)) == MOCAPDB_OK &&
            CALL(api->matcher_lookup(matcher, &next)) == MOCAPDB_OK,
        "set_eligible, lookup");
  DONE();
  CHECK(next.found && next.clip != clip, "the clip's end goes on in clip %u", next.clip);
  printf("at the end of clip %u, go on with clip %u from frame %u (cost %g)\n", clip, next.clip,
         next.frame + 1, next.cost);
  /* A game that steers (API 0.8) asks for the best few, here those within three times the best
   * cost (a cap that also keeps the lookup cheap), and weighs where each goes: here the turn over
   * its next half second, from its root motion. */
  mocapdb_match few[4];
  uint32_t few_count = 0;
  CHECK(CALL(api->matcher_lookup_candidates(matcher, 3.0, few, 4, &few_count)) == MOCAPDB_OK,
        "lookup_candidates");
  DONE();
  CHECK(few_count > 0 && few[0].clip == next.clip && few[0].frame == next.frame,
        "the best candidate is not the lookup's match");
  for (uint32_t i = 0; i < few_count; ++i) {
    mocapdb_clip_info ci;
    mocapdb_root_motion ahead = {0, 0, 0};
    CHECK(
        CALL(api->clip_info(db, few[i].clip, &ci)) == MOCAPDB_OK &&
            CALL(api->sample_root_motion(db, few[i].clip, few[i].frame * ci.frame_time,
                                         few[i].frame * ci.frame_time + 0.5, &ahead)) == MOCAPDB_OK,
        "candidate %u", i);
    CHECK(few[i].cost <= 3.0 * few[0].cost, "candidate %u costs more than the cap", i);
    printf("  candidate %u: clip %u frame %u cost %g, turns %.1f degrees in the next 0.5 s\n", i,
           few[i].clip, few[i].frame + 1, few[i].cost, ahead.turn * 180 / 3.14159265358979);
  }
  /* Or the matcher looks them up itself every few poses (API 0.10), here every 5 pushed poses
   * the best 4 within three times the best cost, and the game only reads the latest. */
  CHECK(CALL(api->matcher_set_interval(matcher, 5, 4, 3.0)) == MOCAPDB_OK, "set_interval");
  DONE();
  for (int step = 0; step < 5; ++step) {
    CHECK(CALL(api->sample_clip(db, clip, info.duration - (5 - step) * dt, pose, joints)) ==
                  MOCAPDB_OK &&
              CALL(api->matcher_push_pose(matcher, pose, joints, dt)) == MOCAPDB_OK,
          "push_pose %d", step);
    DONE();
  }
  mocapdb_match latest[4], first;
  uint32_t latest_count = 0;
  CHECK(CALL(api->matcher_candidates(matcher, latest, 4, &latest_count)) == MOCAPDB_OK &&
            CALL(api->matcher_result(matcher, &first)) == MOCAPDB_OK,
        "candidates");
  DONE();
  CHECK(latest_count > 0 && latest[0].sequence > few[0].sequence && latest[0].clip == first.clip &&
            latest[0].sequence == first.sequence,
        "no interval lookup of candidates (%u found)", latest_count);
  for (uint32_t i = 0; i < latest_count; ++i) {
    CHECK(latest[i].clip != clip && latest[i].cost <= 3.0 * latest[0].cost, "interval candidate %u",
          i);
  }
  printf("every 5 poses, the best %u within 3x: clip %u first\n", latest_count, latest[0].clip);
  CHECK(CALL(api->matcher_set_interval(matcher, 0, 1, 0)) == MOCAPDB_OK, "set_interval 0");
  DONE();
  CHECK(CALL(api->matcher_set_eligible(matcher, NULL, 0)) == MOCAPDB_OK, "set_eligible NULL");
  DONE();
  HostFree(eligible);

  /* Error paths as a C caller sees them. */
  mocapdb_match match;
  CHECK(api->matcher_lookup(NULL, &match) == MOCAPDB_ERROR_INVALID_ARGUMENT, "null matcher");
  CHECK(strlen(api->last_error()) > 0, "no error message");
  CHECK(api->sample_clip(db, clip, 0.0, pose, joints - 1) == MOCAPDB_ERROR_BUFFER_TOO_SMALL,
        "small buffer");
  CHECK(api->set_allocator(&allocator) == MOCAPDB_ERROR_STATE, "allocator swapped while in use");

  CHECK(CALL(api->matcher_destroy(matcher)) == MOCAPDB_OK, "matcher_destroy");
  DONE();

  /* The same database through the engine's reader (API 0.3) plays the same pose. */
  EngineFile file = {NULL, 0};
  CHECK(LoadFile(argv[2], &file), "load %s", argv[2]);
  const mocapdb_reader reader = {file.size, EngineRead, EngineRelease, &file};
  mocapdb_database* served = NULL;
  CHECK(CALL(api->open_reader(&reader, NULL, &served)) == MOCAPDB_OK, "open_reader");
  DONE();
  if (served != NULL) {
    mocapdb_transform* again = (mocapdb_transform*)HostMalloc(joints * sizeof(mocapdb_transform));
    CHECK(CALL(api->sample_clip(db, clip, info.duration / 2, pose, joints)) == MOCAPDB_OK &&
              CALL(api->sample_clip(served, clip, info.duration / 2, again, joints)) == MOCAPDB_OK,
          "sample through the reader");
    DONE();
    CHECK(memcmp(pose, again, joints * sizeof(mocapdb_transform)) == 0,
          "the reader's database plays another pose");
    CHECK(CALL(api->close(served)) == MOCAPDB_OK && g_releases == 1, "close the reader's");
    DONE();
    HostFree(again);
  }
  HostFree(file.bytes);
  printf("reader: the same pose at %.2f s, released %d time(s)\n", info.duration / 2, g_releases);

  /* The counters an engine shows in its memory and I/O overlay (API 0.4); under memory
   * pressure the cache is trimmed. */
  mocapdb_database_stats stats;
  memset(&stats, 0, sizeof stats);
  stats.struct_size = sizeof stats;
  CHECK(CALL(api->get_stats(db, &stats)) == MOCAPDB_OK, "get_stats");
  CHECK(stats.decodes > 0 && stats.cache_bytes > 0 && stats.cache_bytes <= stats.cache_budget &&
            stats.feature_bytes > 0,
        "stats: %llu decodes, %llu cache bytes, %llu feature bytes",
        (unsigned long long)stats.decodes, (unsigned long long)stats.cache_bytes,
        (unsigned long long)stats.feature_bytes);
  printf(
      "stats: %llu reads (%llu bytes), %llu decodes, %llu cache hits, cache %llu of %llu bytes, "
      "scratch %llu bytes\n",
      (unsigned long long)stats.reads, (unsigned long long)stats.bytes_read,
      (unsigned long long)stats.decodes, (unsigned long long)stats.cache_hits,
      (unsigned long long)stats.cache_bytes, (unsigned long long)stats.cache_budget,
      (unsigned long long)stats.scratch_bytes);
  CHECK(CALL(api->trim_cache(db, 0)) == MOCAPDB_OK &&
            CALL(api->get_stats(db, &stats)) == MOCAPDB_OK && stats.cache_bytes == 0 &&
            stats.scratch_bytes == 0,
        "trim_cache left %llu bytes", (unsigned long long)stats.cache_bytes);

  CHECK(CALL(api->close(db)) == MOCAPDB_OK, "close");
  DONE();
  printf("allocator: %ld allocations, %ld frees; %ld direct malloc calls from the library\n",
         g_allocs, g_frees, g_direct);
  CHECK(g_allocs > 0 && g_allocs == g_frees, "allocations %ld, frees %ld", g_allocs, g_frees);
  CHECK(g_direct == 0, "%ld allocations bypassed the allocator", g_direct);
  HostFree(pose);
#ifndef __SANITIZE_ADDRESS__
  dlclose(library);
#else
  // LeakSanitizer checks at exit: a library still mapped keeps its static data visible (the
  // plugin links libstdc++ statically, whose exception pool is allocated once and never freed
  // by design) and its frames named in any report.
  (void)library;
#endif
  if (g_failures == 0) printf("c host: all checks passed\n");
  return g_failures == 0 ? 0 : 1;
}
