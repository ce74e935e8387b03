// A blob written on one machine decodes to the same bits on another: the committed blob
// (tests/data/codec/portable.blob, encoded from the clip below on x86-64) is decoded here, which on
// 64-bit ARM (scripts/test_aarch64.sh) runs the portable paths of the decoder, and this build's
// encoding of the same clip is compared with it, so a bake gives the same bytes on both.
// After a deliberate change of the bitstream or of the encoder's choices, write it again with
// `MOCAPDB_WRITE_CODEC_BLOB=tests/data/codec/portable.blob build/tests/runtime_tests
// --gtest_filter='CodecPortability.*'`
// and say why in the commit.

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include "mocapdb/runtime/clip_codec.h"
#include "test_data.h"

namespace mocapdb::runtime {
namespace {

// Every number system and predictor kind in a few channels, from integer arithmetic and single
// IEEE divisions only (no libm, no random distributions: the same floats on every machine).
std::vector<float> PortableClip(uint32_t frames, int channels) {
  std::vector<float> v(size_t(frames) * size_t(channels));
  uint32_t lcg = 12345;
  const auto next = [&] { return lcg = lcg * 1664525u + 1013904223u; };
  for (uint32_t t = 0; t < frames; ++t) {
    float* f = &v[size_t(t) * size_t(channels)];
    const int32_t ti = int32_t(t);
    f[0] = float(30000 + 7 * ti * ti - 300 * ti + int32_t(next() % 50)) / 1000.0f;  // fixed(3)
    f[1] = 12.5f;                                                                   // constant
    const uint32_t bits = next();
    std::memcpy(&f[2], &bits, 4);  // any float: NaN payloads, infinities, denormals
    f[3] = float(ti % 7 - 3) * 0.25f;
    f[4] = float(int32_t(next() % 2001) - 1000 + 20 * ti) / 32767.0f;  // normalized integers
    f[5] = t % 3 == 0 ? -0.0f : float(int32_t(next() % 100000) - 50000) * 1e-3f;
    f[6] = float(int32_t(123456 + 31 * ti)) / 10.0f + f[0];  // follows channel 0 (its parent)
    f[7] = f[6] * 0.5f + float(ti) / 8.0f;                   // and its sibling
  }
  return v;
}

ChannelLinks PortableLinks(int channels) {
  ChannelLinks links;
  for (int c = 0; c < channels; ++c) {
    links.parent.push_back(c >= 6 ? c - 6 : -1);
    links.sibling.push_back(c == 7 ? 6 : -1);
  }
  return links;
}

TEST(CodecPortability, ACommittedBlobDecodesToTheSameBitsAndIsWhatThisBuildWrites) {
  constexpr uint32_t kFrames = 95;  // several restart blocks and a partial last one
  constexpr int kChannels = 8;
  const std::vector<float> values = PortableClip(kFrames, kChannels);
  std::vector<uint8_t> encoded;
  ASSERT_TRUE(EncodeClipValues(values, kFrames, PortableLinks(kChannels), {}, &encoded).ok());
  if (const char* out = std::getenv("MOCAPDB_WRITE_CODEC_BLOB")) {
    std::ofstream(out, std::ios::binary)
        .write(reinterpret_cast<const char*>(encoded.data()), std::streamsize(encoded.size()));
    GTEST_SKIP() << "wrote " << encoded.size() << " bytes to " << out;
  }
  std::ifstream in(testing::TestData("codec/portable.blob"), std::ios::binary);
  ASSERT_TRUE(in.good()) << testing::TestData("codec/portable.blob");
  const std::vector<uint8_t> committed{std::istreambuf_iterator<char>(in), {}};

  std::vector<float> decoded;
  CodecInfo info;
  const Status s = DecodeClipValues(committed, &decoded, &info);
  ASSERT_TRUE(s.ok()) << s.message();
  ASSERT_EQ(decoded.size(), values.size());
  EXPECT_EQ(std::memcmp(decoded.data(), values.data(), values.size() * sizeof(float)), 0);
  // A window of it through the job an engine streams with, into its own buffer.
  const uint32_t first = 37, count = 21;
  std::vector<float> window(size_t(count) * kChannels);
  std::vector<uint8_t> scratch(info.scratch_bytes);
  ASSERT_TRUE((DecodeFramesJob{committed, first, count, window, scratch}.Run().ok()));
  EXPECT_EQ(
      std::memcmp(window.data(), &values[size_t(first) * kChannels], window.size() * sizeof(float)),
      0);
  // This build writes the same bytes.
  EXPECT_EQ(encoded, committed) << "this build encodes the clip in " << encoded.size()
                                << " bytes, the committed blob has " << committed.size();
}

}  // namespace
}  // namespace mocapdb::runtime
