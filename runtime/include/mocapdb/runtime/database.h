#pragma once

#include <atomic>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "mocapdb/runtime/clip.h"
#include "mocapdb/runtime/clip_codec.h"
#include "mocapdb/runtime/database_source.h"
#include "mocapdb/runtime/motion_index.h"
#include "mocapdb/runtime/status.h"

namespace mocapdb::runtime {

// What the database says of one clip (docs/database.md, section CLIP).
struct DatabaseClip {
  std::string name;
  std::string source_path;
  std::vector<Label> labels;
  uint32_t skeleton = 0;
  uint32_t frame_count = 0;
  double frame_time = 0;
  uint8_t source_format = 0;  // 0 BVH, 1 glTF
  uint32_t group = 0;  // kNoGroup for a clip of an unindexed skeleton (FeatureJoints::indexed)
  uint64_t original_bytes = 0;                                   // size of the source file
  uint64_t data_offset = 0, data_size = 0, data_hash = 0;        // within DATA
  uint32_t format_template = UINT32_MAX;                         // BVH header template, or none
  uint64_t record_offset = 0, record_size = 0, record_hash = 0;  // within FREC
};

constexpr uint32_t kNoGroup = UINT32_MAX;

struct DatabaseGroup {
  MotionIndex center;
  std::vector<uint32_t> members;
};

struct DatabaseParameters {
  double acc_threshold = kAccThreshold;
  double join_threshold = 0.75;
  double simplify_ratio = 0.2;
  CodecOptions codec;
};

struct DatabaseSection {
  uint32_t tag = 0;
  uint64_t offset = 0, size = 0, hash = 0;
};

// A database opened for reading. Open reads the header, the section table, the skeletons, the
// clip table, both index levels and the header templates (each checked against its hash): memory
// is O(index), not O(data). Clip data and format records are read on demand (pread) and checked
// against their hashes; decoded clips are kept in a cache bounded by a byte budget. All methods
// are safe to call from many threads at once.
class Database {
 public:
  struct Options {
    size_t cache_bytes = size_t{64} << 20;
  };
  // A database file (OpenFileSource).
  static Status Open(const std::string& path, const Options& options,
                     std::unique_ptr<Database>* out);
  // Any source: memory the caller holds (MemorySource), the engine's own file system.
  static Status Open(std::unique_ptr<DatabaseSource> source, const Options& options,
                     std::unique_ptr<Database>* out);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  const DatabaseParameters& parameters() const { return parameters_; }
  const std::vector<Skeleton>& skeletons() const { return skeletons_; }
  // The joints each skeleton's features are measured on (as the baker found them).
  const std::vector<FeatureJoints>& feature_joints() const { return feature_joints_; }
  const std::vector<DatabaseClip>& clips() const { return clips_; }
  const std::vector<MotionIndex>& clip_indexes() const { return clip_indexes_; }
  const std::vector<DatabaseGroup>& groups() const { return groups_; }
  const std::vector<DatabaseSection>& sections() const { return sections_; }
  uint64_t file_size() const { return file_size_; }
  const std::string& name() const { return path_; }  // the source's: what errors say
  uint16_t format_version() const { return format_version_; }
  // Whether the features are in leg lengths (format version 4 on), as a query's must then be.
  bool features_in_leg_lengths() const { return format_version_ >= 4; }
  int FindClip(const std::string& name) const;
  // Per clip, 1 where it has the label `key` with `value`, else 0: the eligible clips of a search
  // (SearchOptions::eligible) or a matcher among one label's clips. Returns how many have it.
  uint32_t ClipsWithLabel(std::string_view key, std::string_view value,
                          std::vector<uint8_t>* mask) const;
  // Whether the clip has a motion index (its skeleton's hands, feet and head were found): only
  // such clips are in groups, have feature bounds and take part in searches.
  bool indexed(uint32_t clip) const {
    return clip < clips_.size() && feature_joints_[clips_[clip].skeleton].indexed();
  }
  // The clip's feature boxes as stored (DecodeFeatureBoxes reads them; `samples` of the curve at
  // bound_period() seconds apart, bound_segment() per box), or false when the database has none
  // (baked without them, or before they existed): the search then decodes every candidate.
  bool FeatureBoundsOf(uint32_t clip, std::span<const uint8_t>* bytes, uint32_t* samples) const;
  uint32_t bound_segment() const { return bound_segment_; }
  double bound_period() const { return bound_period_; }
  // The frame time searches compare curves at (ReferenceFrameTime), found once at open.
  double reference_frame_time() const { return reference_frame_time_; }
  // The section with this tag (dbformat::kData, ...), or nullptr.
  const DatabaseSection* FindSection(uint32_t tag) const;

  // The clip's compressed blob, checked against the clip table's hash.
  Status ReadClipBlob(uint32_t clip, std::vector<uint8_t>* blob) const;
  // The clip's decoded values (frame-major), through the cache.
  Status DecodedClip(uint32_t clip, std::shared_ptr<const std::vector<float>>* values) const;
  // The same with only the channels its features read (feature_joints(); the baker codes them
  // first in each block) and the constants decoded, the others 0: what a search needs, for about
  // 70% of the work on the Bandai skeletons (codec_bench). Through the same cache (a whole decode
  // already there serves); clips baked without the split decode whole.
  Status DecodedFeatureChannels(uint32_t clip,
                                std::shared_ptr<const std::vector<float>>* values) const;
  // Frames [first, first + count) of what DecodedFeatureChannels gives (frame-major; channels
  // it leaves out are not written), into the caller's `out` (count x channels): copied from a
  // decode of the clip that the cache holds, else decoded alone (the restart blocks that hold
  // them: about count frames plus one block of work), with the clip's checked compressed data
  // cached as for streaming. What a search uses when it needs only parts of a long candidate.
  Status DecodeFeatureFrames(uint32_t clip, uint32_t first, uint32_t count,
                             std::span<float> out) const;
  // The clip decoded into the caller's `values` (frame-major), checked as DecodedClip checks it,
  // outside the cache: what one pass over every clip (a FeatureStore, a DecodedStore, a tool)
  // uses, so it leaves the cache alone. lead_only as DecodedFeatureChannels. With `decimals`,
  // whole clips only: the decimals the clip carries too (DecodeClipDecimals; what re-exporting a
  // BVH clip byte for byte needs).
  Status DecodeUncached(uint32_t clip, std::vector<float>* values, bool lead_only = false,
                        std::vector<ValueDecimal>* decimals = nullptr) const;
  // The restart block holding `frame`, decoded alone (about one restart interval of work),
  // through the same cache: its frames from *first_frame on. What streaming playback uses.
  Status DecodedBlock(uint32_t clip, uint32_t frame,
                      std::shared_ptr<const std::vector<float>>* values,
                      uint32_t* first_frame) const;
  // What re-exporting a BVH clip byte for byte needs: its header template and format record.
  Status ReadFormatRecord(uint32_t clip, std::string* header_template,
                          std::vector<uint8_t>* record) const;
  // The clip's record as stored (hash checked; empty when it has none): a BVH clip's format
  // record, or for the first clip of a glTF file the baker's record of its source files
  // (baker::ReadSourceRecord).
  Status ReadClipRecord(uint32_t clip, std::vector<uint8_t>* record) const;
  // Checks every section's hash, including the data (reads the whole file).
  Status VerifySections() const;
  size_t cache_bytes_in_use() const;
  // Evicts the least recently used entries until at most `bytes` are in use; the budget stays.
  // What an engine calls under memory pressure. Clips held by callers stay alive. At 0 the
  // pooled decoder scratch goes too.
  void TrimCache(size_t bytes) const;
  // Drops every decoded clip from the cache (cold-cache measurements): TrimCache(0).
  void ClearCache() const { TrimCache(0); }

  // What the database has done since it opened, for an engine's memory and I/O counters. Each
  // field is exact; taken from many threads at once they are read one by one, not as a snapshot.
  struct Stats {
    uint64_t reads = 0;           // Read calls (the index, clip data, format records; clips a
                                  // source holds in memory are viewed, not read)
    uint64_t bytes_read = 0;      // what they returned
    uint64_t decodes = 0;         // whole clips, feature channels and restart blocks decoded
                                  // into the cache, and runs of blocks of long candidates a
                                  // search decodes in parts (a FeatureStore's or DecodedStore's
                                  // one pass over every clip shows in the reads, not here)
    uint64_t values_decoded = 0;  // the floats those decodes wrote
    uint64_t cache_hits = 0;      // decoded values served from the cache instead
    uint64_t evictions = 0;       // entries the budget or TrimCache pushed out
    uint64_t cache_bytes = 0;     // in use now (decoded values and checked clip data)
    uint64_t cache_entries = 0;
    uint64_t cache_budget = 0;   // Options::cache_bytes
    uint64_t scratch_bytes = 0;  // decoder scratch pooled for the next decodes (not in use)
  };
  Stats stats() const;

 private:
  Database() = default;
  Status ReadAt(uint64_t offset, uint64_t size, std::vector<uint8_t>* out) const;
  Status Parse();
  // Cache keys: clip in the low 32 bits, restart block + 1 above (0: the whole clip), the top
  // bit for the feature channels only, the next one for the clip's checked compressed data.
  static constexpr uint64_t kFeatureChannelsKey = uint64_t{1} << 63;
  static constexpr uint64_t kCheckedBlobKey = uint64_t{1} << 62;
  // A clip's compressed data once its hashes and header have been checked: what streaming
  // decodes its restart blocks from, so that each block costs a block, not a read and two
  // hashes of the whole clip.
  struct CheckedBlob {
    CheckedBlob() = default;
    CheckedBlob(const CheckedBlob&) = delete;  // `bytes` may point into `storage`
    CheckedBlob& operator=(const CheckedBlob&) = delete;
    std::vector<uint8_t> storage;    // the bytes read, unless the source holds them in memory
    std::span<const uint8_t> bytes;  // into storage, or into the source's memory (View)
    CodecInfo info;
  };
  // The clip's compressed data checked against the clip table's hash: viewed in the source's
  // memory where it has them, else read into `storage`.
  Status ClipBytes(uint32_t clip, std::vector<uint8_t>* storage,
                   std::span<const uint8_t>* bytes) const;
  Status CheckBlob(uint32_t clip, CheckedBlob* out) const;  // read and checked, not cached
  Status ReadCheckedBlob(uint32_t clip, std::shared_ptr<const CheckedBlob>* out) const;
  Status DecodeWhole(uint32_t clip, bool lead_only,
                     std::shared_ptr<const std::vector<float>>* values) const;
  // Decodes frames [first, first + count) of a checked blob into `out`, with pooled scratch.
  Status DecodeFrames(uint32_t clip, const CheckedBlob& blob, uint32_t first, uint32_t count,
                      bool lead_only, std::span<float> out) const;
  // The same into a new buffer, cached under `key`.
  Status DecodeAndCache(uint32_t clip, uint64_t key, const CheckedBlob& blob, uint32_t first,
                        uint32_t count, bool lead_only,
                        std::shared_ptr<const std::vector<float>>* values) const;
  // Decoder scratch, pooled: a scratch keeps the channel table it parsed last (DecodeFramesJob),
  // so the blocks of a clip being streamed skip the table and, once warm, allocate no scratch.
  std::vector<uint8_t> TakeScratch(size_t bytes) const;
  void ReturnScratch(std::vector<uint8_t> scratch) const;
  // The cache holds decoded values (std::vector<float>) and checked blobs, by key.
  template <typename T>
  bool CacheLookup(uint64_t key, std::shared_ptr<const T>* out) const;
  template <typename T>
  void CacheInsert(uint64_t key, std::shared_ptr<const T> data, size_t bytes,
                   std::shared_ptr<const T>* out) const;
  void EvictTo(size_t bytes) const;  // with cache_mutex_ held
  Status CheckDecoded(uint32_t clip, const CodecInfo& info) const;

  std::unique_ptr<DatabaseSource> source_;
  std::string path_;
  uint64_t file_size_ = 0;
  uint16_t format_version_ = 0;
  Options options_;
  DatabaseParameters parameters_;
  std::vector<DatabaseSection> sections_;
  std::vector<Skeleton> skeletons_;
  std::vector<FeatureJoints> feature_joints_;
  std::vector<DatabaseClip> clips_;
  std::vector<MotionIndex> clip_indexes_;
  std::vector<DatabaseGroup> groups_;
  std::vector<std::string> templates_;
  uint32_t bound_segment_ = 0;
  double bound_period_ = 0;
  double reference_frame_time_ = 1.0 / 30;
  std::vector<uint8_t> bounds_;                          // the FBND section
  std::vector<std::pair<uint32_t, uint32_t>> bound_at_;  // per clip: offset in bounds_, samples

  mutable std::mutex cache_mutex_;
  mutable std::list<uint64_t> lru_;  // most recent first
  struct CacheEntry {
    std::shared_ptr<const void> data;  // of the type its key says
    size_t bytes = 0;
    std::list<uint64_t>::iterator position;
  };
  mutable std::unordered_map<uint64_t, CacheEntry> cache_;
  mutable size_t cache_used_ = 0;
  // Counters of stats() (relaxed: each is exact, none orders anything).
  mutable std::atomic<uint64_t> reads_{0}, bytes_read_{0}, decodes_{0}, values_decoded_{0},
      cache_hits_{0}, evictions_{0};
  mutable std::mutex scratch_mutex_;
  mutable std::vector<std::vector<uint8_t>> scratch_pool_;  // most recently returned last
};

}  // namespace mocapdb::runtime
