// libFuzzer target: the database reader. The input is a database file whose header and section
// checksums (and file size field) are fixed up first, so the parsers of every section are
// reached; then open, verify, decode every clip, write its BVH back, sample it, search it and
// match against it as a game would: errors or results, never a crash, hang or unbounded memory.
// (Clip data and format records keep their own hashes: damage there is the damage sweep's part,
// tests/baker/damage_test.cc.)
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "mocapdb/baker/bake.h"
#include "mocapdb/importers/bvh.h"
#include "mocapdb/runtime/database_format.h"
#include "mocapdb/runtime/matcher.h"
#include "mocapdb/runtime/sampling.h"
#include "mocapdb/runtime/search.h"

namespace {

using namespace mocapdb::runtime;  // NOLINT

template <typename T>
T Load(const std::vector<uint8_t>& b, size_t at) {
  T v{};
  if (at + sizeof(T) <= b.size()) std::memcpy(&v, b.data() + at, sizeof(T));
  return v;
}
template <typename T>
void Store(std::vector<uint8_t>* b, size_t at, T v) {
  if (at + sizeof(T) <= b->size()) std::memcpy(b->data() + at, &v, sizeof(T));
}

void FixChecksums(std::vector<uint8_t>* b) {
  if (b->size() < dbformat::kHeaderBytes) return;
  Store<uint64_t>(b, 16, b->size());
  const uint32_t count = std::min(Load<uint32_t>(*b, 8), dbformat::kMaxSections);
  const size_t table = dbformat::kHeaderBytes;
  for (uint32_t i = 0; i < count; ++i) {
    const size_t e = table + size_t(i) * dbformat::kSectionEntryBytes;
    const uint64_t offset = Load<uint64_t>(*b, e + 8), size = Load<uint64_t>(*b, e + 16);
    if (offset <= b->size() && size <= b->size() - offset) {
      Store<uint64_t>(b, e + 24, dbformat::Hash64(std::span(*b).subspan(offset, size)));
    }
  }
  const size_t table_end =
      std::min(b->size(), table + size_t(count) * dbformat::kSectionEntryBytes);
  std::vector<uint8_t> covered(b->begin(), b->begin() + 24);
  covered.insert(covered.end(), b->begin() + table, b->begin() + table_end);
  Store<uint64_t>(b, 24, dbformat::Hash64(covered));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint8_t> bytes(data, data + size);
  FixChecksums(&bytes);
  std::unique_ptr<Database> db;
  if (Database::Open(MemorySource(bytes, "fuzz.mocapdb"), {size_t{1} << 20}, &db).ok()) {
    (void)db->VerifySections();
    const uint32_t clips = std::min<uint32_t>(uint32_t(db->clips().size()), 16);
    for (uint32_t c = 0; c < clips; ++c) {
      const DatabaseClip& clip = db->clips()[c];
      std::shared_ptr<const std::vector<float>> values;
      (void)db->DecodedClip(c, &values);
      // The BVH re-export, as `mocapdb extract` does it (the header template is fuzzed).
      mocapdb::importers::BvhFormat format;
      std::vector<float> bvh_values;
      if (mocapdb::baker::ReadBvhFormat(*db, c, &format, &bvh_values).ok()) {
        Clip out;
        out.name = clip.name;
        out.skeleton = db->skeletons()[clip.skeleton];
        out.frame_time = clip.frame_time;
        out.frame_count = int32_t(clip.frame_count);
        out.values = std::move(bvh_values);
        std::string text;
        (void)mocapdb::importers::WriteBvh(out, format, &text);
      }
      // Streaming playback at the ends and in the middle (and outside: clamped).
      std::vector<JointTransform> pose(size_t(db->skeletons()[clip.skeleton].joint_count()));
      const double seconds = double(clip.frame_count) * clip.frame_time;
      for (double t : {-1.0, 0.0, 0.5 * seconds, seconds, seconds + 1.0}) {
        (void)SampleClipJob{db.get(), c, t, pose}.Run();
      }
      (void)PrefetchClip(*db, c, 0.25 * seconds, 1.0);
    }
    // The first clip whole, and four frames of it (clips much longer than that are matched in
    // parts).
    for (const FrameRange range : {FrameRange{}, FrameRange{0, 4}}) {
      Query query;
      if (clips > 0 && PrepareQuery(*db, 0, range, &query).ok()) {
        Searcher searcher(*db);
        std::vector<SearchHit> hits;
        SearchStats stats;
        SearchOptions options;
        options.top_k = 1;  // a threshold after one hit: the stored bounds of the others are used
        (void)searcher.Search(query, options, &hits, &stats);
      }
    }
    // Motion matching: curves held in memory, a matcher fed the first clip's poses.
    FeatureStore store;
    if (clips > 0 && FeatureStore::Build(*db, &store).ok()) {
      MatcherOptions options;
      options.skeleton = db->clips()[0].skeleton;
      options.window_seconds = 0.25;
      Matcher matcher(*db, store, options);
      if (matcher.Validate().ok()) {
        std::vector<JointTransform> pose(size_t(db->skeletons()[options.skeleton].joint_count()));
        const double dt = db->clips()[0].frame_time;
        for (int i = 0; i < 16; ++i) {
          if (!SampleClipJob{db.get(), 0, i * dt, pose}.Run().ok()) break;
          if (!matcher.PushPose(pose, dt).ok()) break;
        }
        MatchResult result;
        (void)matcher.Lookup(&result);
      }
    }
  }
  return 0;
}
