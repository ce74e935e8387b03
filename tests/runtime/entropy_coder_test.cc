// The codec's static rANS coder and raw bit stream on their own: exact round trips for models
// at the edges of the frequency range, and damaged streams that stay inside their buffers.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "codec/entropy_coder.h"  // internal to the runtime: the codec's building block

namespace mocapdb::runtime::codec {
namespace {

StaticModel Model(std::vector<uint32_t> weights) {
  StaticModel m;
  BuildModel(weights.data(), static_cast<int>(weights.size()), &m);
  return m;
}

TEST(EntropyCoder, ModelsSumToTheScaleAndKeepEveryWeightedSymbol) {
  std::minstd_rand rng(3);
  for (int trial = 0; trial < 500; ++trial) {
    std::vector<uint32_t> w(1 + rng() % kMaxSymbols);
    for (uint32_t& x : w) {
      x = rng() % 3 == 0 ? 0 : static_cast<uint32_t>(1 + rng() % (trial % 2 ? 2048 : 1u << 30));
    }
    const StaticModel m = Model(w);
    uint32_t sum = 0;
    for (size_t i = 0; i < w.size(); ++i) {
      EXPECT_EQ(m.cum[i], sum);
      sum += m.freq[i];
      bool all_zero = true;
      for (uint32_t x : w) all_zero = all_zero && x == 0;
      EXPECT_EQ(m.freq[i] > 0, w[i] > 0 || all_zero) << "symbol " << i;
    }
    EXPECT_EQ(sum, kScale);
    for (size_t i = w.size(); i < kMaxSymbols; ++i) EXPECT_EQ(m.cum[i], kCumPad);
  }
}

// Symbols from several models, interleaved with raw bits, as the codec writes them.
TEST(EntropyCoder, RoundTripsSymbolsAndRawBits) {
  std::minstd_rand rng(7);
  const std::vector<StaticModel> models = {
      Model({1}),                           // one symbol: 4096 of 4096, costs nothing
      Model({1, 0, 0, 0}),                  // the same with unused symbols around it
      Model({1u << 20, 1, 1, 1}),           // symbols of frequency 1
      Model({5, 0, 7, 0, 0, 3}),            // gaps
      Model(std::vector<uint32_t>(16, 9)),  // uniform over the most symbols
      Model({0, 0}),                        // no weights: uniform
  };
  for (int trial = 0; trial < 200; ++trial) {
    const size_t count = trial == 0 ? 0 : rng() % 3000;
    std::vector<std::pair<int, int>> symbols;   // model, symbol
    std::vector<std::pair<uint64_t, int>> raw;  // bits, count
    RansEncoder enc;
    std::vector<uint8_t> coded, raw_bytes;
    BitWriter bits(&raw_bytes);
    for (size_t i = 0; i < count; ++i) {
      const int mi = static_cast<int>(rng() % models.size());
      int s;
      do s = static_cast<int>(rng() % kMaxSymbols);
      while (models[mi].cum[s] == kCumPad || models[mi].freq[s] == 0);
      symbols.push_back({mi, s});
      enc.Put(models[mi], s);
      const int n = static_cast<int>(rng() % 33);
      const uint64_t v = (uint64_t{rng()} << 31 | rng()) & ((uint64_t{1} << n) - 1);
      raw.push_back({v, n});
      bits.Write(v, n);
    }
    enc.Finish(&coded);
    bits.Flush();
    // Both states are stored (4 bytes each), and nothing at all without symbols.
    EXPECT_EQ(coded.empty(), count == 0);
    EXPECT_TRUE(count == 0 || coded.size() >= 4 * kRansStates);
    RansDecoder dec(coded.data(), coded.size());
    BitReader reader(raw_bytes.data(), raw_bytes.size());
    for (size_t i = 0; i < count; ++i) {
      ASSERT_EQ(dec.Decode(models[symbols[i].first]), symbols[i].second) << "symbol " << i;
      ASSERT_EQ(reader.Read(raw[i].second), raw[i].first) << "raw bits " << i;
    }
  }
}

// Truncated or random streams decode to some symbols of the model, never outside the buffer
// (AddressSanitizer checks the reads in CI).
TEST(EntropyCoder, DamagedStreamsStayInsideTheirBuffers) {
  std::minstd_rand rng(11);
  const StaticModel m = Model({40, 3, 0, 1, 9});
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<uint8_t> bytes(rng() % 12);
    for (uint8_t& b : bytes) b = static_cast<uint8_t>(rng());
    RansDecoder dec(bytes.data(), bytes.size());
    BitReader reader(bytes.data(), bytes.size());
    for (int i = 0; i < 100; ++i) {
      const int s = dec.Decode(m);
      ASSERT_TRUE(s >= 0 && s < 5 && m.freq[s] > 0) << s;
      reader.Read(static_cast<int>(rng() % 33));
    }
  }
}

}  // namespace
}  // namespace mocapdb::runtime::codec
