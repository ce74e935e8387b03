// Internal layout of a compressed clip, shared by the encoder and the decoder (docs/codec.md).
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "entropy_coder.h"
#include "mocapdb/runtime/clip_codec.h"
#include "mocapdb/runtime/database_format.h"  // its static_assert: little-endian hosts
#include "number_system.h"

namespace mocapdb::runtime::codec {

constexpr uint32_t kTag = 0x4344434Du;  // "MCDC"
// 3: static rANS for lengths and flags; 4: two rANS states; 5: clip-wide models, coded restarts;
// 6: lead channels coded first in each block; 7: the normalized number system (6 is still
// written where no channel uses it)
constexpr uint16_t kVersion = 7;
constexpr uint16_t kOldestVersion = 6;
constexpr size_t kFixedHeaderBytes = 28;  // then channel table, block index, data, hash
constexpr size_t kHashBytes = 8;
constexpr uint32_t kMaxChannels = CodecLimits::kMaxChannels;
constexpr uint32_t kMaxFrames = CodecLimits::kMaxFrames;

// Predictor choices, one per cluster and varying channel.
constexpr int kAlphaCount = 8;
constexpr int kPredPrevious = 0;
constexpr int kPredLinear = 1;
constexpr int kPredParent = 2;                                 // + alpha index: APP, eq. 5
constexpr int kPredParentLinear = kPredParent + kAlphaCount;   // + alpha: linear + parent 2nd diff
constexpr int kPredSibling = kPredParentLinear + kAlphaCount;  // + alpha: joint's previous channel
constexpr int kPredCount = kPredSibling + kAlphaCount;         // 26, coded in 5 bits
constexpr int kChoiceBits = 5;
constexpr float kPaperAlphas[kAlphaCount] = {-1.0f, -0.5f, -0.25f, 0.0f, 0.25f, 0.5f, 1.0f, 2.0f};

// Residual model: the bit length n of the zigzagged residual is coded relative to a running
// average of recent lengths, as one symbol: d = n - ref for |d| <= kLengthReach, or an escape
// followed by n in 7 raw bits. Each channel has a static distribution of d and one of its
// "predictor changed" flag, trained by the encoder on the whole clip and stored as one nibble of
// log-scale weight per symbol.
constexpr int kLengthReach = 6;
constexpr int kLengthEscape = 2 * kLengthReach + 1;
constexpr int kLengthSymbols = kLengthEscape + 1;
constexpr int kModelNibbles = 1 + kLengthSymbols;  // [0] P(same predictor), then d's weights

// A block's first frame is coded against the channel's frame-0 index (block 0's is that index,
// and costs nothing): its bit length n as one symbol d = n - start_length for d in
// [kRestartLow, kRestartLow + 14], or an escape followed by n in 7 raw bits, under one static
// model per clip (the clip's restarts share a distribution: d is spread over the channels'
// ranges of motion, not their noise).
constexpr int kRestartLow = -3;
constexpr int kRestartSymbols = 16;
constexpr int kRestartEscape = kRestartSymbols - 1;
inline int RestartSymbol(int n, int start_length) {
  const int d = n - start_length;
  return d >= kRestartLow && d < kRestartLow + kRestartEscape ? d - kRestartLow : kRestartEscape;
}

// Weight of a nibble: 0 (never), else 2^((q - 1) / 2) in steps of sqrt(2), scaled to integers.
constexpr uint32_t kNibbleWeights[16] = {0,   16,  23,  32,  45,  64,   91,   128,
                                         181, 256, 362, 512, 724, 1024, 1448, 2048};
// The nibble nearest (in log scale) to a symbol's count as a share of the most frequent one's.
inline uint8_t NibbleFromShare(double share_of_max) {
  if (!(share_of_max > 0)) return 0;
  const double s = share_of_max * kNibbleWeights[15];
  for (int q = 15; q > 1; --q) {
    if (s * s >= double(kNibbleWeights[q]) * kNibbleWeights[q - 1]) return static_cast<uint8_t>(q);
  }
  return 1;
}
// P(same) of the flag in sixteenths, as the nibble stores it.
inline uint8_t NibbleFromProb(double p_same) {
  const int q = static_cast<int>(p_same * 16.0);
  return static_cast<uint8_t>(q < 0 ? 0 : q > 15 ? 15 : q);
}
// A cluster's predictor: the previous cluster's (kFlagSame), the other time predictor
// (kFlagSwap: previous value <-> linear; most changes on motion data are these), or any other,
// whose id follows in kChoiceBits raw bits.
constexpr int kFlagSame = 0, kFlagSwap = 1, kFlagOther = 2;
inline int SwapTarget(int last) { return last == kPredPrevious ? kPredLinear : kPredPrevious; }
inline int PredictorFlag(int choice, int last) {
  return choice == last ? kFlagSame : choice == SwapTarget(last) ? kFlagSwap : kFlagOther;
}
struct ChannelModels {
  StaticModel flag;    // kFlagSame, kFlagSwap or kFlagOther
  StaticModel length;  // symbols 0 .. kLengthSymbols - 1
};
inline void BuildModelFromNibbles(const uint8_t* nibbles, int count, StaticModel* m) {
  uint32_t w[kMaxSymbols];
  for (int i = 0; i < count; ++i) w[i] = kNibbleWeights[nibbles[i]];
  BuildModel(w, count, m);
}
// nibbles[0]: P(same) in sixteenths; swap: P(swap | changed) (both the clip's).
inline void BuildModels(const uint8_t* nibbles, uint8_t swap, ChannelModels* m) {
  const uint32_t same = (nibbles[0] * 2u + 1u) << 7;  // (q + 1/2) / 16 of 4096
  const uint32_t changed = kScale - same;             // at least 128
  const uint32_t swapped = changed * (swap * 2u + 1u) / 32u;
  const uint32_t flag[3] = {same, swapped, changed - swapped};
  BuildModel(flag, 3, &m->flag);
  BuildModelFromNibbles(nibbles + 1, kLengthSymbols, &m->length);
}

inline uint64_t ZigZag(int64_t v) {
  return (static_cast<uint64_t>(v) << 1) ^ static_cast<uint64_t>(v >> 63);
}
inline int64_t UnZigZag(uint64_t z) {
  return static_cast<int64_t>(z >> 1) ^ -static_cast<int64_t>(z & 1);
}
inline int BitLength(uint64_t z) { return static_cast<int>(std::bit_width(z)); }
inline int RefLength(int32_t avg) { return (avg + 8) >> 4; }
inline int32_t UpdateAverage(int32_t avg, int n) { return avg + (((n << 4) - avg) >> 3); }

// Values of the channel and its linked channels in the current and two previous frames.
struct Neighbourhood {
  float x1, x2;      // this channel, frames t-1 and t-2
  float p0, p1, p2;  // parent channel, frames t, t-1, t-2
  float s0, s1;      // sibling channel, frames t and t-1
};

inline double Predict(int choice, const Neighbourhood& h, const float* alphas) {
  const double x1 = h.x1, x2 = h.x2;
  if (choice == kPredPrevious) return x1;
  if (choice == kPredLinear) return 2.0 * x1 - x2;
  if (choice < kPredParentLinear) {
    return x1 + alphas[choice - kPredParent] * (double(h.p0) - h.p1);
  }
  if (choice < kPredSibling) {
    const double dp = (double(h.p0) - h.p1) - (double(h.p1) - h.p2);
    return 2.0 * x1 - x2 + alphas[choice - kPredParentLinear] * dp;
  }
  return x1 + alphas[choice - kPredSibling] * (double(h.s0) - h.s1);
}

inline bool NeedsParent(int choice) { return choice >= kPredParent && choice < kPredSibling; }
inline bool NeedsSibling(int choice) { return choice >= kPredSibling; }

// Per-channel description stored in the channel table.
struct ChannelHeader {
  NumberSystem ns;
  int32_t parent = -1;
  int32_t sibling = -1;
  int64_t ref = 0;  // index of frame 0 (constant channels: their only value)
  uint8_t default_choice = 0;
  uint8_t start_length = 0;  // median residual length: the running average at a restart
  bool lead = true;          // in the part of each block that DecodeFramesJob::lead_only decodes
  uint8_t nibbles[kModelNibbles] = {};
  ChannelModels models;  // built from the nibbles
};

// The time predictors on indices: the previous index, or the linear extrapolation of the two
// previous ones when it stays in their class (the classes of i1 and i2 are k1 and k2): values of
// one class are evenly spaced, so this is the value-domain prediction in exact integer
// arithmetic. Elsewhere (false) the prediction is made on values and mapped to the nearest index
// (PredictionIndex). `bounds` remembers the last class's index range: a channel stays in one
// class for many frames.
struct ClassRange {
  int64_t cls = INT64_MIN, lo = 0, hi = -1;
};
inline bool IndexPrediction(NumberSystem ns, int choice, int64_t i1, int64_t i2, int64_t k1,
                            int64_t k2, ClassRange* bounds, int64_t* out) {
  if (choice == kPredPrevious) {
    *out = i1;
    return true;
  }
  if (choice != kPredLinear || k1 != k2) return false;
  if (bounds->cls != k1) bounds->cls = k1, ClassBounds(ns, k1, &bounds->lo, &bounds->hi);
  const int64_t p = 2 * i1 - i2;
  if (p < bounds->lo || p > bounds->hi) return false;
  *out = p;
  return true;
}

inline void PutVarint(std::vector<uint8_t>* out, uint64_t v) {
  while (v >= 0x80) {
    out->push_back(static_cast<uint8_t>(v | 0x80));
    v >>= 7;
  }
  out->push_back(static_cast<uint8_t>(v));
}
inline bool GetVarint(const uint8_t** p, const uint8_t* end, uint64_t* v) {
  *v = 0;
  for (int shift = 0; shift < 64; shift += 7) {
    if (*p >= end) return false;
    const uint8_t b = *(*p)++;
    *v |= static_cast<uint64_t>(b & 0x7F) << shift;
    if (!(b & 0x80)) return true;
  }
  return false;
}
template <typename T>
inline void PutLE(std::vector<uint8_t>* out, T v) {
  uint8_t b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));  // the format is little-endian, as are the supported hosts
  out->insert(out->end(), b, b + sizeof(T));
}
template <typename T>
inline T GetLE(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

// A distribution's weight nibbles w[0 .. count - 1], the last one the escape's: a byte
// `lo | hi << 4` giving the range of other symbols with a weight (15, 0 for none), then the
// escape's nibble and theirs, two per byte. The pair (15, 1) is free for the caller's use.
constexpr uint8_t kNoWeights = 15;
constexpr uint8_t kSharedWeights = 15 | 1 << 4;
size_t WeightBytes(const uint8_t* w, int count);
void WriteWeights(const uint8_t* w, int count, std::vector<uint8_t>* out);
// Returns false for damaged bytes; *range_byte receives the range byte (w untouched for the
// pair (15, 1)).
bool ReadWeights(const uint8_t** p, const uint8_t* end, int count, uint8_t* w, uint8_t* range_byte);

// The channel table starts with the clip-wide models: a byte holding the swap and same nibbles, the
// restart model's weights, then the length weights shared by the channels whose entry says so
// (kSharedWeights).
struct ClipModels {
  uint8_t restart[kRestartSymbols] = {};
  uint8_t shared_length[kLengthSymbols] = {};
  uint8_t swap = 0;  // P(kFlagSwap | changed) in sixteenths
  uint8_t same = 0;  // P(kFlagSame) in sixteenths
  // Built by ReadClipModels: the predictor model every channel uses and the shared length model,
  // so that a table parse builds only the lengths of channels with their own.
  ChannelModels shared;
};
void WriteClipModels(const ClipModels& m, std::vector<uint8_t>* out);
bool ReadClipModels(const uint8_t** p, const uint8_t* end, ClipModels* m);
// Channel table entries are written and read in channel order; each varying channel's links
// may repeat the previous varying channel's (the channels of one joint link alike).
struct TableCursor {
  uint64_t parent_delta = 0, sibling_delta = 0;  // the last varying channel's (0: no link)
};
// `uses_shared`: the channel's length model is the clip's shared one (nibbles copied into h).
void WriteChannelHeader(const ChannelHeader& h, bool uses_shared, int channel, TableCursor* cursor,
                        std::vector<uint8_t>* out);
bool ReadChannelHeader(const uint8_t** p, const uint8_t* end, int channel, const ClipModels& clip,
                       uint16_t version, TableCursor* cursor, ChannelHeader* h);

// The lead channels, after the channel entries: a varint R, then R varint lengths of runs of
// channels that alternate lead and not lead, starting with lead (a run may be 0); channels past
// the last run are not lead. R = 0: every channel is lead (the blob has no split). Constants may
// be marked either way (they are not in the blocks): the encoder marks them as the channel before
// them, so that they extend its run.
void WriteLeadRuns(std::span<const uint8_t> lead, std::vector<uint8_t>* out);
// Sets headers[c].lead; false for damaged bytes (runs past the channel count, or past the table).
bool ReadLeadRuns(const uint8_t** p, const uint8_t* end, uint32_t channels, ChannelHeader* headers);

// The parsed fixed part of a blob.
struct BlobLayout {
  CodecInfo info;
  uint16_t version = kVersion;
  uint16_t cluster_frames = 0;
  const uint8_t* channel_table = nullptr;
  uint32_t table_bytes = 0;
  size_t table_bytes_padded() const { return (size_t{table_bytes} + 7) & ~size_t{7}; }
  // block_count + 1 rANS-stream offsets, block_count raw-bit offsets, index_width bytes each
  const uint8_t* block_index = nullptr;
  uint8_t index_width = 4;
  uint32_t IndexEntry(size_t i) const {
    return index_width == 2 ? GetLE<uint16_t>(block_index + 2 * i)
                            : GetLE<uint32_t>(block_index + 4 * i);
  }
  const uint8_t* data = nullptr;
  size_t data_size = 0;
};
// The scratch remembers the channel table it last parsed (its bytes), so that the windows of one
// clip, decoded one after another through the same scratch (playback, streaming), parse it once.
struct ParsedTable {
  uint64_t magic;  // Magic(version) once the headers after it are complete
  uint32_t channel_count, table_bytes, varying_count;
  uint32_t lead_count;  // the first lead_count varying channels of the order are the lead ones
  StaticModel restart;  // the clip's restart-length model
  bool Holds(const BlobLayout& L) const {
    return magic == Magic(L.version) && channel_count == L.info.channel_count &&
           table_bytes == L.table_bytes &&
           std::memcmp(reinterpret_cast<const uint8_t*>(this) + sizeof(ParsedTable),
                       L.channel_table, L.table_bytes) == 0;
  }
  // "MCDCSTBL", with the blob's version: a table's bytes mean more in a later version.
  static constexpr uint64_t Magic(uint16_t version) { return 0x4C4241545344434Dull ^ version; }
};
static_assert(sizeof(ParsedTable) % 8 == 0, "the table copy and headers after it stay aligned");

// Parses and bounds-checks the header (not the hash).
Status ParseLayout(std::span<const uint8_t> blob, BlobLayout* layout);
uint64_t BlobHash(std::span<const uint8_t> bytes);

}  // namespace mocapdb::runtime::codec
