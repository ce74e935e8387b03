// Damaged databases: every byte flipped, every truncation. Whatever the damage, open, verify,
// decode, re-export, search, streaming playback and the feature store each end in an error with
// a message, or return exactly what the intact database returns: never a crash, a hang, or
// wrong data passed off as good.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>

#include "database_bytes.h"
#include "mocapdb/baker/bake.h"
#include "mocapdb/importers/bvh.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/runtime/sampling.h"
#include "mocapdb/runtime/search.h"
#include "test_data.h"

namespace mocapdb::baker {
namespace {

using runtime::Database;
using runtime::Status;
using testing::Temp;

// What each operation gave: its result serialized, or nullopt for an error.
struct Outcome {
  bool opened = false, verified = false;
  std::vector<std::optional<std::string>> results;
  size_t errors_without_message = 0;
};

std::optional<std::string> Keep(const Status& s, std::string result, Outcome* o) {
  if (s.ok()) return result;
  if (s.message().empty()) ++o->errors_without_message;
  return std::nullopt;
}

Outcome RunAll(const std::string& path) {
  Outcome o;
  std::unique_ptr<Database> db;
  const Status opened = Database::Open(path, {size_t{1} << 20}, &db);
  o.opened = opened.ok();
  if (!o.opened) {
    o.errors_without_message += opened.message().empty();
    return o;
  }
  const Status verified = db->VerifySections();
  o.verified = verified.ok();
  o.errors_without_message += !o.verified && verified.message().empty();
  for (uint32_t c = 0; c < db->clips().size(); ++c) {
    // Decode (the values' bits), then re-export as BVH text, as `mocapdb extract` does.
    std::shared_ptr<const std::vector<float>> values;
    Status s = db->DecodedClip(c, &values);
    std::string bits;
    if (s.ok()) bits.assign(reinterpret_cast<const char*>(values->data()), values->size() * 4);
    o.results.push_back(Keep(s, bits, &o));
    std::string text = "not a BVH source";
    importers::BvhFormat format;
    const bool bvh = db->clips()[c].format_template != UINT32_MAX;
    if (values == nullptr) s = Status::Error("clip not decoded");  // re-export needs the values
    if (bvh && s.ok()) s = baker::ReadBvhFormat(*db, c, &format);
    if (bvh && s.ok()) {
      runtime::Clip clip;
      clip.skeleton = db->skeletons()[db->clips()[c].skeleton];
      clip.frame_time = db->clips()[c].frame_time;
      clip.frame_count = int32_t(db->clips()[c].frame_count);
      clip.values = *values;
      s = importers::WriteBvh(clip, format, &text);
    }
    o.results.push_back(Keep(s, text, &o));
    // Search with this clip as the query.
    runtime::Query query;
    s = runtime::PrepareQuery(*db, c, {}, &query);
    std::vector<runtime::SearchHit> hits;
    runtime::SearchStats stats;
    runtime::Searcher searcher(*db);
    runtime::SearchOptions options;
    options.method = runtime::SearchMethod::kNoFilter;  // every clip decoded and matched
    if (s.ok()) s = searcher.Search(query, options, &hits, &stats);
    std::string ranked;
    for (const runtime::SearchHit& h : hits) {
      char line[96];
      std::snprintf(line, sizeof(line), "%u %.9g %u %u;", h.clip, h.dtw, h.start_frame,
                    h.end_frame);
      ranked += line;
    }
    o.results.push_back(Keep(s, ranked, &o));
    // Streaming playback: the pose a third of the way in (restart blocks, not the whole clip).
    std::vector<runtime::JointTransform> pose(
        size_t(db->skeletons()[db->clips()[c].skeleton].joint_count()));
    const double time = db->clips()[c].frame_count * db->clips()[c].frame_time / 3;
    s = runtime::SampleClipJob{db.get(), c, time, pose}.Run();
    std::string sampled;  // the floats, not the struct (it has padding)
    for (const runtime::JointTransform& t : pose) {
      const float f[10] = {t.translation.x(), t.translation.y(), t.translation.z(), t.rotation.x(),
                           t.rotation.y(),    t.rotation.z(),    t.rotation.w(),    t.scale.x(),
                           t.scale.y(),       t.scale.z()};
      sampled.append(reinterpret_cast<const char*>(f), sizeof(f));
    }
    o.results.push_back(Keep(s, sampled, &o));
  }
  // The curves motion matching keeps (every clip's feature channels, decoded outside the cache).
  runtime::FeatureStore store;
  const Status built = runtime::FeatureStore::Build(*db, &store);
  std::string curves;
  for (uint32_t c = 0; built.ok() && c < store.clip_count(); ++c) {
    curves.append(reinterpret_cast<const char*>(store.curve(c).data()),
                  store.curve(c).size_bytes());
  }
  o.results.push_back(Keep(built, curves, &o));
  return o;
}

// The damaged outcome is acceptable if nothing it returned as good differs from the intact one.
void ExpectNoWrongData(const Outcome& good, const Outcome& bad, const std::string& what,
                       size_t* wrong) {
  EXPECT_EQ(bad.errors_without_message, 0u) << what;
  if (!bad.opened) return;
  if (bad.results.size() != good.results.size()) {
    ++*wrong;
    ADD_FAILURE() << what << ": opened with " << bad.results.size() << " results, not "
                  << good.results.size();
    return;
  }
  for (size_t i = 0; i < bad.results.size(); ++i) {
    if (bad.results[i].has_value() && *bad.results[i] != *good.results[i]) {
      ++*wrong;
      ADD_FAILURE() << what << ": operation " << i << " returned wrong data as good";
    }
  }
}

class DamagedDatabase : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // Two short clips (the first 20 frames of two bundled ones) keep the sweep quick; the second
    // printed from doubles, so that its clip carries the digits its record leaves out.
    const std::string dir = Temp("damage_inputs");
    std::filesystem::create_directories(dir);
    for (const char* name : {"walk_001", "wave_002"}) {
      std::string text;
      ASSERT_TRUE(
          importers::ReadFile(testing::Assets(std::string("bvh/") + name + ".bvh"), 1u << 30, &text)
              .ok());
      const size_t frames = text.find("Frames:");
      const size_t motion = text.find('\n', text.find("Frame Time:", frames)) + 1;
      size_t end = motion;
      for (int f = 0; f < 20; ++f) end = text.find('\n', end) + 1;
      const std::string head = text.substr(0, frames) + "Frames: 20\n";
      const std::string time_line =
          text.substr(text.find("Frame Time:", frames), motion - text.find("Frame Time:", frames));
      const std::string clip = head + time_line + text.substr(motion, end - motion);
      Write(dir + "/" + name + ".bvh",
            std::string(name) == "wave_002" ? testing::DoublePrinted(clip, 7.3000001) : clip);
    }
    path_ = Temp("damage_base.mocapdb");
    BakeStats stats;
    const Status s = Bake({dir}, path_, {}, &stats);
    ASSERT_TRUE(s.ok()) << s.message();
    ASSERT_TRUE(importers::ReadFile(path_, 1u << 30, &bytes_).ok());
    std::unique_ptr<Database> db;
    ASSERT_TRUE(Database::Open(path_, {0}, &db).ok());
    importers::BvhFormat format;
    ASSERT_TRUE(ReadBvhFormat(*db, 1, &format).ok());
    std::string tpl;
    std::vector<uint8_t> record;
    ASSERT_TRUE(db->ReadFormatRecord(1, &tpl, &record).ok());
    ASSERT_EQ(db->clips()[1].name, "wave_002");
    ASSERT_EQ(record[0], 2);  // the record leaves out carried exceptions
    good_ = RunAll(path_);
    ASSERT_TRUE(good_.opened && good_.verified);
    for (const auto& r : good_.results) ASSERT_TRUE(r.has_value());
  }
  static void Write(const std::string& path, const std::string& bytes) {
    FILE* f = std::fopen(path.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    ASSERT_EQ(std::fwrite(bytes.data(), 1, bytes.size(), f), bytes.size());
    std::fclose(f);
  }
  static inline std::string path_, bytes_;
  static inline Outcome good_;
};

TEST_F(DamagedDatabase, EveryByteFlipped) {
  const std::string bad_path = Temp("damage_flip.mocapdb");
  size_t wrong = 0, verified = 0;
  for (size_t pos = 0; pos < bytes_.size(); ++pos) {
    std::string bad = bytes_;
    bad[pos] = char(bad[pos] ^ (1 << (pos % 8)));  // every bit position, across the file
    Write(bad_path, bad);
    const Outcome o = RunAll(bad_path);
    verified += o.opened && o.verified;
    ExpectNoWrongData(good_, o, "byte " + std::to_string(pos), &wrong);
  }
  EXPECT_EQ(verified, 0u) << "flips that verify, of " << bytes_.size();
  EXPECT_EQ(wrong, 0u);
}

TEST_F(DamagedDatabase, EveryTruncation) {
  const std::string bad_path = Temp("damage_cut.mocapdb");
  size_t wrong = 0, opened = 0;
  for (size_t length = 0; length < bytes_.size(); ++length) {
    Write(bad_path, bytes_.substr(0, length));
    const Outcome o = RunAll(bad_path);
    opened += o.opened;
    ExpectNoWrongData(good_, o, "length " + std::to_string(length), &wrong);
  }
  // The header records the file size: a shorter file never opens.
  EXPECT_EQ(opened, 0u);
  EXPECT_EQ(wrong, 0u);
}

// A clip table pointing a clip at another clip's data, its checksums fixed up (what a buggy
// writer or a bad merge of databases would leave): the data passes its own hash, so only the
// check against the clip's frames and skeleton catches it, and every path that decodes a clip
// must make that check, not only the cache's.
TEST(DamagedClipTable, AnotherClipsDataIsRefusedByEveryDecode) {
  namespace fmt = runtime::dbformat;
  const std::string path = Temp("swapped_data.mocapdb");
  BakeStats stats;
  ASSERT_TRUE(Bake({testing::Assets("bvh/walk_001.bvh"), testing::Assets("bvh/run_002.bvh")}, path,
                   {}, &stats)
                  .ok());
  std::unique_ptr<Database> db;
  ASSERT_TRUE(Database::Open(path, {}, &db).ok());
  ASSERT_EQ(db->clips().size(), 2u);
  ASSERT_NE(db->clips()[0].frame_count, db->clips()[1].frame_count);
  // Each clip's entry holds its data's offset, size and hash, in that order: found by the hash.
  std::string file = testing::Bytes(path);
  const testing::SectionEntry table = testing::FindEntry(file, fmt::kClips);
  const std::string section = file.substr(table.offset, table.size);
  size_t at[2];
  for (int c = 0; c < 2; ++c) {
    const std::string hash(reinterpret_cast<const char*>(&db->clips()[c].data_hash), 8);
    ASSERT_NE(section.find(hash), std::string::npos);
    at[c] = table.offset + section.find(hash) - 16;
  }
  const std::string entry0 = file.substr(at[0], 24);
  file.replace(at[0], 24, file.substr(at[1], 24));
  file.replace(at[1], 24, entry0);
  testing::FixHashes(&file, table.entry);
  testing::Overwrite(path, file);
  ASSERT_TRUE(Database::Open(path, {}, &db).ok());  // every section is consistent in itself

  const auto refused = [](const Status& s) {
    return !s.ok() &&
           s.message().find("clip 'walk_001': data does not fit its skeleton") != std::string::npos;
  };
  std::shared_ptr<const std::vector<float>> cached;
  EXPECT_TRUE(refused(db->DecodedClip(0, &cached)));
  EXPECT_TRUE(refused(db->DecodedFeatureChannels(0, &cached)));
  std::vector<float> values;
  EXPECT_TRUE(refused(db->DecodeUncached(0, &values)));
  importers::BvhFormat format;
  EXPECT_TRUE(refused(ReadBvhFormat(*db, 0, &format, &values)));
  runtime::FeatureStore features;
  EXPECT_TRUE(refused(runtime::FeatureStore::Build(*db, &features)));
  runtime::DecodedStore decoded;
  EXPECT_TRUE(refused(runtime::DecodedStore::Load(*db, &decoded)));
}

}  // namespace
}  // namespace mocapdb::baker
