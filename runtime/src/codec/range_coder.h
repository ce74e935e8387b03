// Entropy coding primitives of the clip codec: an adaptive binary range coder (the carry-less
// scheme LZMA uses: 11-bit probabilities, adaptation shift 5) and a raw bit stream beside it for
// bits that are close to uniform, which would only slow the range coder down.
#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

namespace mocapdb::runtime::codec {

constexpr int kProbBits = 11;
constexpr uint16_t kProbInit = 1 << (kProbBits - 1);
constexpr int kProbShift = 5;
constexpr uint32_t kTopValue = 1u << 24;

class RangeEncoder {
 public:
  explicit RangeEncoder(std::vector<uint8_t>* out) : out_(out) {}

  void EncodeBit(uint16_t* prob, int bit) {
    const uint32_t bound = (range_ >> kProbBits) * *prob;
    if (bit == 0) {
      range_ = bound;
      *prob = static_cast<uint16_t>(*prob + (((1u << kProbBits) - *prob) >> kProbShift));
    } else {
      low_ += bound;
      range_ -= bound;
      *prob = static_cast<uint16_t>(*prob - (*prob >> kProbShift));
    }
    while (range_ < kTopValue) {
      range_ <<= 8;
      ShiftLow();
    }
  }

  void Flush() {
    for (int i = 0; i < 5; ++i) ShiftLow();
  }

 private:
  void ShiftLow() {
    if (static_cast<uint32_t>(low_) < 0xFF000000u || (low_ >> 32) != 0) {
      uint8_t carry = static_cast<uint8_t>(low_ >> 32);
      uint8_t temp = cache_;
      do {
        out_->push_back(static_cast<uint8_t>(temp + carry));
        temp = 0xFF;
      } while (--cache_size_ != 0);
      cache_ = static_cast<uint8_t>(low_ >> 24);
    }
    ++cache_size_;
    low_ = (low_ & 0x00FFFFFFu) << 8;
  }

  std::vector<uint8_t>* out_;
  uint64_t low_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint8_t cache_ = 0;
  uint64_t cache_size_ = 1;
};

// Reads past the end yield zero bytes: a damaged stream decodes to garbage (caught by the blob's
// hash and the decoder's range checks), never to an out-of-bounds read.
class RangeDecoder {
 public:
  RangeDecoder(const uint8_t* data, size_t size) : p_(data), end_(data + size) {
    for (int i = 0; i < 5; ++i) code_ = (code_ << 8) | Next();
  }

  int DecodeBit(uint16_t* prob) {
    const uint32_t bound = (range_ >> kProbBits) * *prob;
    int bit;
    if (code_ < bound) {
      range_ = bound;
      *prob = static_cast<uint16_t>(*prob + (((1u << kProbBits) - *prob) >> kProbShift));
      bit = 0;
    } else {
      code_ -= bound;
      range_ -= bound;
      *prob = static_cast<uint16_t>(*prob - (*prob >> kProbShift));
      bit = 1;
    }
    if (range_ < kTopValue) {
      range_ <<= 8;
      code_ = (code_ << 8) | Next();
    }
    return bit;
  }

 private:
  uint32_t Next() { return p_ < end_ ? *p_++ : 0u; }
  const uint8_t* p_;
  const uint8_t* end_;
  uint32_t code_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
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
  // Reads `count` bits (count <= 32).
  uint64_t Read(int count) {
    if (used_ < count) Refill();
    const uint64_t bits = acc_ & ((uint64_t{1} << count) - 1);
    acc_ >>= count;
    used_ -= count;
    return bits;
  }

 private:
  // Tops the accumulator up to at least 56 bits.
  void Refill() {
    if (end_ - p_ >= 8) {
      uint64_t word;
      std::memcpy(&word, p_, 8);  // the format is little-endian, as are the supported hosts
      acc_ |= word << used_;
      const int take = (63 - used_) >> 3;
      p_ += take;
      used_ += take * 8;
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
