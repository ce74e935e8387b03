// Internal layout of a compressed clip, shared by the encoder and the decoder (docs/codec.md).
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "entropy_coder.h"
#include "mocapdb/runtime/clip_codec.h"
#include "number_system.h"

namespace mocapdb::runtime::codec {

constexpr uint32_t kTag = 0x4344434Du;  // "MCDC"
constexpr uint16_t kVersion = 4;        // 3: static rANS for lengths and flags; 4: two rANS states
constexpr size_t kFixedHeaderBytes = 28;  // then alphas, channel table, block index, data, hash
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
struct ChannelModels {
  StaticModel flag;    // symbol 0: same predictor as the previous cluster, 1: changed
  StaticModel length;  // symbols 0 .. kLengthSymbols - 1
};
inline void BuildModels(const uint8_t* nibbles, ChannelModels* m) {
  const uint32_t same = (nibbles[0] * 2u + 1u) << 7;  // (q + 1/2) / 16 of 4096
  const uint32_t flag[2] = {same, kScale - same};
  BuildModel(flag, 2, &m->flag);
  uint32_t w[kLengthSymbols];
  for (int i = 0; i < kLengthSymbols; ++i) w[i] = kNibbleWeights[nibbles[1 + i]];
  BuildModel(w, kLengthSymbols, &m->length);
}

inline uint64_t ZigZag(int64_t v) {
  return (static_cast<uint64_t>(v) << 1) ^ static_cast<uint64_t>(v >> 63);
}
inline int64_t UnZigZag(uint64_t z) {
  return static_cast<int64_t>(z >> 1) ^ -static_cast<int64_t>(z & 1);
}
inline int BitLength(uint64_t z) { return z == 0 ? 0 : 64 - __builtin_clzll(z); }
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
  uint8_t nibbles[kModelNibbles] = {};
  ChannelModels models;  // built from the nibbles
};

// The time predictors on indices: the previous index, or the linear extrapolation of the two
// previous ones when it stays in their class (the classes of i1 and i2 are k1 and k2): values of
// one class are evenly spaced, so this is the value-domain prediction in exact integer
// arithmetic. Elsewhere (false) the prediction is made on values and mapped to the nearest index
// (PredictionIndex).
inline bool IndexPrediction(NumberSystem ns, int choice, int64_t i1, int64_t i2, int64_t k1,
                            int64_t k2, int64_t* out) {
  if (choice == kPredPrevious) {
    *out = i1;
    return true;
  }
  if (choice != kPredLinear || k1 != k2) return false;
  int64_t lo, hi;
  ClassBounds(ns, k1, &lo, &hi);
  const int64_t p = 2 * i1 - i2;
  if (p < lo || p > hi) return false;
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

void WriteChannelHeader(const ChannelHeader& h, int channel, std::vector<uint8_t>* out);
bool ReadChannelHeader(const uint8_t** p, const uint8_t* end, int channel, ChannelHeader* h);

// The parsed fixed part of a blob.
struct BlobLayout {
  CodecInfo info;
  uint16_t cluster_frames = 0;
  float alphas[kAlphaCount] = {};
  const uint8_t* channel_table = nullptr;
  uint32_t table_bytes = 0;
  size_t table_bytes_padded() const { return (size_t{table_bytes} + 7) & ~size_t{7}; }
  const uint8_t* block_index = nullptr;  // block_count + 1 range offsets, block_count raw offsets
  const uint8_t* data = nullptr;
  size_t data_size = 0;
};
// The scratch remembers the channel table it last parsed (its bytes), so that the windows of one
// clip, decoded one after another through the same scratch (playback, streaming), parse it once.
struct ParsedTable {
  uint64_t magic;  // kParsedMagic once the headers after it are complete
  uint32_t channel_count, table_bytes, varying_count, pad;
  bool Holds(const BlobLayout& L) const {
    return magic == kParsedMagic && channel_count == L.info.channel_count &&
           table_bytes == L.table_bytes &&
           std::memcmp(reinterpret_cast<const uint8_t*>(this) + sizeof(ParsedTable),
                       L.channel_table, L.table_bytes) == 0;
  }
  static constexpr uint64_t kParsedMagic = 0x4C4241545344434Dull;  // "MCDCSTBL"
};
static_assert(sizeof(ParsedTable) % 8 == 0, "the table copy and headers after it stay aligned");

// Parses and bounds-checks the header (not the hash).
Status ParseLayout(std::span<const uint8_t> blob, BlobLayout* layout);
uint64_t BlobHash(std::span<const uint8_t> bytes);

}  // namespace mocapdb::runtime::codec
