#include "mocapdb/runtime/database.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "mocapdb/runtime/database_format.h"
#include "mocapdb/runtime/feature_bounds.h"
#include "mocapdb/runtime/search.h"  // SampleFrame: the samples the bounds cover

namespace mocapdb::runtime {

using namespace dbformat;  // NOLINT: this file implements that format

Database::~Database() = default;

Status Database::Open(const std::string& path, const Options& options,
                      std::unique_ptr<Database>* out) {
  std::unique_ptr<DatabaseSource> source;
  if (Status s = OpenFileSource(path, &source); !s.ok()) return s;
  return Open(std::move(source), options, out);
}

Status Database::Open(std::unique_ptr<DatabaseSource> source, const Options& options,
                      std::unique_ptr<Database>* out) {
  if (source == nullptr) return Status::Error("database: no source");
  std::unique_ptr<Database> db(new Database());
  db->options_ = options;
  db->path_ = source->name();
  db->file_size_ = source->size();
  db->source_ = std::move(source);
  if (Status s = db->Parse(); !s.ok()) return s;
  *out = std::move(db);
  return Status::Ok();
}

Status Database::ReadAt(uint64_t offset, uint64_t size, std::vector<uint8_t>* out) const {
  if (offset > file_size_ || size > file_size_ - offset) {
    return Status::Error(path_ + ": read past the end of the file (damaged database)");
  }
  // In pieces, the buffer growing as bytes arrive (resize grows it geometrically): sizes are only
  // checked against what the source says it holds, so a source that overstates it, with a header
  // that agrees, costs what it actually delivers before its read fails, not the size a damaged
  // table names.
  constexpr uint64_t kPiece = uint64_t{16} << 20;
  out->clear();
  for (uint64_t done = 0; done < size;) {
    const uint64_t n = std::min(kPiece, size - done);
    out->resize(done + n);
    reads_.fetch_add(1, std::memory_order_relaxed);
    if (Status s = source_->Read(offset + done, n, out->data() + done); !s.ok()) return s;
    bytes_read_.fetch_add(n, std::memory_order_relaxed);
    done += n;
  }
  return Status::Ok();
}

const DatabaseSection* Database::FindSection(uint32_t tag) const {
  for (const DatabaseSection& s : sections_) {
    if (s.tag == tag) return &s;
  }
  return nullptr;
}

Status Database::Parse() {
  const auto bad = [&](const std::string& what) { return Status::Error(path_ + ": " + what); };

  std::vector<uint8_t> bytes;
  if (file_size_ < kHeaderBytes) return bad("too short to be a mocapdb database");
  if (Status s = ReadAt(0, kHeaderBytes, &bytes); !s.ok()) return s;
  ByteReader header(bytes);
  if (header.Get<uint32_t>() != kMagic) return bad("not a mocapdb database (wrong magic)");
  const uint16_t version = header.Get<uint16_t>();
  if (version < kOldestReadableVersion || version > kVersion) {
    return bad("database format version " + std::to_string(version) + ", this build reads " +
               std::to_string(kOldestReadableVersion) + " to " + std::to_string(kVersion));
  }
  format_version_ = version;
  const uint16_t flags = header.Get<uint16_t>();
  const uint32_t count = header.Get<uint32_t>();
  const uint32_t reserved = header.Get<uint32_t>();
  const uint64_t stated_size = header.Get<uint64_t>();
  const uint64_t table_hash = header.Get<uint64_t>();
  if (flags != 0 || reserved != 0)
    return bad("unknown feature flags (written by a newer version?)");
  if (stated_size != file_size_) {
    return bad("file is " + std::to_string(file_size_) + " bytes, its header says " +
               std::to_string(stated_size) + " (truncated or damaged)");
  }
  if (count == 0 || count > kMaxSections) return bad("bad section count");
  // The hash covers the header before it and the section table.
  std::vector<uint8_t> covered(bytes.begin(), bytes.begin() + kHeaderBytes - 8);
  if (Status s = ReadAt(kHeaderBytes, uint64_t{count} * kSectionEntryBytes, &bytes); !s.ok())
    return s;
  covered.insert(covered.end(), bytes.begin(), bytes.end());
  if (Hash64(covered) != table_hash) return bad("header checksum mismatch (damaged)");
  ByteReader table(bytes);
  for (uint32_t i = 0; i < count; ++i) {
    DatabaseSection s;
    s.tag = table.Get<uint32_t>();
    table.Get<uint32_t>();
    s.offset = table.Get<uint64_t>();
    s.size = table.Get<uint64_t>();
    s.hash = table.Get<uint64_t>();
    if (s.offset > file_size_ || s.size > file_size_ - s.offset) return bad("section past the end");
    sections_.push_back(s);
  }
  // The small sections are read whole and checked now; DATA and FREC on demand.
  const auto load = [&](uint32_t tag, std::vector<uint8_t>* out) -> Status {
    const DatabaseSection* s = FindSection(tag);
    if (s == nullptr) return bad("missing section");
    if (Status st = ReadAt(s->offset, s->size, out); !st.ok()) return st;
    if (Hash64(*out) != s->hash) return bad("section checksum mismatch (damaged)");
    return Status::Ok();
  };
  for (uint32_t tag : {kData, kFormatRecords}) {
    if (FindSection(tag) == nullptr) return bad("missing section");
  }
  if (Status s = load(kParameters, &bytes); !s.ok()) return s;
  ByteReader params(bytes);
  if (!ReadParameters(params, &parameters_) || !params.done()) return bad("bad parameters section");

  if (Status s = load(kSkeletons, &bytes); !s.ok()) return s;
  ByteReader sk(bytes);
  const uint32_t skeletons = sk.Get<uint32_t>();
  for (uint32_t i = 0; i < skeletons && sk.ok(); ++i) {
    skeletons_.emplace_back();
    feature_joints_.emplace_back();
    if (!ReadSkeleton(sk, &skeletons_.back()) ||
        !ReadFeatureJoints(sk, skeletons_.back().joint_count(), version, &feature_joints_.back())) {
      return bad("bad skeleton " + std::to_string(i));
    }
  }
  if (!sk.done()) return bad("bad skeletons section");

  if (Status s = load(kTemplates, &bytes); !s.ok()) return s;
  ByteReader templates(bytes);
  const uint32_t template_count = templates.Get<uint32_t>();
  for (uint32_t i = 0; i < template_count && templates.ok(); ++i) {
    templates_.push_back(templates.GetString());
  }
  if (!templates.done()) return bad("bad header template section");

  if (Status s = load(kClips, &bytes); !s.ok()) return s;
  ByteReader clip_reader(bytes);
  const uint32_t clip_count = clip_reader.Get<uint32_t>();
  const DatabaseSection* data = FindSection(kData);
  const DatabaseSection* records = FindSection(kFormatRecords);
  for (uint32_t i = 0; i < clip_count && clip_reader.ok(); ++i) {
    DatabaseClip c;
    if (!ReadClip(clip_reader, &c) || c.skeleton >= skeletons_.size() ||
        c.data_offset > data->size || c.data_size > data->size - c.data_offset ||
        c.record_offset > records->size || c.record_size > records->size - c.record_offset ||
        (c.format_template != UINT32_MAX && c.format_template >= templates_.size())) {
      return bad("bad clip table entry " + std::to_string(i));
    }
    // Sampling, streaming and matched ranges divide by it.
    if (!(c.frame_time > 0 && std::isfinite(c.frame_time))) {
      return bad("clip table entry " + std::to_string(i) + ": frame time " +
                 std::to_string(c.frame_time) + " is not a positive number");
    }
    clips_.push_back(std::move(c));
  }
  if (!clip_reader.done()) return bad("bad clip table");

  if (Status s = load(kLowIndex, &bytes); !s.ok()) return s;
  ByteReader low(bytes);
  clip_indexes_.resize(clip_count);
  for (uint32_t i = 0; i < clip_count; ++i) {
    MotionIndex& m = clip_indexes_[i];
    if (!ReadIndex(low, &m) || (!indexed(i) && m.length() != 0)) {
      return bad("bad low-level index");
    }
  }
  if (!low.done()) return bad("bad low-level index");

  if (Status s = load(kHighIndex, &bytes); !s.ok()) return s;
  ByteReader high(bytes);
  const uint32_t group_count = high.Get<uint32_t>();
  for (uint32_t g = 0; g < group_count && high.ok(); ++g) {
    groups_.emplace_back();
    if (!ReadGroup(high, clip_count, &groups_.back())) return bad("bad high-level index");
  }
  if (!high.done()) return bad("bad high-level index");
  // Only indexed clips are in groups; the others in none.
  for (uint32_t i = 0; i < clip_count; ++i) {
    const DatabaseClip& c = clips_[i];
    if (indexed(i) ? c.group >= groups_.size() : c.group != kNoGroup)
      return bad("clip '" + c.name + "' in a group that does not exist");
  }
  for (const DatabaseGroup& g : groups_) {
    for (const uint32_t m : g.members) {
      if (!indexed(m)) return bad("unindexed clip '" + clips_[m].name + "' in a group");
    }
  }
  // Every indexed clip can be sampled at the searches' reference rate, as the baker checks: a
  // damaged frame time could otherwise ask for millions of samples of a few frames.
  std::vector<double> frame_times;
  for (uint32_t i = 0; i < clip_count; ++i) {
    if (indexed(i)) frame_times.push_back(clips_[i].frame_time);
  }
  reference_frame_time_ = ReferenceFrameTime(frame_times);
  for (uint32_t i = 0; i < clip_count; ++i) {
    if (!indexed(i)) continue;
    if (Status s =
            CheckSampling(clips_[i].frame_count, clips_[i].frame_time, reference_frame_time_);
        !s.ok()) {
      return bad("clip '" + clips_[i].name + "': " + s.message());
    }
  }

  // Optional: a database without feature bounds is searched by decoding every candidate.
  if (FindSection(kFeatureBounds) != nullptr) {
    if (Status s = load(kFeatureBounds, &bounds_); !s.ok()) return s;
    ByteReader bounds(bounds_);
    bound_segment_ = bounds.Get<uint32_t>();
    bound_period_ = bounds.Get<double>();
    // At most 64 samples a box: a box of 30 bytes then stands for few samples, so the checks
    // below are bounded by the section's size.
    if (bounds.Get<uint32_t>() != clip_count || bound_segment_ == 0 ||
        bound_segment_ > kMaxBoundSegment || !(bound_period_ > 0)) {
      return bad("bad feature bounds section");
    }
    bound_at_.resize(clip_count);
    for (uint32_t i = 0; i < clip_count; ++i) {
      const uint32_t samples = bounds.Get<uint32_t>();
      bound_at_[i] = {uint32_t(bounds_.size() - bounds.remaining()), samples};
      if (!bounds.Skip(FeatureBoxesBytes(samples, bound_segment_))) {
        return bad("bad feature bounds of clip " + std::to_string(i));
      }
      // As many samples as the search compares (the frames nearest every period): bounded by
      // the section's size, since every sample took bytes.
      uint32_t k = 0;
      while (k <= samples &&
             SampleFrame(k, bound_period_, clips_[i].frame_time) < clips_[i].frame_count) {
        ++k;
      }
      // None at all: an unindexed clip, or one the baker could not sample (searches decode it).
      if (samples != 0 && (k != samples || !indexed(i)))
        return bad("feature bounds of clip " + std::to_string(i) + " off its frames");
    }
    if (!bounds.done()) return bad("bad feature bounds section");
  }
  return Status::Ok();
}

bool Database::FeatureBoundsOf(uint32_t clip, std::span<const uint8_t>* bytes,
                               uint32_t* samples) const {
  if (clip >= bound_at_.size()) return false;
  const auto [offset, n] = bound_at_[clip];
  *bytes = std::span<const uint8_t>(bounds_).subspan(offset, FeatureBoxesBytes(n, bound_segment_));
  *samples = n;
  return true;
}

int Database::FindClip(const std::string& name) const {
  for (size_t i = 0; i < clips_.size(); ++i) {
    if (clips_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

uint32_t Database::ClipsWithLabel(std::string_view key, std::string_view value,
                                  std::vector<uint8_t>* mask) const {
  mask->assign(clips_.size(), 0);
  uint32_t count = 0;
  for (size_t c = 0; c < clips_.size(); ++c) {
    const std::string* v = FindLabel(clips_[c].labels, key);
    (*mask)[c] = v != nullptr && *v == value;
    count += (*mask)[c];
  }
  return count;
}

Status Database::ClipBytes(uint32_t clip, std::vector<uint8_t>* storage,
                           std::span<const uint8_t>* bytes) const {
  if (clip >= clips_.size()) return Status::Error("database: no clip " + std::to_string(clip));
  const DatabaseClip& c = clips_[clip];
  const uint64_t offset = FindSection(kData)->offset + c.data_offset;
  *bytes = source_->View(offset, c.data_size);
  if (bytes->size() != c.data_size) {
    if (Status s = ReadAt(offset, c.data_size, storage); !s.ok()) return s;
    *bytes = *storage;
  }
  if (Hash64(*bytes) != c.data_hash) {
    return Status::Error(path_ + ": clip '" + c.name + "': data checksum mismatch (damaged)");
  }
  return Status::Ok();
}

Status Database::ReadClipBlob(uint32_t clip, std::vector<uint8_t>* blob) const {
  std::span<const uint8_t> bytes;
  if (Status s = ClipBytes(clip, blob, &bytes); !s.ok()) return s;
  if (bytes.data() != blob->data()) blob->assign(bytes.begin(), bytes.end());
  return Status::Ok();
}

template <typename T>
bool Database::CacheLookup(uint64_t key, std::shared_ptr<const T>* out) const {
  std::lock_guard<std::mutex> lock(cache_mutex_);
  const auto it = cache_.find(key);
  if (it == cache_.end()) return false;
  lru_.splice(lru_.begin(), lru_, it->second.position);
  *out = std::static_pointer_cast<const T>(it->second.data);
  return true;
}

template <typename T>
void Database::CacheInsert(uint64_t key, std::shared_ptr<const T> data, size_t bytes,
                           std::shared_ptr<const T>* out) const {
  std::lock_guard<std::mutex> lock(cache_mutex_);
  if (auto it = cache_.find(key); it != cache_.end()) {  // another thread was faster
    *out = std::static_pointer_cast<const T>(it->second.data);
    return;
  }
  *out = data;
  if (bytes > options_.cache_bytes) return;  // too large to keep: the caller owns it
  EvictTo(options_.cache_bytes - bytes);
  lru_.push_front(key);
  cache_[key] = {std::move(data), bytes, lru_.begin()};
  cache_used_ += bytes;
}

Status Database::CheckBlob(uint32_t clip, CheckedBlob* out) const {
  if (Status s = ClipBytes(clip, &out->storage, &out->bytes); !s.ok()) return s;
  if (Status s = ReadCodecInfo(out->bytes, &out->info); !s.ok()) {
    return s.Prefixed(path_ + ": clip '" + clips_[clip].name + "'");
  }
  return CheckDecoded(clip, out->info);
}

void Database::EvictTo(size_t bytes) const {
  // To 0: every entry, an empty one (a clip without channels) too.
  while (!lru_.empty() && (cache_used_ > bytes || bytes == 0)) {
    const uint64_t victim = lru_.back();
    lru_.pop_back();
    cache_used_ -= cache_.at(victim).bytes;
    cache_.erase(victim);  // clips still held by callers stay alive through their shared_ptr
    evictions_.fetch_add(1, std::memory_order_relaxed);
  }
}

Status Database::ReadCheckedBlob(uint32_t clip, std::shared_ptr<const CheckedBlob>* out) const {
  if (CacheLookup(kCheckedBlobKey | clip, out)) return Status::Ok();
  auto blob = std::make_shared<CheckedBlob>();
  if (Status s = CheckBlob(clip, blob.get()); !s.ok()) return s;
  const size_t bytes = sizeof(CheckedBlob) + blob->storage.size();  // a view costs its header
  CacheInsert<CheckedBlob>(kCheckedBlobKey | clip, std::move(blob), bytes, out);
  return Status::Ok();
}

std::vector<uint8_t> Database::TakeScratch(size_t bytes) const {
  {
    std::lock_guard<std::mutex> lock(scratch_mutex_);
    for (size_t i = scratch_pool_.size(); i-- > 0;) {  // the most recent first: its table is
      if (scratch_pool_[i].size() >= bytes) {          // likely the clip being streamed
        std::vector<uint8_t> scratch = std::move(scratch_pool_[i]);
        scratch_pool_.erase(scratch_pool_.begin() + static_cast<std::ptrdiff_t>(i));
        return scratch;
      }
    }
  }
  return std::vector<uint8_t>(bytes);  // never resized: a fresh scratch has no table
}

void Database::ReturnScratch(std::vector<uint8_t> scratch) const {
  // As many as decodes ran at once, a few more of other sizes; past that the oldest goes.
  constexpr size_t kMaxPooled = 16;
  std::lock_guard<std::mutex> lock(scratch_mutex_);
  if (scratch_pool_.size() >= kMaxPooled) scratch_pool_.erase(scratch_pool_.begin());
  scratch_pool_.push_back(std::move(scratch));
}

Status Database::CheckDecoded(uint32_t clip, const CodecInfo& info) const {
  if (info.frame_count != clips_[clip].frame_count ||
      info.channel_count != uint32_t(skeletons_[clips_[clip].skeleton].channel_count())) {
    return Status::Error(path_ + ": clip '" + clips_[clip].name +
                         "': data does not fit its skeleton");
  }
  return Status::Ok();
}

Status Database::DecodedClip(uint32_t clip,
                             std::shared_ptr<const std::vector<float>>* values) const {
  return DecodeWhole(clip, false, values);
}

Status Database::DecodedFeatureChannels(uint32_t clip,
                                        std::shared_ptr<const std::vector<float>>* values) const {
  return DecodeWhole(clip, true, values);
}

Status Database::DecodeWhole(uint32_t clip, bool lead_only,
                             std::shared_ptr<const std::vector<float>>* values) const {
  if (clip >= clips_.size()) return Status::Error("database: no clip " + std::to_string(clip));
  const uint64_t whole = clip;  // block field 0: the whole clip
  const uint64_t key = lead_only ? whole | kFeatureChannelsKey : whole;
  if (CacheLookup(whole, values) || (lead_only && CacheLookup(key, values))) {
    cache_hits_.fetch_add(1, std::memory_order_relaxed);
    return Status::Ok();
  }
  // A clip being streamed has its checked data cached already; else it is read and checked
  // here, and not kept (the decoded values are).
  std::shared_ptr<const CheckedBlob> cached;
  CheckedBlob read;
  const CheckedBlob* blob = &read;
  if (CacheLookup(kCheckedBlobKey | clip, &cached)) {
    blob = cached.get();
  } else if (Status s = CheckBlob(clip, &read); !s.ok()) {
    return s;
  }
  return DecodeAndCache(clip, key, *blob, 0, blob->info.frame_count, lead_only, values);
}

Status Database::DecodeFeatureFrames(uint32_t clip, uint32_t first, uint32_t count,
                                     std::span<float> out) const {
  if (clip >= clips_.size()) return Status::Error("database: no clip " + std::to_string(clip));
  const DatabaseClip& c = clips_[clip];
  const size_t channels = size_t(skeletons_[c.skeleton].channel_count());
  if (first > c.frame_count || count > c.frame_count - first ||
      out.size() != size_t{count} * channels) {
    return Status::Error("database: clip '" + c.name + "' has no frames [" + std::to_string(first) +
                         ", " + std::to_string(uint64_t{first} + count) + ") of that size");
  }
  std::shared_ptr<const std::vector<float>> whole;
  if (CacheLookup(clip, &whole) || CacheLookup(clip | kFeatureChannelsKey, &whole)) {
    cache_hits_.fetch_add(1, std::memory_order_relaxed);
    std::copy_n(whole->begin() + long(size_t{first} * channels), out.size(), out.begin());
    return Status::Ok();
  }
  // The checked data stays cached, as for a clip being streamed: the next part of this clip
  // costs its blocks, not another read and hash of the clip.
  std::shared_ptr<const CheckedBlob> blob;
  if (Status s = ReadCheckedBlob(clip, &blob); !s.ok()) return s;
  if (Status s = DecodeFrames(clip, *blob, first, count, /*lead_only=*/true, out); !s.ok()) {
    return s;
  }
  decodes_.fetch_add(1, std::memory_order_relaxed);
  values_decoded_.fetch_add(out.size(), std::memory_order_relaxed);
  return Status::Ok();
}

Status Database::DecodeUncached(uint32_t clip, std::vector<float>* values, bool lead_only,
                                std::vector<ValueDecimal>* decimals) const {
  CheckedBlob blob;
  if (Status s = CheckBlob(clip, &blob); !s.ok()) return s;
  if (decimals == nullptr) {
    values->assign(size_t{blob.info.frame_count} * blob.info.channel_count, 0.0f);
    return DecodeFrames(clip, blob, 0, blob.info.frame_count, lead_only, *values);
  }
  if (Status s = DecodeClipDecimals(blob.bytes, values, decimals); !s.ok()) {
    return s.Prefixed(path_ + ": clip '" + clips_[clip].name + "'");
  }
  return Status::Ok();
}

Status Database::DecodeFrames(uint32_t clip, const CheckedBlob& blob, uint32_t first,
                              uint32_t count, bool lead_only, std::span<float> out) const {
  std::vector<uint8_t> scratch = TakeScratch(blob.info.scratch_bytes);
  const Status decode = DecodeFramesJob{blob.bytes, first, count, out, scratch, lead_only}.Run();
  ReturnScratch(std::move(scratch));
  return decode.ok() ? decode : decode.Prefixed(path_ + ": clip '" + clips_[clip].name + "'");
}

Status Database::DecodeAndCache(uint32_t clip, uint64_t key, const CheckedBlob& blob,
                                uint32_t first, uint32_t count, bool lead_only,
                                std::shared_ptr<const std::vector<float>>* values) const {
  // Zeros where lead_only leaves channels out.
  auto decoded = std::make_shared<std::vector<float>>(size_t{count} * blob.info.channel_count);
  if (Status s = DecodeFrames(clip, blob, first, count, lead_only, *decoded); !s.ok()) return s;
  decodes_.fetch_add(1, std::memory_order_relaxed);
  values_decoded_.fetch_add(decoded->size(), std::memory_order_relaxed);
  const size_t bytes = decoded->size() * sizeof(float);
  CacheInsert<std::vector<float>>(key, std::move(decoded), bytes, values);
  return Status::Ok();
}

Status Database::DecodedBlock(uint32_t clip, uint32_t frame,
                              std::shared_ptr<const std::vector<float>>* values,
                              uint32_t* first_frame) const {
  if (clip >= clips_.size()) return Status::Error("database: no clip " + std::to_string(clip));
  if (frame >= clips_[clip].frame_count) {
    return Status::Error("database: clip '" + clips_[clip].name + "' has no frame " +
                         std::to_string(frame));
  }
  // Restart blocks have the same length in every clip of a database.
  const uint32_t block_frames = parameters_.codec.block_frames();  // checked at open
  const uint32_t block = frame / block_frames;
  *first_frame = block * block_frames;
  const uint64_t key = (uint64_t{block} + 1) << 32 | clip;
  if (CacheLookup(key, values)) {
    cache_hits_.fetch_add(1, std::memory_order_relaxed);
    return Status::Ok();
  }
  std::shared_ptr<const CheckedBlob> blob;
  if (Status s = ReadCheckedBlob(clip, &blob); !s.ok()) return s;
  const CodecInfo& info = blob->info;
  if (info.block_frames != block_frames) {
    return Status::Error(path_ + ": clip '" + clips_[clip].name +
                         "': restart interval differs from the database's");
  }
  const uint32_t count = std::min(block_frames, info.frame_count - *first_frame);
  return DecodeAndCache(clip, key, *blob, *first_frame, count, false, values);
}

Status Database::ReadFormatRecord(uint32_t clip, std::string* header_template,
                                  std::vector<uint8_t>* record) const {
  if (clip >= clips_.size()) return Status::Error("database: no clip " + std::to_string(clip));
  const DatabaseClip& c = clips_[clip];
  if (c.format_template == UINT32_MAX) {
    return Status::Error("database: clip '" + c.name + "' has no BVH format record");
  }
  if (Status s = ReadClipRecord(clip, record); !s.ok()) return s;
  *header_template = templates_[c.format_template];
  return Status::Ok();
}

Status Database::ReadClipRecord(uint32_t clip, std::vector<uint8_t>* record) const {
  if (clip >= clips_.size()) return Status::Error("database: no clip " + std::to_string(clip));
  const DatabaseClip& c = clips_[clip];
  record->clear();
  if (c.record_size == 0) return Status::Ok();
  if (Status s =
          ReadAt(FindSection(kFormatRecords)->offset + c.record_offset, c.record_size, record);
      !s.ok()) {
    return s;
  }
  if (Hash64(*record) != c.record_hash) {
    return Status::Error(path_ + ": clip '" + c.name + "': format record checksum mismatch");
  }
  return Status::Ok();
}

Status Database::VerifySections() const {
  std::vector<uint8_t> bytes;
  // Sections in order, no overlap, and only zero padding between them: every byte of the file is
  // under a checksum or checked to be zero.
  uint64_t end = kHeaderBytes + uint64_t{sections_.size()} * kSectionEntryBytes;
  for (const DatabaseSection& s : sections_) {
    if (s.offset < end || s.offset - end >= 8) return Status::Error(path_ + ": bad section layout");
    if (Status st = ReadAt(end, s.offset - end, &bytes); !st.ok()) return st;
    for (uint8_t b : bytes) {
      if (b != 0) return Status::Error(path_ + ": non-zero padding (damaged)");
    }
    end = s.offset + s.size;
  }
  if (end != file_size_) return Status::Error(path_ + ": bytes after the last section (damaged)");
  for (const DatabaseSection& s : sections_) {
    if (Status st = ReadAt(s.offset, s.size, &bytes); !st.ok()) return st;
    if (Hash64(bytes) != s.hash) {
      const char tag[5] = {char(s.tag), char(s.tag >> 8), char(s.tag >> 16), char(s.tag >> 24), 0};
      return Status::Error(path_ + ": section " + tag + " checksum mismatch (damaged)");
    }
  }
  return Status::Ok();
}

size_t Database::cache_bytes_in_use() const {
  std::lock_guard<std::mutex> lock(cache_mutex_);
  return cache_used_;
}

void Database::TrimCache(size_t bytes) const {
  {
    std::lock_guard<std::mutex> lock(cache_mutex_);
    EvictTo(bytes);
  }
  if (bytes == 0) {
    std::lock_guard<std::mutex> lock(scratch_mutex_);
    scratch_pool_.clear();
    scratch_pool_.shrink_to_fit();
  }
}

Database::Stats Database::stats() const {
  Stats s;
  s.reads = reads_.load(std::memory_order_relaxed);
  s.bytes_read = bytes_read_.load(std::memory_order_relaxed);
  s.decodes = decodes_.load(std::memory_order_relaxed);
  s.values_decoded = values_decoded_.load(std::memory_order_relaxed);
  s.cache_hits = cache_hits_.load(std::memory_order_relaxed);
  s.evictions = evictions_.load(std::memory_order_relaxed);
  s.cache_budget = options_.cache_bytes;
  {
    std::lock_guard<std::mutex> lock(cache_mutex_);
    s.cache_bytes = cache_used_;
    s.cache_entries = cache_.size();
  }
  std::lock_guard<std::mutex> lock(scratch_mutex_);
  for (const std::vector<uint8_t>& scratch : scratch_pool_) s.scratch_bytes += scratch.capacity();
  return s;
}

}  // namespace mocapdb::runtime
