#include "blob_format.h"

#include <algorithm>

#include "mocapdb/runtime/database_format.h"

#define XXH_INLINE_ALL  // header-only use: the runtime links nothing but the standard library
#include <xxhash.h>

namespace mocapdb::runtime::codec {

uint64_t BlobHash(std::span<const uint8_t> bytes) {
  return XXH3_64bits(bytes.data(), bytes.size());
}

}  // namespace mocapdb::runtime::codec

// The database's checksums use the same hash (defined here, beside the header-only include).
namespace mocapdb::runtime::dbformat {
uint64_t Hash64(std::span<const uint8_t> bytes) { return XXH3_64bits(bytes.data(), bytes.size()); }

struct Hash64Stream::State {
  XXH3_state_t xxh;
};
Hash64Stream::Hash64Stream() : state_(std::make_unique<State>()) {
  XXH3_64bits_reset(&state_->xxh);
}
Hash64Stream::~Hash64Stream() = default;
void Hash64Stream::Update(std::span<const uint8_t> bytes) {
  XXH3_64bits_update(&state_->xxh, bytes.data(), bytes.size());
}
uint64_t Hash64Stream::Digest() const { return XXH3_64bits_digest(&state_->xxh); }
}  // namespace mocapdb::runtime::dbformat

namespace mocapdb::runtime::codec {

namespace {
// The range [lo, hi] of non-escape symbols with a weight (lo > hi: none).
void WeightRange(const uint8_t* w, int count, int* lo, int* hi) {
  *lo = 0, *hi = count - 2;
  while (*lo <= *hi && w[*lo] == 0) ++*lo;
  while (*hi >= *lo && w[*hi] == 0) --*hi;
}
}  // namespace

size_t WeightBytes(const uint8_t* w, int count) {
  int lo, hi;
  WeightRange(w, count, &lo, &hi);
  return 1 + (lo > hi ? 1 : static_cast<size_t>(hi - lo + 3) / 2);
}

void WriteWeights(const uint8_t* w, int count, std::vector<uint8_t>* out) {
  int lo, hi;
  WeightRange(w, count, &lo, &hi);
  if (lo > hi) lo = kNoWeights, hi = 0;
  out->push_back(static_cast<uint8_t>(lo | (hi << 4)));
  std::vector<uint8_t> nibbles = {w[count - 1]};
  for (int i = lo; i <= hi; ++i) nibbles.push_back(w[i]);
  for (size_t k = 0; k < nibbles.size(); k += 2) {
    const uint8_t second = k + 1 < nibbles.size() ? nibbles[k + 1] : 0;
    out->push_back(static_cast<uint8_t>(nibbles[k] | (second << 4)));
  }
}

bool ReadWeights(const uint8_t** p, const uint8_t* end, int count, uint8_t* w,
                 uint8_t* range_byte) {
  if (*p >= end) return false;
  const uint8_t range = *(*p)++;
  *range_byte = range;
  if (range == kSharedWeights) return true;
  int lo = range & 15, hi = range >> 4;
  if (range == kNoWeights) {
    lo = 0, hi = -1;
  } else if (lo > hi || hi >= count - 1) {
    return false;
  }
  const size_t stored = static_cast<size_t>(hi - lo + 2);  // the escape and [lo, hi]
  if (static_cast<size_t>(end - *p) < (stored + 1) / 2) return false;
  std::fill(w, w + count, uint8_t{0});
  for (size_t k = 0; k < stored; ++k) {
    const uint8_t b = (*p)[k / 2];
    const uint8_t q = k % 2 ? b >> 4 : b & 15;
    w[k == 0 ? count - 1 : lo + static_cast<int>(k) - 1] = q;
  }
  *p += (stored + 1) / 2;
  return true;
}

void WriteClipModels(const ClipModels& m, std::vector<uint8_t>* out) {
  out->push_back(static_cast<uint8_t>(m.swap | m.same << 4));
  WriteWeights(m.restart, kRestartSymbols, out);
  WriteWeights(m.shared_length, kLengthSymbols, out);
}

bool ReadClipModels(const uint8_t** p, const uint8_t* end, ClipModels* m) {
  if (*p >= end) return false;
  m->swap = **p & 15;
  m->same = *(*p)++ >> 4;
  uint8_t range = 0;
  if (!ReadWeights(p, end, kRestartSymbols, m->restart, &range) || range == kSharedWeights ||
      !ReadWeights(p, end, kLengthSymbols, m->shared_length, &range) || range == kSharedWeights) {
    return false;
  }
  uint8_t nibbles[kModelNibbles] = {m->same};
  std::copy(std::begin(m->shared_length), std::end(m->shared_length), nibbles + 1);
  BuildModels(nibbles, m->swap, &m->shared);
  return true;
}

namespace {

// A constant's tag holds, above the system, its form: 0 for its float bits (4 bytes follow), or
// q + kConstantExpBias for the decimal m * 10^q (the zigzag varint of the signed m follows),
// used where that is shorter and rebuilds the float bit for bit (most constants came from
// decimal text).
constexpr int kConstantExpBias = 32;
constexpr int kConstantMaxForm = 63;
constexpr int64_t kConstantMaxDigits = int64_t{1} << 20;  // the varint of m: 3 bytes at most

float ConstantFromDecimal(int64_t m, int q) {
  const float magnitude = detail::DecimalToFloat(m < 0 ? -m : m, q);
  return m < 0 ? -magnitude : magnitude;
}

void WriteConstant(uint32_t bits, std::vector<uint8_t>* out) {
  float value;
  std::memcpy(&value, &bits, 4);
  const Decimal d = ShortestDecimal(value);
  const int form = d.exp + kConstantExpBias;
  if (d.finite && form >= 1 && form <= kConstantMaxForm && d.digits < kConstantMaxDigits) {
    const int64_t m = d.negative ? -d.digits : d.digits;
    const float back = ConstantFromDecimal(m, d.exp);
    if (std::memcmp(&back, &bits, 4) == 0) {
      out->push_back(static_cast<uint8_t>(static_cast<uint8_t>(System::kConstant) | form << 2));
      PutVarint(out, ZigZag(m));
      return;
    }
  }
  out->push_back(static_cast<uint8_t>(System::kConstant));
  PutLE<uint32_t>(out, bits);
}

bool ReadConstant(const uint8_t** p, const uint8_t* end, int form, int64_t* bits) {
  if (form == 0) {
    if (end - *p < 4) return false;
    *bits = GetLE<uint32_t>(*p);
    *p += 4;
    return true;
  }
  uint64_t z = 0;
  if (!GetVarint(p, end, &z)) return false;
  const int64_t m = UnZigZag(z);
  if (m <= -kConstantMaxDigits || m >= kConstantMaxDigits) return false;
  const float value = ConstantFromDecimal(m, form - kConstantExpBias);
  uint32_t b;
  std::memcpy(&b, &value, 4);
  *bits = b;
  return true;
}

// Varying tags: the system, its digits above it (at most 12: 4 bits), and two flags: the links
// repeat the previous varying channel's; the predictor at a restart is linear (else previous).
constexpr uint8_t kSameLinks = 0x40;
constexpr uint8_t kDefaultLinear = 0x80;

}  // namespace

void WriteChannelHeader(const ChannelHeader& h, bool uses_shared, int channel, TableCursor* cursor,
                        std::vector<uint8_t>* out) {
  if (h.ns.system == System::kConstant) {
    WriteConstant(static_cast<uint32_t>(h.ref), out);
    return;
  }
  const uint64_t parent = h.parent < 0 ? 0 : static_cast<uint64_t>(channel - h.parent);
  const uint64_t sibling = h.sibling < 0 ? 0 : static_cast<uint64_t>(channel - h.sibling);
  const bool same = parent == cursor->parent_delta && sibling == cursor->sibling_delta;
  // A normalized system is a float-bits tag with its divisor's code in the digits.
  const System tag_system = h.ns.system == System::kNormalized ? System::kFloatBits : h.ns.system;
  out->push_back(static_cast<uint8_t>(static_cast<uint8_t>(tag_system) | (h.ns.digits << 2) |
                                      (same ? kSameLinks : 0) |
                                      (h.default_choice == kPredLinear ? kDefaultLinear : 0)));
  if (!same) {
    PutVarint(out, parent);
    PutVarint(out, sibling);
    cursor->parent_delta = parent, cursor->sibling_delta = sibling;
  }
  PutVarint(out, ZigZag(h.ref));
  // The start length, then the length symbols' weights, or a byte saying they are the clip's.
  out->push_back(h.start_length);
  if (uses_shared) {
    out->push_back(kSharedWeights);
  } else {
    WriteWeights(h.nibbles + 1, kLengthSymbols, out);
  }
}

bool ReadChannelHeader(const uint8_t** p, const uint8_t* end, int channel, const ClipModels& clip,
                       uint16_t version, TableCursor* cursor, ChannelHeader* h) {
  if (*p >= end) return false;
  const uint8_t tag = *(*p)++;
  h->ns.system = static_cast<System>(tag & 3);
  h->ns.digits = static_cast<uint8_t>((tag >> 2) & 15);
  switch (h->ns.system) {
    case System::kConstant:
      h->ns.digits = 0;
      h->parent = h->sibling = -1;
      return ReadConstant(p, end, tag >> 2, &h->ref);
    case System::kGeneral:
      if (h->ns.digits < 1 || h->ns.digits > kMaxGeneralDigits) return false;
      break;
    case System::kFixed:
      if (h->ns.digits > kMaxFixedDecimals) return false;
      break;
    case System::kFloatBits:
      if (h->ns.digits != 0) {
        if (version < 7 || h->ns.digits > kNormalizedCodes) return false;
        h->ns.system = System::kNormalized;
      }
      break;
    case System::kNormalized:  // not a tag (2 bits)
      return false;
  }
  uint64_t parent = cursor->parent_delta, sibling = cursor->sibling_delta, ref = 0;
  if (!(tag & kSameLinks)) {
    if (!GetVarint(p, end, &parent) || !GetVarint(p, end, &sibling)) return false;
    cursor->parent_delta = parent, cursor->sibling_delta = sibling;
  }
  if (!GetVarint(p, end, &ref)) return false;
  if (parent > static_cast<uint64_t>(channel) || sibling > static_cast<uint64_t>(channel)) {
    return false;  // links point to earlier channels only
  }
  h->parent = parent == 0 ? -1 : channel - static_cast<int32_t>(parent);
  h->sibling = sibling == 0 ? -1 : channel - static_cast<int32_t>(sibling);
  h->ref = UnZigZag(ref);
  if (*p >= end || **p > 64) return false;
  h->start_length = *(*p)++;
  h->default_choice = tag & kDefaultLinear ? kPredLinear : kPredPrevious;
  h->nibbles[0] = clip.same;
  uint8_t range = 0;
  if (!ReadWeights(p, end, kLengthSymbols, h->nibbles + 1, &range)) return false;
  if (range == kSharedWeights) {
    std::copy(std::begin(clip.shared_length), std::end(clip.shared_length), h->nibbles + 1);
    h->models = clip.shared;
  } else {
    h->models.flag = clip.shared.flag;
    BuildModelFromNibbles(h->nibbles + 1, kLengthSymbols, &h->models.length);
  }
  return true;
}

void WriteLeadRuns(std::span<const uint8_t> lead, std::vector<uint8_t>* out) {
  if (std::all_of(lead.begin(), lead.end(), [](uint8_t l) { return l != 0; })) {
    out->push_back(0);
    return;
  }
  std::vector<uint64_t> runs;
  bool state = true;
  uint64_t run = 0;
  for (const uint8_t l : lead) {
    if ((l != 0) != state) runs.push_back(run), run = 0, state = !state;
    ++run;
  }
  if (state) runs.push_back(run);  // a trailing run of non-lead channels is implied
  PutVarint(out, runs.size());
  for (const uint64_t r : runs) PutVarint(out, r);
}

bool ReadLeadRuns(const uint8_t** p, const uint8_t* end, uint32_t channels,
                  ChannelHeader* headers) {
  uint64_t count = 0;
  if (!GetVarint(p, end, &count) || count > uint64_t{channels} + 1) return false;
  if (count == 0) {
    for (uint32_t c = 0; c < channels; ++c) headers[c].lead = true;
    return true;
  }
  uint64_t c = 0;
  for (uint64_t i = 0; i < count; ++i) {
    uint64_t run = 0;
    if (!GetVarint(p, end, &run) || run > channels - c) return false;
    for (const uint64_t stop = c + run; c < stop; ++c) headers[c].lead = i % 2 == 0;
  }
  for (; c < channels; ++c) headers[c].lead = false;
  return true;
}

Status ParseLayout(std::span<const uint8_t> blob, BlobLayout* layout) {
  if (blob.size() < kFixedHeaderBytes + kHashBytes) {
    return Status::Error("compressed clip: " + std::to_string(blob.size()) +
                         " bytes is shorter than a header");
  }
  const uint8_t* b = blob.data();
  if (GetLE<uint32_t>(b) != kTag) return Status::Error("compressed clip: wrong tag");
  const uint16_t version = GetLE<uint16_t>(b + 4);
  if (version < kOldestVersion || version > kVersion) {
    return Status::Error("compressed clip: format version " + std::to_string(version) +
                         ", this build reads versions " + std::to_string(kOldestVersion) + " to " +
                         std::to_string(kVersion));
  }
  layout->version = version;
  CodecInfo& info = layout->info;
  if (b[6] > 1) return Status::Error("compressed clip: unknown mode");
  if (b[7] != 2 && b[7] != 4) return Status::Error("compressed clip: bad block index width");
  layout->index_width = b[7];
  info.mode = static_cast<CodecMode>(b[6]);
  info.frame_count = GetLE<uint32_t>(b + 8);
  info.channel_count = GetLE<uint32_t>(b + 12);
  layout->cluster_frames = GetLE<uint16_t>(b + 16);
  info.block_frames = GetLE<uint16_t>(b + 18);
  info.block_count = GetLE<uint32_t>(b + 20);
  const uint32_t table_bytes = GetLE<uint32_t>(b + 24);
  if (info.frame_count > kMaxFrames || info.channel_count > kMaxChannels ||
      layout->cluster_frames == 0 || info.block_frames == 0 ||
      info.block_frames % layout->cluster_frames != 0 ||
      info.block_count != (info.frame_count + info.block_frames - 1) / info.block_frames) {
    return Status::Error("compressed clip: inconsistent header");
  }
  const size_t body = blob.size() - kHashBytes;
  size_t pos = kFixedHeaderBytes;
  const size_t index_bytes = (2 * size_t{info.block_count} + 1) * layout->index_width;
  if (table_bytes > body - pos || index_bytes > body - pos - table_bytes) {
    return Status::Error("compressed clip: tables run past the end");
  }
  layout->channel_table = b + pos;
  layout->table_bytes = table_bytes;
  pos += table_bytes;
  layout->block_index = b + pos;
  pos += index_bytes;
  layout->data = b + pos;
  layout->data_size = body - pos;
  // A copy of the channel table behind a ParsedTable stamp (the decoder's cache of it), channel
  // headers, the channel order (varying, then constant) and one block of frames (the partial
  // blocks at a window's ends), plus alignment slack.
  const size_t block_frames = std::min(info.block_frames, info.frame_count);
  info.scratch_bytes = sizeof(ParsedTable) + layout->table_bytes_padded() +
                       size_t{info.channel_count} * (sizeof(ChannelHeader) + sizeof(uint32_t) +
                                                     block_frames * sizeof(float)) +
                       alignof(ChannelHeader);
  return Status::Ok();
}

}  // namespace mocapdb::runtime::codec
