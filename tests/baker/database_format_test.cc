// The database file's bytes: limits the reader and the bake agree on, the optional bounds section,
// and older format versions.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <thread>
#include <tuple>

#include "database_bytes.h"
#include "mocapdb/baker/bake.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/import.h"
#include "mocapdb/runtime/database.h"
#include "mocapdb/runtime/database_format.h"
#include "mocapdb/runtime/feature_bounds.h"
#include "mocapdb/runtime/search.h"
#include "test_data.h"

namespace mocapdb::baker {
namespace {

using runtime::Database;
using testing::Bytes;
using testing::FindEntry;
using testing::FixHashes;
using testing::Overwrite;
using testing::SectionEntry;
using testing::Temp;

// docs/limits.md: a string the reader would refuse (over kMaxStringBytes) is refused by the bake,
// naming the file, and nothing is written; one at the limit bakes and reads back.
// The baker hashes the clip data section as it lays the clips out, never joined: the hash of
// the pieces must be the section's Hash64, wherever they split (XXH3 works in 64-byte stripes
// and 1 KiB blocks, so lengths and cuts cross both).
TEST(DatabaseFormat, Hash64OfPiecesIsHash64OfTheWhole) {
  namespace fmt = runtime::dbformat;
  std::vector<uint8_t> bytes(5000);
  uint32_t x = 12345;
  for (uint8_t& b : bytes) b = uint8_t((x = x * 1664525u + 1013904223u) >> 24);
  for (size_t length :
       {size_t{0}, size_t{1}, size_t{63}, size_t{240}, size_t{1025}, size_t{5000}}) {
    const std::span<const uint8_t> whole = std::span(bytes).first(length);
    for (size_t step : {size_t{1}, size_t{7}, size_t{64}, size_t{333}, size_t{4096}}) {
      fmt::Hash64Stream stream;
      for (size_t at = 0; at < length; at += step) {
        stream.Update(whole.subspan(at, std::min(step, length - at)));
      }
      stream.Update({});
      EXPECT_EQ(stream.Digest(), fmt::Hash64(whole)) << length << " in pieces of " << step;
    }
  }
}

TEST(DatabaseLimits, StringsAtAndPastTheLimit) {
  const std::string dir = Temp("long_label");
  std::filesystem::create_directories(dir);
  std::string bvh;
  ASSERT_TRUE(importers::ReadFile(testing::Assets("bvh/walk_001.bvh"), 1u << 30, &bvh).ok());
  ASSERT_TRUE(importers::WriteFileAtomic(dir + "/walk.bvh", bvh).ok());
  for (const size_t length : {size_t{runtime::dbformat::kMaxStringBytes},
                              size_t{runtime::dbformat::kMaxStringBytes} + 1}) {
    ASSERT_TRUE(importers::WriteFileAtomic(dir + "/labels.csv",
                                           "file,note\nwalk.bvh," + std::string(length, 'a') + "\n")
                    .ok());
    const std::string out = Temp("long_label.mocapdb");
    std::filesystem::remove(out);
    BakeStats stats;
    const runtime::Status s = Bake({dir}, out, {}, &stats);
    if (length <= runtime::dbformat::kMaxStringBytes) {
      ASSERT_TRUE(s.ok()) << s.message();
      std::unique_ptr<Database> db;
      ASSERT_TRUE(Database::Open(out, {}, &db).ok());
      const std::string* note = runtime::FindLabel(db->clips()[0].labels, "note");
      ASSERT_NE(note, nullptr);
      EXPECT_EQ(note->size(), length);
    } else {
      EXPECT_NE(s.message().find("walk.bvh: a label value is"), std::string::npos) << s.message();
      EXPECT_FALSE(std::filesystem::exists(out));
    }
  }
}

// A copy of a database with `extra` empty sections of unknown tags (a newer writer's, say)
// added to its table.
std::string WithExtraSections(const std::string& good, uint32_t extra) {
  namespace fmt = runtime::dbformat;
  uint32_t count;
  std::memcpy(&count, good.data() + 8, 4);
  const size_t shift = size_t(extra) * fmt::kSectionEntryBytes;
  const size_t body = fmt::kHeaderBytes + size_t(count) * fmt::kSectionEntryBytes;
  std::string table = good.substr(fmt::kHeaderBytes, body - fmt::kHeaderBytes);
  for (uint32_t i = 0; i < count; ++i) {  // the sections move down by the longer table
    uint64_t offset;
    std::memcpy(&offset, &table[i * fmt::kSectionEntryBytes + 8], 8);
    offset += shift;
    std::memcpy(&table[i * fmt::kSectionEntryBytes + 8], &offset, 8);
  }
  const uint64_t size = good.size() + shift;
  const uint64_t empty_hash = fmt::Hash64({});
  for (uint32_t i = 0; i < extra; ++i) {
    char entry[fmt::kSectionEntryBytes] = {};
    const uint32_t tag = fmt::Tag("XT00") + (i << 24);
    std::memcpy(entry, &tag, 4);
    std::memcpy(entry + 8, &size, 8);  // offset: the end of the file; size 0
    std::memcpy(entry + 24, &empty_hash, 8);
    table.append(entry, sizeof(entry));
  }
  std::string header = good.substr(0, 24);
  const uint32_t new_count = count + extra;
  std::memcpy(&header[8], &new_count, 4);
  std::memcpy(&header[16], &size, 8);
  const std::string covered = header + table;
  const uint64_t hash =
      fmt::Hash64({reinterpret_cast<const uint8_t*>(covered.data()), covered.size()});
  header.append(reinterpret_cast<const char*>(&hash), 8);
  return header + table + good.substr(body);
}

TEST(DatabaseLimits, SectionsAtAndPastTheLimit) {
  BakeStats stats;
  const std::string path = Temp("sections.mocapdb");
  ASSERT_TRUE(Bake({testing::Assets("bvh/kick_001.bvh")}, path, {}, &stats).ok());
  const std::string good = Bytes(path);
  uint32_t count;
  std::memcpy(&count, good.data() + 8, 4);
  const std::string other = Temp("sections_more.mocapdb");
  std::unique_ptr<Database> db;
  ASSERT_TRUE(importers::WriteFileAtomic(
                  other, WithExtraSections(good, runtime::dbformat::kMaxSections - count))
                  .ok());
  runtime::Status s = Database::Open(other, {}, &db);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(db->sections().size(), runtime::dbformat::kMaxSections);
  EXPECT_TRUE(db->VerifySections().ok());
  ASSERT_TRUE(importers::WriteFileAtomic(
                  other, WithExtraSections(good, runtime::dbformat::kMaxSections - count + 1))
                  .ok());
  s = Database::Open(other, {}, &db);
  EXPECT_NE(s.message().find("bad section count"), std::string::npos) << s.message();
}

TEST(DatabaseLimits, SkeletonJointsAtAndPastTheLimit) {
  namespace fmt = runtime::dbformat;
  for (const uint32_t joints : {fmt::kMaxSkeletonJoints, fmt::kMaxSkeletonJoints + 1}) {
    runtime::Skeleton sk;
    for (uint32_t j = 0; j < joints; ++j) {
      const runtime::ChannelType x = runtime::ChannelType::kRotationX;
      sk.AddJoint("j", int(j) - 1, Eigen::Vector3f::Zero(), {&x, 1});
    }
    fmt::ByteWriter w;
    fmt::WriteSkeleton(w, sk);
    fmt::ByteReader r(w.bytes());
    runtime::Skeleton back;
    EXPECT_EQ(fmt::ReadSkeleton(r, &back), joints <= fmt::kMaxSkeletonJoints) << joints;
    if (joints <= fmt::kMaxSkeletonJoints) {
      EXPECT_TRUE(back == sk);
    }
  }
}

// Parameters outside [0, 1] (NaN included) are refused by the bake, and by the reader as damage
// (found by fuzz_database: a NaN simplification ratio reached a float-to-int conversion).
TEST(DatabaseLimits, ParametersAreFractions) {
  for (const double bad : {-0.1, 1.5, std::nan("")}) {
    BakeOptions options;
    options.parameters.simplify_ratio = bad;
    BakeStats stats;
    const runtime::Status s =
        Bake({testing::Assets("bvh/kick_001.bvh")}, Temp("p.mocapdb"), options, &stats);
    EXPECT_NE(s.message().find("must be in [0, 1]"), std::string::npos) << s.message();
  }
}

// The database baked from `inputs` at `path`, opened again with its first clip's frame time
// replaced by each of `frame_times` (the clip table's hashes fixed, as damage that keeps them
// would): the status of each open.
std::vector<runtime::Status> OpenWithFirstFrameTime(const std::vector<std::string>& inputs,
                                                    const std::string& path,
                                                    const std::vector<double>& frame_times) {
  BakeStats stats;
  std::vector<runtime::Status> out;
  if (!Bake(inputs, path, {}, &stats).ok()) return {runtime::Status::Error("bake failed")};
  const std::string good = Bytes(path);
  const SectionEntry clips = FindEntry(good, runtime::dbformat::kClips);
  std::unique_ptr<runtime::Database> db;
  if (!runtime::Database::Open(path, {}, &db).ok()) return {runtime::Status::Error("open failed")};
  const double frame_time = db->clips()[0].frame_time;
  std::string bytes(8, '\0');
  std::memcpy(bytes.data(), &frame_time, 8);
  const size_t at = good.find(bytes, clips.offset);
  if (at >= clips.offset + clips.size) return {runtime::Status::Error("no frame time found")};
  for (const double t : frame_times) {
    std::string damaged = good;
    std::memcpy(&damaged[at], &t, 8);
    FixHashes(&damaged, clips.entry);
    Overwrite(path + ".bad", damaged);
    out.push_back(runtime::Database::Open(path + ".bad", {}, &db));
  }
  return out;
}

// A clip's frame time, which sampling, streaming and matched ranges divide by, must be a
// positive number: a clip table that says otherwise (its hashes intact) is refused at open.
TEST(DatabaseLimits, FrameTimesArePositiveNumbers) {
  const std::vector<double> bad = {0.0, -1.0 / 30, std::nan(""), HUGE_VAL};
  const auto opened = OpenWithFirstFrameTime({testing::Assets("bvh/kick_001.bvh")},
                                             Temp("frame_time.mocapdb"), bad);
  ASSERT_EQ(opened.size(), bad.size()) << opened[0].message();
  for (size_t i = 0; i < bad.size(); ++i) {
    ASSERT_FALSE(opened[i].ok()) << bad[i];
    EXPECT_NE(opened[i].message().find("clip table entry 0: frame time"), std::string::npos)
        << opened[i].message();
  }
}

// A motion index holding a NaN or an infinity would pass every EigenDis filter; the baker never
// writes one, and the reader takes one for damage, in a clip's index and in a group's centre
// (the hashes fixed, as damage that keeps them would).
TEST(DatabaseLimits, IndexesAreFinite) {
  namespace fmt = runtime::dbformat;
  const std::string path = Temp("finite_index.mocapdb");
  BakeStats stats;
  ASSERT_TRUE(Bake({testing::Assets("bvh/kick_001.bvh")}, path, {}, &stats).ok());
  const std::string good = Bytes(path);
  std::unique_ptr<runtime::Database> db;
  ASSERT_TRUE(runtime::Database::Open(path, {}, &db).ok());
  ASSERT_TRUE(db->indexed(0));
  for (const auto& [tag, first_float, what] :
       {std::tuple{fmt::kLowIndex, size_t{1}, "bad low-level index"},  // after its length byte
        {fmt::kHighIndex, size_t{5}, "bad high-level index"}}) {       // after the count and length
    const SectionEntry section = FindEntry(good, tag);
    for (const float bad : {std::numeric_limits<float>::quiet_NaN(), HUGE_VALF}) {
      std::string damaged = good;
      std::memcpy(&damaged[section.offset + first_float], &bad, sizeof bad);
      FixHashes(&damaged, section.entry);
      Overwrite(path + ".bad", damaged);
      const runtime::Status s = runtime::Database::Open(path + ".bad", {}, &db);
      EXPECT_NE(s.message().find(what), std::string::npos) << s.message();
    }
    // The float found where it was expected: the intact one reads back as the clip's.
    float stored = 0;
    std::memcpy(&stored, &good[section.offset + first_float], sizeof stored);
    ASSERT_TRUE(runtime::Database::Open(path, {}, &db).ok());
    EXPECT_EQ(stored, tag == fmt::kLowIndex ? db->clip_indexes()[0].eigenvalues[0]
                                            : db->groups()[0].center.eigenvalues[0]);
  }
}

// A clip too slow to be searched at the database's reference rate, which the baker refuses
// (Database.AClipTooSlowToSearchIsRefusedOrLeftOut), is refused at open too when a damaged clip
// table says so (the other two clips keep the reference at 1/30 s).
TEST(DatabaseLimits, AClipTooSlowToSearchIsRefusedAtOpen) {
  const std::vector<double> slow = {64.0 / 30, 100.0 / 30};
  const auto opened = OpenWithFirstFrameTime(
      {testing::Assets("bvh/kick_001.bvh"), testing::Assets("bvh/walk_001.bvh"),
       testing::Assets("bvh/wave_002.bvh")},
      Temp("slow_frame_time.mocapdb"), slow);
  ASSERT_EQ(opened.size(), slow.size()) << opened[0].message();
  // At 64 periods the clip can be sampled, but its stored feature bounds no longer fit it.
  EXPECT_NE(opened[0].message().find("feature bounds"), std::string::npos) << opened[0].message();
  EXPECT_NE(opened[1].message().find("64 samples a frame"), std::string::npos)
      << opened[1].message();
}

// The codec sizes a database's restart blocks are computed from: the bake refuses a zero size
// or a product past the blob's 16-bit block field (or past int), and the reader takes them for
// damage (the product used to overflow int in DecodedBlock).
TEST(DatabaseLimits, CodecSizesAreCheckedAtOpen) {
  namespace fmt = runtime::dbformat;
  const std::string path = Temp("codec_sizes.mocapdb");
  BakeStats stats;
  for (const auto& [cluster, restart] :
       {std::pair{0, 2}, {10, -1}, {256, 256}, {1 << 20, 1 << 20}}) {
    BakeOptions options;
    options.parameters.codec.cluster_frames = cluster;
    options.parameters.codec.restart_clusters = restart;
    EXPECT_NE(Bake({testing::Assets("bvh/kick_001.bvh")}, path, options, &stats)
                  .message()
                  .find("cluster and restart sizes must be at least 1"),
              std::string::npos);
  }
  ASSERT_TRUE(Bake({testing::Assets("bvh/kick_001.bvh")}, path, {}, &stats).ok());
  const std::string good = Bytes(path);
  const SectionEntry parm = FindEntry(good, fmt::kParameters);
  const size_t sizes = parm.offset + 3 * 8 + 1;  // after three doubles and the mode
  uint16_t stored[2];
  std::memcpy(stored, &good[sizes], 4);
  ASSERT_EQ(stored[0], 10);
  ASSERT_EQ(stored[1], 2);
  const std::pair<uint16_t, uint16_t> cases[] = {
      {65535, 65535}, {256, 256}, {0, 2}, {10, 0}, {4, 4}};
  for (const auto& [cluster, restart] : cases) {
    std::string file = good;
    std::memcpy(&file[sizes], &cluster, 2);
    std::memcpy(&file[sizes + 2], &restart, 2);
    FixHashes(&file, parm.entry);
    const std::string edited = Temp("codec_sizes_edited.mocapdb");
    Overwrite(edited, file);
    std::unique_ptr<Database> db;
    const runtime::Status s = Database::Open(edited, {}, &db);
    const uint32_t frames = uint32_t{cluster} * restart;
    if (frames > 0 && frames < 65536) {
      // Valid sizes that are not the clips': the open succeeds, streaming refuses the clip.
      ASSERT_TRUE(s.ok()) << s.message();
      std::shared_ptr<const std::vector<float>> block;
      uint32_t first = 0;
      EXPECT_NE(db->DecodedBlock(0, 0, &block, &first).message().find("restart interval differs"),
                std::string::npos);
    } else {
      EXPECT_NE(s.message().find("bad parameters section"), std::string::npos)
          << cluster << " x " << restart << ": " << s.message();
    }
  }
}

TEST(Database, FeatureBoundsAreOptionalAndCheckedAgainstTheClips) {
  namespace fmt = runtime::dbformat;
  BakeOptions without;
  without.feature_bounds = false;
  BakeStats stats;
  const std::string plain = Temp("no_bounds.mocapdb"), bounded = Temp("bounds.mocapdb");
  ASSERT_TRUE(Bake({testing::Assets("bvh")}, plain, without, &stats).ok());
  EXPECT_EQ(stats.bound_bytes, 0u);
  ASSERT_TRUE(Bake({testing::Assets("bvh")}, bounded, {}, &stats).ok());
  EXPECT_GT(stats.bound_bytes, 0u);
  std::unique_ptr<Database> a, b;
  ASSERT_TRUE(Database::Open(plain, {}, &a).ok());
  ASSERT_TRUE(Database::Open(bounded, {}, &b).ok());
  EXPECT_EQ(a->FindSection(fmt::kFeatureBounds), nullptr);
  std::span<const uint8_t> bytes;
  uint32_t samples = 0;
  EXPECT_FALSE(a->FeatureBoundsOf(0, &bytes, &samples));
  ASSERT_TRUE(b->FeatureBoundsOf(0, &bytes, &samples));
  // The same search on both: the same hits; only the database with bounds skips candidates.
  runtime::Query q;
  ASSERT_TRUE(runtime::PrepareQuery(*a, 0, {}, &q).ok());
  runtime::SearchOptions o;
  o.top_k = 2;
  o.group_threshold = 0, o.clip_threshold = 0;  // every clip a candidate
  std::vector<runtime::SearchHit> hits_a, hits_b;
  runtime::SearchStats st_a, st_b;
  runtime::Searcher sa(*a), sb(*b);
  ASSERT_TRUE(sa.Search(q, o, &hits_a, &st_a).ok());
  ASSERT_TRUE(sb.Search(q, o, &hits_b, &st_b).ok());
  EXPECT_EQ(st_a.clips_bounded, 0u);
  EXPECT_GT(st_b.clips_bounded, 0u);
  ASSERT_EQ(hits_a.size(), hits_b.size());
  for (size_t i = 0; i < hits_a.size(); ++i) {
    EXPECT_EQ(hits_a[i].clip, hits_b[i].clip);
    EXPECT_EQ(hits_a[i].dtw, hits_b[i].dtw);
  }

  // Boxes of another length (the bake's option): the same hits again, from a section of that
  // length; lengths outside 1 to 64 are refused before anything is written.
  BakeOptions longer;
  longer.bound_segment = 2 * runtime::kBoundSegment;
  const std::string coarse = Temp("bounds_coarse.mocapdb");
  BakeStats coarse_stats;
  ASSERT_TRUE(Bake({testing::Assets("bvh")}, coarse, longer, &coarse_stats).ok());
  EXPECT_LT(coarse_stats.bound_bytes, stats.bound_bytes);
  std::unique_ptr<Database> d;
  ASSERT_TRUE(Database::Open(coarse, {}, &d).ok());
  EXPECT_EQ(d->bound_segment(), 2 * runtime::kBoundSegment);
  EXPECT_EQ(b->bound_segment(), runtime::kBoundSegment);
  std::vector<runtime::SearchHit> hits_d;
  runtime::SearchStats st_d;
  runtime::Searcher sd(*d);
  ASSERT_TRUE(sd.Search(q, o, &hits_d, &st_d).ok());
  ASSERT_EQ(hits_d.size(), hits_b.size());
  for (size_t i = 0; i < hits_d.size(); ++i) {
    EXPECT_EQ(hits_d[i].clip, hits_b[i].clip);
    EXPECT_EQ(hits_d[i].dtw, hits_b[i].dtw);
  }
  for (const uint32_t bad : {0u, runtime::kMaxBoundSegment + 1}) {
    BakeOptions refused;
    refused.bound_segment = bad;
    const std::string never = Temp("bounds_refused.mocapdb");
    const runtime::Status s = Bake({testing::Assets("bvh")}, never, refused, &coarse_stats);
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.message().find("feature boxes' length"), std::string::npos) << s.message();
    EXPECT_FALSE(std::filesystem::exists(never));
  }

  // A bound section whose sample count disagrees with its clip's frames (checksums fixed up, as
  // a buggy writer would leave it) is refused, saying which clip.
  std::string file = Bytes(bounded);
  const SectionEntry fbnd = FindEntry(file, fmt::kFeatureBounds);
  // Clip 0's sample count (after segment, period and clip count), one less: while the box count
  // stays, the section still parses and only the frame check can catch it.
  const size_t at = fbnd.offset + 4 + 8 + 4;
  uint32_t n;
  std::memcpy(&n, &file[at], 4);
  ASSERT_EQ(n, samples);
  const uint32_t fewer = n % runtime::kBoundSegment == 1 ? n + 1 : n - 1;
  std::memcpy(&file[at], &fewer, 4);
  FixHashes(&file, fbnd.entry);
  const std::string broken = Temp("bounds_broken.mocapdb");
  Overwrite(broken, file);
  std::unique_ptr<Database> c;
  const runtime::Status s = Database::Open(broken, {}, &c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("feature bounds of clip 0"), std::string::npos) << s.message();
}

// Version 2 had no up axis in SKEL: such a file still opens, its skeletons +Y (what its features
// were measured with).
// Older versions open with what their features were measured with: version 3 lacks the leg
// length (the skeleton's own units, 1), version 2 also the up axis (+Y). A query on another
// skeleton is then measured in its own units too.
TEST(Database, OlderVersionsOpenWithWhatTheirFeaturesAssumed) {
  namespace fmt = runtime::dbformat;
  BakeOptions z_up;
  z_up.up_axis = runtime::UpAxis::kPosZ;
  BakeStats stats;
  const std::string path = Temp("v4.mocapdb"), old = Temp("v_old.mocapdb");
  ASSERT_TRUE(Bake({testing::Assets("bvh/kick_001.bvh")}, path, z_up, &stats).ok());
  std::unique_ptr<Database> db;
  ASSERT_TRUE(Database::Open(path, {}, &db).ok());
  ASSERT_EQ(db->feature_joints().size(), 1u);
  EXPECT_EQ(db->feature_joints()[0].up, runtime::UpAxis::kPosZ);
  const float legs = db->feature_joints()[0].leg_length;
  EXPECT_NE(legs, 1.0f);
  EXPECT_TRUE(db->features_in_leg_lengths());
  // SKEL ends with the one skeleton's up axis and leg length; dropping them (they become padding)
  // gives the older versions' bytes.
  std::string file = Bytes(path);
  SectionEntry skel = FindEntry(file, fmt::kSkeletons);
  ASSERT_GT(skel.size, 5u);
  float stored = 0;
  std::memcpy(&stored, &file[skel.offset + skel.size - 4], 4);
  ASSERT_EQ(stored, legs);
  ASSERT_EQ(file[skel.offset + skel.size - 5], char(runtime::UpAxis::kPosZ));
  for (const float bad : {0.0f, -1.0f, INFINITY, NAN, 1e-40f}) {  // 1e-40: its inverse overflows
    std::string damaged = file;
    std::memcpy(&damaged[skel.offset + skel.size - 4], &bad, 4);
    FixHashes(&damaged, skel.entry);
    Overwrite(old, damaged);
    EXPECT_NE(Database::Open(old, {}, &db).message().find("bad skeleton 0"), std::string::npos)
        << bad;
  }
  const auto drop_tail = [&](uint64_t bytes, char version) {
    skel.size -= bytes;
    for (uint64_t k = 0; k < bytes; ++k) file[skel.offset + skel.size + k] = 0;
    std::memcpy(&file[skel.at + 16], &skel.size, 8);
    file[4] = version;
    FixHashes(&file, skel.entry);
    Overwrite(old, file);
  };

  drop_tail(4, 3);
  runtime::Status s = Database::Open(old, {}, &db);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(db->feature_joints()[0].up, runtime::UpAxis::kPosZ);
  EXPECT_EQ(db->feature_joints()[0].leg_length, 1.0f);
  EXPECT_FALSE(db->features_in_leg_lengths());
  std::vector<importers::ImportedClip> other;
  ASSERT_TRUE(importers::ImportFile(testing::Assets("gltf/wave_004.gltf"), {}, &other).ok());
  runtime::FeatureJoints joints;
  ASSERT_TRUE(runtime::QueryFeatureJoints(*db, other[0].clip, {}, std::nullopt, &joints).ok());
  EXPECT_EQ(joints.leg_length, 1.0f);

  drop_tail(1, 2);
  s = Database::Open(old, {}, &db);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(db->feature_joints()[0].up, runtime::UpAxis::kPosY);
  EXPECT_EQ(db->feature_joints()[0].leg_length, 1.0f);
  file[4] = 1;
  FixHashes(&file, 0);
  Overwrite(old, file);
  EXPECT_NE(Database::Open(old, {}, &db).message().find("format version 1, this build reads 2 to"),
            std::string::npos);
}

}  // namespace
}  // namespace mocapdb::baker
