// The database file's layout constants and little-endian byte I/O, shared by the runtime reader
// and the baker's writer (docs/database.md has the field tables).
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mocapdb/runtime/motion_index.h"
#include "mocapdb/runtime/skeleton.h"

// Databases and compressed clips are read and written by copying native values: little-endian
// hosts only (every current engine target); a big-endian port needs byte swaps in this file's
// reader and writer and in the codec's (runtime/src/codec/blob_format.h, entropy_coder.h).
static_assert(std::endian::native == std::endian::little,
              "mocapdb's file formats are read and written on little-endian hosts only");

namespace mocapdb::runtime::dbformat {

constexpr uint32_t kMagic = 0x4244434Du;  // "MCDB"
// 2: feature joints in SKEL; 3: their up axis; 4: their leg length (the features' unit); 5: a
// skeleton may have none (all -1, leg length 0), its clips stored without an index.
constexpr uint16_t kVersion = 5;
// Older versions are read with what their features assumed: up +Y (2), the skeleton's own units.
constexpr uint16_t kOldestReadableVersion = 2;
constexpr size_t kHeaderBytes = 32;
constexpr size_t kSectionEntryBytes = 32;
constexpr uint32_t kMaxSections = 64;
constexpr uint32_t kMaxSkeletonJoints = 1u << 16;  // joints of one skeleton in SKEL
constexpr uint32_t kMaxStringBytes = 1u << 24;     // names, labels, BVH header templates

constexpr uint32_t Tag(const char (&s)[5]) {
  return uint32_t(uint8_t(s[0])) | uint32_t(uint8_t(s[1])) << 8 | uint32_t(uint8_t(s[2])) << 16 |
         uint32_t(uint8_t(s[3])) << 24;
}
constexpr uint32_t kParameters = Tag("PARM");
constexpr uint32_t kSkeletons = Tag("SKEL");
constexpr uint32_t kClips = Tag("CLIP");
constexpr uint32_t kHighIndex = Tag("HIDX");
constexpr uint32_t kLowIndex = Tag("LIDX");
constexpr uint32_t kTemplates = Tag("FTPL");      // BVH header templates, one per hierarchy
constexpr uint32_t kFormatRecords = Tag("FREC");  // per-clip BVH format records
constexpr uint32_t kData = Tag("DATA");
constexpr uint32_t kFeatureBounds = Tag("FBND");  // per-clip feature boxes (optional)

uint64_t Hash64(std::span<const uint8_t> bytes);
// The same hash of bytes given in pieces (a section written from many buffers, never joined).
class Hash64Stream {
 public:
  Hash64Stream();
  ~Hash64Stream();
  Hash64Stream(const Hash64Stream&) = delete;
  Hash64Stream& operator=(const Hash64Stream&) = delete;
  void Update(std::span<const uint8_t> bytes);
  uint64_t Digest() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

class ByteWriter {
 public:
  template <typename T>
  void Put(T v) {
    uint8_t b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));  // the format is little-endian, as are the supported hosts
    bytes_.insert(bytes_.end(), b, b + sizeof(T));
  }
  void PutString(std::string_view s) {
    Put<uint32_t>(static_cast<uint32_t>(s.size()));
    bytes_.insert(bytes_.end(), s.begin(), s.end());
  }
  void PutBytes(std::span<const uint8_t> b) { bytes_.insert(bytes_.end(), b.begin(), b.end()); }
  // LEB128: 7 bits a byte, low first.
  void PutVarint(uint64_t v) {
    while (v >= 0x80) {
      bytes_.push_back(static_cast<uint8_t>(v | 0x80));
      v >>= 7;
    }
    bytes_.push_back(static_cast<uint8_t>(v));
  }
  // A string with a varint length.
  void PutVarString(std::string_view s) {
    PutVarint(s.size());
    bytes_.insert(bytes_.end(), s.begin(), s.end());
  }
  void PutFloats(std::span<const float> f) {
    PutBytes({reinterpret_cast<const uint8_t*>(f.data()), f.size_bytes()});
  }
  std::vector<uint8_t>& bytes() { return bytes_; }
  const std::vector<uint8_t>& bytes() const { return bytes_; }

 private:
  std::vector<uint8_t> bytes_;
};

// Reads with bounds checks; after any failed read ok() is false and every later read yields 0.
class ByteReader {
 public:
  explicit ByteReader(std::span<const uint8_t> bytes) : p_(bytes.data()), end_(p_ + bytes.size()) {}
  template <typename T>
  T Get() {
    T v{};
    if (!Need(sizeof(T))) return v;
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  std::string GetString() {
    const uint32_t n = Get<uint32_t>();
    if (n > kMaxStringBytes || !Need(n)) return {};
    std::string s(reinterpret_cast<const char*>(p_), n);
    p_ += n;
    return s;
  }
  uint64_t GetVarint() {
    uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (!Need(1)) return 0;
      const uint8_t b = *p_++;
      v |= static_cast<uint64_t>(b & 0x7F) << shift;
      if (!(b & 0x80)) return v;
    }
    ok_ = false;  // more than 10 bytes: not a varint
    return 0;
  }
  std::string GetVarString() {
    const uint64_t n = GetVarint();
    if (n > kMaxStringBytes * uint64_t{4096} || !Need(static_cast<size_t>(n))) return {};
    std::string s(reinterpret_cast<const char*>(p_), static_cast<size_t>(n));
    p_ += n;
    return s;
  }
  bool GetFloats(size_t count, std::vector<float>* out) {
    if (count > size_t(end_ - p_) / sizeof(float)) return ok_ = false;
    out->resize(count);
    if (count > 0) std::memcpy(out->data(), p_, count * sizeof(float));  // data() may be null
    p_ += count * sizeof(float);
    return true;
  }
  // The next n bytes where they lie (empty after a failed read).
  std::span<const uint8_t> GetSpan(size_t n) {
    if (!Need(n)) return {};
    p_ += n;
    return {p_ - n, n};
  }
  bool ok() const { return ok_; }
  bool done() const { return ok_ && p_ == end_; }
  size_t remaining() const { return size_t(end_ - p_); }
  bool Skip(size_t n) {
    if (!Need(n)) return false;
    p_ += n;
    return true;
  }

 private:
  bool Need(size_t n) {
    if (!ok_ || size_t(end_ - p_) < n) return ok_ = false;
    return true;
  }
  const uint8_t* p_;
  const uint8_t* end_;
  bool ok_ = true;
};

}  // namespace mocapdb::runtime::dbformat

namespace mocapdb::runtime {
struct DatabaseClip;
struct DatabaseGroup;
struct DatabaseParameters;
struct MotionIndex;
}  // namespace mocapdb::runtime

namespace mocapdb::runtime::dbformat {

// One serialization per record type, used by the writer and the reader alike. Read* return false
// on short or inconsistent input.
void WriteParameters(ByteWriter& w, const DatabaseParameters& p);
bool ReadParameters(ByteReader& r, DatabaseParameters* p);
void WriteSkeleton(ByteWriter& w, const Skeleton& s);
bool ReadSkeleton(ByteReader& r, Skeleton* s);
void WriteFeatureJoints(ByteWriter& w, const FeatureJoints& f);
bool ReadFeatureJoints(ByteReader& r, int joint_count, uint16_t version, FeatureJoints* f);
void WriteClip(ByteWriter& w, const DatabaseClip& c);
bool ReadClip(ByteReader& r, DatabaseClip* c);
void WriteIndex(ByteWriter& w, const MotionIndex& m);
bool ReadIndex(ByteReader& r, MotionIndex* m);
void WriteGroup(ByteWriter& w, const DatabaseGroup& g);
bool ReadGroup(ByteReader& r, uint32_t clip_count, DatabaseGroup* g);

}  // namespace mocapdb::runtime::dbformat
