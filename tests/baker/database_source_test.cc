// Databases opened from memory and from a caller's source: the same database as from its file,
// the index read at open and each clip's data only when it is decoded, and failed or short
// reads reported as errors that name the source.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <mutex>
#include <vector>

#include "database_bytes.h"
#include "mocapdb/baker/bake.h"
#include "mocapdb/runtime/database_format.h"
#include "mocapdb/runtime/search.h"
#include "test_data.h"

namespace mocapdb::baker {
namespace {

using runtime::Database;
using runtime::DatabaseSource;
using runtime::MemorySource;
using runtime::Status;

const std::string& AssetsDatabase() {
  static const std::string path = [] {
    const std::string p = testing::Temp("source_assets.mocapdb");
    BakeStats stats;
    EXPECT_TRUE(Bake({testing::Assets("")}, p, {}, &stats).ok());
    return p;
  }();
  return path;
}

std::span<const uint8_t> AsBytes(const std::string& s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

// Memory that records every range read (and, when it offers views, every range viewed), and
// can be told to fail from some read on.
class RecordingSource final : public DatabaseSource {
 public:
  explicit RecordingSource(std::span<const uint8_t> bytes, bool views = false)
      : inner_(MemorySource(bytes, "recorded")), views_(views) {}
  const std::string& name() const override { return inner_->name(); }
  uint64_t size() const override { return inner_->size(); }
  Status Read(uint64_t offset, uint64_t count, uint8_t* out) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    reads_.push_back({offset, count});
    if (fail_) return Status::IoError("recorded: the disk is gone");
    return inner_->Read(offset, count, out);
  }
  std::span<const uint8_t> View(uint64_t offset, uint64_t count) const override {
    if (!views_) return {};
    std::lock_guard<std::mutex> lock(mutex_);
    views_seen_.push_back({offset, count});
    return inner_->View(offset, count);
  }
  std::vector<std::pair<uint64_t, uint64_t>> TakeReads() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return std::exchange(reads_, {});
  }
  std::vector<std::pair<uint64_t, uint64_t>> TakeViews() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return std::exchange(views_seen_, {});
  }
  void Fail() { fail_ = true; }

 private:
  std::unique_ptr<DatabaseSource> inner_;
  bool views_ = false;
  mutable std::mutex mutex_;
  mutable std::vector<std::pair<uint64_t, uint64_t>> reads_, views_seen_;
  std::atomic<bool> fail_{false};
};

// The assets' database through a recording source (the source stays the database's).
void OpenRecorded(const std::string& bytes, RecordingSource** source,
                  std::unique_ptr<Database>* db) {
  auto owned = std::make_unique<RecordingSource>(AsBytes(bytes));
  *source = owned.get();
  ASSERT_TRUE(Database::Open(std::move(owned), {}, db).ok());
}

TEST(DatabaseSource, MemoryOpensTheSameDatabaseAsItsFile) {
  const std::string bytes = testing::Bytes(AssetsDatabase());
  std::unique_ptr<Database> file, memory;
  ASSERT_TRUE(Database::Open(AssetsDatabase(), {}, &file).ok());
  ASSERT_TRUE(Database::Open(MemorySource(AsBytes(bytes), "assets in memory"), {}, &memory).ok());
  EXPECT_EQ(memory->name(), "assets in memory");
  EXPECT_EQ(memory->file_size(), bytes.size());
  ASSERT_EQ(memory->clips().size(), file->clips().size());
  ASSERT_GT(file->clips().size(), 2u);
  EXPECT_TRUE(memory->VerifySections().ok());
  for (uint32_t c = 0; c < file->clips().size(); ++c) {
    EXPECT_EQ(memory->clips()[c].name, file->clips()[c].name);
    std::shared_ptr<const std::vector<float>> a, b;
    ASSERT_TRUE(file->DecodedClip(c, &a).ok());
    ASSERT_TRUE(memory->DecodedClip(c, &b).ok());
    EXPECT_EQ(0, std::memcmp(a->data(), b->data(), a->size() * sizeof(float)));
    EXPECT_EQ(a->size(), b->size());
  }
  runtime::Query query;
  ASSERT_TRUE(runtime::PrepareQuery(*memory, 0, {}, &query).ok());
  std::vector<runtime::SearchHit> from_file, from_memory;
  runtime::SearchStats stats;
  runtime::SearchOptions options;
  options.exclude_clip = 0;
  ASSERT_TRUE(runtime::Searcher(*file).Search(query, options, &from_file, &stats).ok());
  ASSERT_TRUE(runtime::Searcher(*memory).Search(query, options, &from_memory, &stats).ok());
  ASSERT_FALSE(from_file.empty());
  ASSERT_EQ(from_memory.size(), from_file.size());
  for (size_t i = 0; i < from_file.size(); ++i) {
    EXPECT_EQ(from_memory[i].clip, from_file[i].clip);
    EXPECT_EQ(from_memory[i].dtw, from_file[i].dtw);
  }
}

TEST(DatabaseSource, OpenReadsTheIndexAndDecodingReadsOnlyTheClip) {
  const std::string bytes = testing::Bytes(AssetsDatabase());
  RecordingSource* source = nullptr;
  std::unique_ptr<Database> db;
  ASSERT_NO_FATAL_FAILURE(OpenRecorded(bytes, &source, &db));
  const runtime::DatabaseSection* data = db->FindSection(runtime::dbformat::kData);
  ASSERT_NE(data, nullptr);
  uint64_t at_open = 0;
  for (const auto& [offset, count] : source->TakeReads()) {
    at_open += count;
    EXPECT_TRUE(offset + count <= data->offset || offset >= data->offset + data->size)
        << "open read clip data at " << offset;
  }
  EXPECT_LT(at_open, bytes.size() - data->size + 1);
  const uint32_t clip = uint32_t(db->clips().size() - 1);
  const runtime::DatabaseClip& c = db->clips()[clip];
  std::shared_ptr<const std::vector<float>> values;
  ASSERT_TRUE(db->DecodedClip(clip, &values).ok());
  const auto reads = source->TakeReads();
  ASSERT_EQ(reads.size(), 1u);
  EXPECT_EQ(reads[0].first, data->offset + c.data_offset);
  EXPECT_EQ(reads[0].second, c.data_size);
  ASSERT_TRUE(db->DecodedClip(clip, &values).ok());  // cached: no read
  EXPECT_TRUE(source->TakeReads().empty());
}

// A source that holds the bytes in memory (MemorySource) is decoded from in place: no clip data
// is copied, and the data is still checked against its hash before it is decoded.
TEST(DatabaseSource, MemoryIsDecodedInPlaceAndStillChecked) {
  const std::string bytes = testing::Bytes(AssetsDatabase());
  std::unique_ptr<Database> file;
  ASSERT_TRUE(Database::Open(AssetsDatabase(), {}, &file).ok());
  auto owned = std::make_unique<RecordingSource>(AsBytes(bytes), /*views=*/true);
  RecordingSource* source = owned.get();
  std::unique_ptr<Database> db;
  ASSERT_TRUE(Database::Open(std::move(owned), {}, &db).ok());
  source->TakeReads();
  const uint32_t clip = uint32_t(db->clips().size() - 1);
  const runtime::DatabaseClip& c = db->clips()[clip];
  const uint64_t at = db->FindSection(runtime::dbformat::kData)->offset + c.data_offset;
  std::shared_ptr<const std::vector<float>> values, expected, block;
  ASSERT_TRUE(db->DecodedClip(clip, &values).ok());
  ASSERT_TRUE(file->DecodedClip(clip, &expected).ok());
  ASSERT_EQ(values->size(), expected->size());
  EXPECT_EQ(0, std::memcmp(values->data(), expected->data(), values->size() * sizeof(float)));
  uint32_t first = 0;
  ASSERT_TRUE(db->DecodedBlock(clip, c.frame_count - 1, &block, &first).ok());
  const size_t channels = values->size() / c.frame_count;
  EXPECT_EQ(0, std::memcmp(block->data(), values->data() + size_t(first) * channels,
                           block->size() * sizeof(float)));
  EXPECT_TRUE(source->TakeReads().empty());
  const auto views = source->TakeViews();
  ASSERT_EQ(views.size(), 2u);  // the whole clip, then its checked data for the blocks
  for (const auto& [offset, count] : views) {
    EXPECT_EQ(offset, at);
    EXPECT_EQ(count, c.data_size);
  }
  std::vector<uint8_t> copy;  // the public read still hands out a copy of its own
  ASSERT_TRUE(db->ReadClipBlob(clip, &copy).ok());
  ASSERT_EQ(copy.size(), c.data_size);
  EXPECT_EQ(0, std::memcmp(copy.data(), bytes.data() + at, copy.size()));

  std::string damaged = bytes;  // one byte of the clip's data flipped
  damaged[at + c.data_size / 2] ^= 0x10;
  std::unique_ptr<Database> bad;
  ASSERT_TRUE(Database::Open(MemorySource(AsBytes(damaged), "damaged"), {}, &bad).ok());
  Status s = bad->DecodedClip(clip, &values);
  EXPECT_NE(s.message().find("data checksum mismatch"), std::string::npos) << s.message();
  s = bad->DecodedBlock(clip, 0, &block, &first);
  EXPECT_NE(s.message().find("data checksum mismatch"), std::string::npos) << s.message();
  EXPECT_TRUE(bad->DecodedClip(0, &values).ok());  // the other clips are intact
}

// The counters an engine reads for its memory and I/O budgets count what happened, and TrimCache
// evicts least recently used entries first.
TEST(DatabaseSource, StatsCountReadsDecodesHitsAndEvictions) {
  const std::string bytes = testing::Bytes(AssetsDatabase());
  RecordingSource* source = nullptr;
  std::unique_ptr<Database> db;
  ASSERT_NO_FATAL_FAILURE(OpenRecorded(bytes, &source, &db));
  const auto read_bytes = [](const std::vector<std::pair<uint64_t, uint64_t>>& reads) {
    uint64_t n = 0;
    for (const auto& r : reads) n += r.second;
    return n;
  };
  const auto at_open = source->TakeReads();
  Database::Stats s = db->stats();
  EXPECT_EQ(s.reads, at_open.size());
  EXPECT_EQ(s.bytes_read, read_bytes(at_open));
  EXPECT_EQ(s.decodes, 0u);
  EXPECT_EQ(s.cache_entries, 0u);
  EXPECT_EQ(s.cache_budget, Database::Options().cache_bytes);

  const uint32_t clip = uint32_t(db->clips().size() - 1);
  const runtime::DatabaseClip& c = db->clips()[clip];
  const size_t channels = size_t(db->skeletons()[c.skeleton].channel_count());
  std::shared_ptr<const std::vector<float>> values, block;
  ASSERT_TRUE(db->DecodedClip(clip, &values).ok());
  s = db->stats();
  EXPECT_EQ(s.reads, at_open.size() + 1);
  EXPECT_EQ(s.bytes_read, read_bytes(at_open) + c.data_size);
  EXPECT_EQ(s.decodes, 1u);
  EXPECT_EQ(s.values_decoded, c.frame_count * channels);
  EXPECT_EQ(s.cache_entries, 1u);
  EXPECT_EQ(s.cache_bytes, c.frame_count * channels * sizeof(float));
  ASSERT_TRUE(db->DecodedClip(clip, &values).ok());
  ASSERT_TRUE(db->DecodedFeatureChannels(clip, &values).ok());  // the whole clip serves
  s = db->stats();
  EXPECT_EQ(s.cache_hits, 2u);
  EXPECT_EQ(s.decodes, 1u);
  EXPECT_EQ(s.reads, at_open.size() + 1);

  uint32_t first = 0;  // a block: its clip's checked data is read and kept beside it
  ASSERT_TRUE(db->DecodedBlock(clip, 0, &block, &first).ok());
  s = db->stats();
  EXPECT_EQ(s.decodes, 2u);
  EXPECT_EQ(s.values_decoded, c.frame_count * channels + block->size());
  EXPECT_EQ(s.reads, at_open.size() + 2);
  EXPECT_EQ(s.cache_entries, 3u);
  const uint64_t whole_bytes = values->size() * sizeof(float);
  EXPECT_GT(s.scratch_bytes, 0u);
  db->TrimCache(s.cache_bytes - 1);  // the least recently used goes: the whole clip
  s = db->stats();
  EXPECT_EQ(s.evictions, 1u);
  EXPECT_GT(s.scratch_bytes, 0u);  // only a trim to 0 frees the scratch
  EXPECT_EQ(s.cache_entries, 2u);
  EXPECT_EQ(db->cache_bytes_in_use(), s.cache_bytes);
  ASSERT_TRUE(db->DecodedBlock(clip, 0, &block, &first).ok());  // still there
  EXPECT_EQ(db->stats().cache_hits, 3u);
  ASSERT_TRUE(db->DecodedClip(clip, &values).ok());  // gone: decoded again, from the kept data
  s = db->stats();
  EXPECT_EQ(s.decodes, 3u);
  EXPECT_EQ(s.reads, at_open.size() + 2);
  EXPECT_EQ(s.cache_entries, 3u);
  EXPECT_GE(s.cache_bytes, whole_bytes);
  db->ClearCache();
  s = db->stats();
  EXPECT_EQ(s.evictions, 4u);
  EXPECT_EQ(s.cache_entries, 0u);
  EXPECT_EQ(s.cache_bytes, 0u);
  EXPECT_EQ(s.scratch_bytes, 0u);
  EXPECT_EQ(values->size(), c.frame_count * channels);  // what callers hold stays valid
}

// A source that says it holds far more than it does (an archive entry with a wrong size), with a
// header that agrees and a table entry naming a 60 GiB section read at open: the open fails when
// the reads pass the real bytes, having asked for a piece at a time, not for the section.
TEST(DatabaseSource, AnOverstatedSizeCostsOnlyWhatTheSourceDelivers) {
  std::string bytes = testing::Bytes(AssetsDatabase());
  const uint64_t claimed = bytes.size() + (uint64_t{64} << 30);
  std::memcpy(&bytes[16], &claimed, 8);  // the header's file size
  const testing::SectionEntry parameters =
      testing::FindEntry(bytes, runtime::dbformat::kParameters);
  const uint64_t huge = uint64_t{60} << 30;
  std::memcpy(&bytes[parameters.at + 16], &huge, 8);
  testing::FixHeaderHash(&bytes);

  // Records the largest read it was asked for (it goes with the database when the open fails).
  class Overstated final : public DatabaseSource {
   public:
    Overstated(const std::string& bytes, uint64_t claimed, uint64_t* largest)
        : bytes_(bytes), claimed_(claimed), largest_(largest) {}
    const std::string& name() const override { return name_; }
    uint64_t size() const override { return claimed_; }
    Status Read(uint64_t offset, uint64_t count, uint8_t* out) const override {
      *largest_ = std::max(*largest_, count);
      if (offset > bytes_.size() || count > bytes_.size() - offset) {
        return Status::IoError("overstated: no bytes past " + std::to_string(bytes_.size()));
      }
      std::memcpy(out, bytes_.data() + offset, count);
      return Status::Ok();
    }

   private:
    const std::string& bytes_;
    uint64_t claimed_;
    uint64_t* largest_;
    std::string name_ = "overstated";
  };
  uint64_t largest = 0;
  std::unique_ptr<Database> db;
  const Status s = Database::Open(std::make_unique<Overstated>(bytes, claimed, &largest), {}, &db);
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.code(), runtime::StatusCode::kIo) << s.message();
  EXPECT_NE(s.message().find("no bytes past"), std::string::npos) << s.message();
  EXPECT_EQ(db, nullptr);
  EXPECT_GT(largest, 0u);
  EXPECT_LE(largest, uint64_t{16} << 20);  // a piece, however large the section claims to be
}

// Streaming playback decodes restart blocks: the clip's compressed data is read and checked once,
// not once per block (a block costs a block, however long its clip), and the blocks give the
// clip's frames.
TEST(DatabaseSource, StreamingReadsAClipsDataOnceForAllItsBlocks) {
  const std::string bytes = testing::Bytes(AssetsDatabase());
  RecordingSource* source = nullptr;
  std::unique_ptr<Database> db;
  ASSERT_NO_FATAL_FAILURE(OpenRecorded(bytes, &source, &db));
  const runtime::DatabaseSection* data = db->FindSection(runtime::dbformat::kData);
  uint32_t clip = 0;  // the longest clip: the most blocks
  for (uint32_t c = 0; c < db->clips().size(); ++c) {
    if (db->clips()[c].frame_count > db->clips()[clip].frame_count) clip = c;
  }
  const runtime::DatabaseClip& c = db->clips()[clip];
  std::shared_ptr<const std::vector<float>> whole;
  {
    std::unique_ptr<Database> file;
    ASSERT_TRUE(Database::Open(AssetsDatabase(), {}, &file).ok());
    ASSERT_TRUE(file->DecodedClip(clip, &whole).ok());
  }
  const size_t channels = whole->size() / c.frame_count;
  for (int pass = 0; pass < 2; ++pass) {
    (void)source->TakeReads();
    uint32_t blocks = 0;
    for (uint32_t frame = 0; frame < c.frame_count;) {
      std::shared_ptr<const std::vector<float>> block;
      uint32_t first = 0;
      ASSERT_TRUE(db->DecodedBlock(clip, frame, &block, &first).ok());
      ASSERT_EQ(first, frame);
      ASSERT_EQ(0, std::memcmp(block->data(), whole->data() + size_t{first} * channels,
                               block->size() * sizeof(float)));
      frame += uint32_t(block->size() / channels);
      ++blocks;
    }
    EXPECT_GT(blocks, 2u);
    const auto reads = source->TakeReads();
    ASSERT_EQ(reads.size(), 1u) << blocks << " blocks";
    EXPECT_EQ(reads[0].first, data->offset + c.data_offset);
    EXPECT_EQ(reads[0].second, c.data_size);
    EXPECT_GT(db->cache_bytes_in_use(), c.data_size);  // the checked data is cached too
    db->ClearCache();                                  // the next pass reads it again
  }
}

TEST(DatabaseSource, FailedAndShortReadsAreErrorsThatNameTheSource) {
  const std::string bytes = testing::Bytes(AssetsDatabase());
  {
    auto owned = std::make_unique<RecordingSource>(AsBytes(bytes));
    owned->Fail();
    std::unique_ptr<Database> db;
    const Status s = Database::Open(std::move(owned), {}, &db);
    EXPECT_FALSE(s.ok());
    EXPECT_EQ(s.message(), "recorded: the disk is gone");
    EXPECT_EQ(db, nullptr);
  }
  auto owned = std::make_unique<RecordingSource>(AsBytes(bytes));
  RecordingSource* source = owned.get();
  std::unique_ptr<Database> db;
  ASSERT_TRUE(Database::Open(std::move(owned), {}, &db).ok());
  runtime::Query query;
  ASSERT_TRUE(runtime::PrepareQuery(*db, 0, {}, &query).ok());
  db->ClearCache();
  source->Fail();
  // A failed read stays an I/O failure through every layer that adds its context, so that a
  // caller can tell it from damage (the plugin returns MOCAPDB_ERROR_IO for it).
  const auto expect_io = [](const Status& st) {
    EXPECT_FALSE(st.ok());
    EXPECT_EQ(st.code(), runtime::StatusCode::kIo) << st.message();
    EXPECT_NE(st.message().find("the disk is gone"), std::string::npos) << st.message();
  };
  std::shared_ptr<const std::vector<float>> values;
  Status s = db->DecodedClip(0, &values);
  expect_io(s);
  std::string header;
  std::vector<uint8_t> record;
  expect_io(db->ReadFormatRecord(0, &header, &record));
  expect_io(db->VerifySections());
  runtime::Query other;
  expect_io(runtime::PrepareQuery(*db, 0, {}, &other));
  runtime::Searcher searcher(*db);
  std::vector<runtime::SearchHit> hits;
  runtime::SearchOptions search;
  search.method = runtime::SearchMethod::kNoFilter;  // decodes every clip
  runtime::SearchStats stats;
  expect_io(searcher.Search(query, search, &hits, &stats));

  // Memory that ends early is a truncated database, whatever byte it ends at.
  for (const size_t keep : {size_t{0}, size_t{10}, bytes.size() / 2, bytes.size() - 1}) {
    std::unique_ptr<Database> cut;
    s = Database::Open(MemorySource(AsBytes(bytes).first(keep), "cut"), {}, &cut);
    ASSERT_FALSE(s.ok()) << keep;
    EXPECT_EQ(s.code(), runtime::StatusCode::kError) << s.message();  // damage, not I/O
    EXPECT_EQ(s.message().rfind("cut: ", 0), 0u) << s.message();
  }
  std::unique_ptr<Database> none;
  EXPECT_FALSE(Database::Open(std::unique_ptr<DatabaseSource>(), {}, &none).ok());
}

}  // namespace
}  // namespace mocapdb::baker
