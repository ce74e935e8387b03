// Entropy coding primitives of the clip codec: a static rANS coder (Duda's range variant of
// asymmetric numeral systems, in the 32-bit, 16-bit-renormalization form, two states interleaved)
// for the residual lengths and predictor flags, and a raw bit stream beside it for the bits that
// are close to uniform. rANS decodes a symbol with a table-free search and one multiply, without
// the data-dependent branches of binary range decoding.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <vector>

#include "../simd.h"

namespace mocapdb::runtime::codec {

constexpr int kScaleBits = 12;  // symbol frequencies sum to 4096
constexpr uint32_t kScale = 1u << kScaleBits;
constexpr uint32_t kRansLow = 1u << 16;  // the state lives in [2^16, 2^32)
constexpr int kMaxSymbols = 16;

// A static distribution over at most kMaxSymbols symbols. cum[] beyond the last symbol holds
// kCumPad, above every slot, so the symbol search needs no count.
constexpr uint16_t kCumPad = 0x7FFF;
struct StaticModel {
  uint16_t cum[kMaxSymbols];
  uint16_t freq[kMaxSymbols];
};

// Builds the model from integer weights (0: the symbol never occurs). All-zero weights give a
// uniform model, so every model decodes. Deterministic integer arithmetic: encoder and decoder
// build the same model from the same stored weights.
inline void BuildModel(const uint32_t* weights, int count, StaticModel* m) {
  uint64_t total = 0;
  for (int i = 0; i < count; ++i) total += weights[i];
  // One division per model, then fixed-point products: a decoder builds a model per channel
  // for every window it decodes.
  const uint64_t scale = total == 0 ? 0 : (uint64_t{kScale} << 32) / total;
  uint32_t sum = 0;
  int largest = 0;
  for (int i = 0; i < kMaxSymbols; ++i) {
    uint32_t f = 0;
    if (i < count) {
      f = total == 0 ? 1 : static_cast<uint32_t>((weights[i] * scale) >> 32);
      if (f == 0 && (total == 0 || weights[i] != 0)) f = 1;
    }
    m->freq[i] = static_cast<uint16_t>(f);
    sum += f;
    if (f > m->freq[largest]) largest = i;
  }
  // The rounding remainder goes to the most frequent symbol (which is at least kScale / count,
  // far above the few units the remainder can take away).
  m->freq[largest] = static_cast<uint16_t>(m->freq[largest] + (kScale - sum));
  uint32_t c = 0;
  for (int i = 0; i < kMaxSymbols; ++i) {
    m->cum[i] = i < count ? static_cast<uint16_t>(c) : kCumPad;
    c += m->freq[i];
  }
}

// Two rANS states take turns, symbol by symbol, over one word stream (Giesen's interleaving):
// each state's update waits for the one two symbols back, not the previous one, so the
// decoder's chain of dependent multiplies and lookups runs at twice the rate.
constexpr int kRansStates = 2;

// Collects symbols in decoding order; Finish codes them backwards (rANS is last in, first out)
// and appends the stream: the final states (4 bytes each; nothing at all for a block without
// symbols), then 16-bit words in the order the decoder reads them.
class RansEncoder {
 public:
  void Put(const StaticModel& m, int symbol) {
    symbols_.push_back({m.cum[symbol], m.freq[symbol]});
  }
  void Finish(std::vector<uint8_t>* out) {
    if (symbols_.empty()) return;
    uint32_t x[kRansStates] = {kRansLow, kRansLow};
    words_.clear();
    for (size_t i = symbols_.size(); i-- > 0;) {
      uint32_t& state = x[i % kRansStates];
      const uint32_t freq = symbols_[i].freq, cum = symbols_[i].cum;
      if (uint64_t{state} >= uint64_t{freq} << (32 - kScaleBits)) {
        words_.push_back(static_cast<uint16_t>(state));
        state >>= 16;
      }
      state = ((state / freq) << kScaleBits) + (state % freq) + cum;
    }
    for (uint32_t state : x) {
      for (int b = 0; b < 4; ++b) out->push_back(static_cast<uint8_t>(state >> (8 * b)));
    }
    for (size_t i = words_.size(); i-- > 0;) {
      out->push_back(static_cast<uint8_t>(words_[i]));
      out->push_back(static_cast<uint8_t>(words_[i] >> 8));
    }
    symbols_.clear();
  }

 private:
  struct Symbol {
    uint16_t cum, freq;
  };
  std::vector<Symbol> symbols_;
  std::vector<uint16_t> words_;
};

// Reads past the end yield zero words: a damaged stream decodes to garbage (caught by the blob's
// hash and the decoder's range checks), never to an out-of-bounds read.
class RansDecoder {
 public:
  RansDecoder(const uint8_t* data, size_t size) : p_(data), end_(data + size) {
    if (size >= 4 * kRansStates) {
      // The format is little-endian, as are the supported hosts.
      std::memcpy(&x_, p_, 4);
      std::memcpy(&next_, p_ + 4, 4);
      p_ += 4 * kRansStates;
    }
  }

  int Decode(const StaticModel& m) {
    const uint32_t slot = x_ & (kScale - 1);
    const int s = FindSymbol(m, slot);
    uint32_t x = m.freq[s] * (x_ >> kScaleBits) + slot - m.cum[s];
    // Renormalize without a branch on the data (the test is true for a few symbols in ten).
    uint16_t w = 0;
    if (end_ - p_ >= 2) std::memcpy(&w, p_, 2);
    const uint32_t refill = x < kRansLow;
    x = (x << (refill * 16)) | (w & (0u - refill));
    p_ += refill * 2;
    x_ = next_;  // the other state decodes the next symbol
    next_ = x;
    return s;
  }

 private:
  // The symbol whose [cum, cum + freq) holds slot: cum is non-decreasing, so the entries above
  // slot form a suffix and the symbol is the last entry at or below it.
  static int FindSymbol(const StaticModel& m, uint32_t slot) {
#if defined(MOCAPDB_SSE2)
    const __m128i key = _mm_set1_epi16(static_cast<int16_t>(slot));
    const __m128i lo =
        _mm_cmpgt_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(m.cum)), key);
    const __m128i hi =
        _mm_cmpgt_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(m.cum + 8)), key);
    const unsigned above = static_cast<unsigned>(_mm_movemask_epi8(_mm_packs_epi16(lo, hi)));
    return std::countr_zero(above | (1u << kMaxSymbols)) - 1;
#else
    int s = 0;
    for (int i = 1; i < kMaxSymbols; ++i) s += m.cum[i] <= slot;
    return s;
#endif
  }
  const uint8_t* p_;
  const uint8_t* end_;
  uint32_t x_ = kRansLow, next_ = kRansLow;
};

class BitWriter {
 public:
  explicit BitWriter(std::vector<uint8_t>* out) : out_(out) {}
  // Appends the low `count` bits of `bits` (count <= 32), least significant first.
  void Write(uint64_t bits, int count) {
    acc_ |= (bits & ((uint64_t{1} << count) - 1)) << used_;
    used_ += count;
    while (used_ >= 8) {
      out_->push_back(static_cast<uint8_t>(acc_));
      acc_ >>= 8;
      used_ -= 8;
    }
  }
  void Flush() {
    if (used_ > 0) out_->push_back(static_cast<uint8_t>(acc_));
    acc_ = 0;
    used_ = 0;
  }

 private:
  std::vector<uint8_t>* out_;
  uint64_t acc_ = 0;
  int used_ = 0;
};

class BitReader {
 public:
  BitReader(const uint8_t* data, size_t size) : p_(data), end_(data + size) { Refill(); }
  // Reads `count` bits (count <= 32). The accumulator is topped up on every read, without a
  // branch on how many bits are left (which depends on the data).
  uint64_t Read(int count) {
    Refill();
    const uint64_t bits = acc_ & ((uint64_t{1} << count) - 1);
    acc_ >>= count;
    used_ -= count;
    return bits;
  }

 private:
  // Tops the accumulator up to at least 56 bits.
  void Refill() {
    if (end_ - p_ >= 8) [[likely]] {
      uint64_t word;
      std::memcpy(&word, p_, 8);  // the format is little-endian, as are the supported hosts
      acc_ |= word << used_;
      p_ += (63 - used_) >> 3;
      used_ |= 56;
    } else {
      while (used_ <= 56) {
        const uint64_t byte = p_ < end_ ? *p_++ : 0u;
        acc_ |= byte << used_;
        used_ += 8;
      }
    }
  }
  const uint8_t* p_;
  const uint8_t* end_;
  uint64_t acc_ = 0;
  int used_ = 0;
};

}  // namespace mocapdb::runtime::codec
