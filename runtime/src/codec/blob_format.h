// Internal layout of a compressed clip, shared by the encoder and the decoder (docs/codec.md).
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "mocapdb/runtime/clip_codec.h"
#include "number_system.h"
#include "range_coder.h"

namespace mocapdb::runtime::codec {

constexpr uint32_t kTag = 0x4344434Du;    // "MCDC"
constexpr uint16_t kVersion = 2;          // 2: channel-major blocks, time predictions on indices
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
// average of recent lengths: "same", then sign and unary distance, escaping to 7 raw bits.
constexpr int kUnary = 6;
constexpr int kContexts = 3 + kUnary;  // [0] same choice, [1] n == ref, [2] n > ref, [3..] unary
struct Models {
  uint16_t p[kContexts];
};

// Initial probabilities are trained per channel by the encoder and stored in 4 bits each, so a
// restart block does not have to learn them again.
inline uint16_t ProbFromNibble(uint8_t q) { return static_cast<uint16_t>((q * 2 + 1) << 6); }
inline uint8_t NibbleFromProb(double p_zero) {
  const int q = static_cast<int>(p_zero * 16.0);
  return static_cast<uint8_t>(q < 0 ? 0 : q > 15 ? 15 : q);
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
  uint8_t nibbles[kContexts] = {};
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
  const uint8_t* block_index = nullptr;  // block_count + 1 range offsets, block_count raw offsets
  const uint8_t* data = nullptr;
  size_t data_size = 0;
};
// Parses and bounds-checks the header (not the hash).
Status ParseLayout(std::span<const uint8_t> blob, BlobLayout* layout);
uint64_t BlobHash(std::span<const uint8_t> bytes);

}  // namespace mocapdb::runtime::codec
