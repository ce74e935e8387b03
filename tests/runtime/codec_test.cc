#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "mocapdb/runtime/clip_codec.h"
#include "mocapdb/runtime/database_format.h"  // Hash64, the blob's hash too

namespace mocapdb::runtime {
namespace {

// A chain of joints with Euler channels, so parent and sibling predictors have links.
ChannelLinks ChainLinks(int channels) {
  ChannelLinks links;
  for (int c = 0; c < channels; ++c) {
    links.parent.push_back(c >= 3 ? c - 3 : -1);
    links.sibling.push_back(c % 3 != 0 ? c - 1 : -1);
  }
  return links;
}

void ExpectBitExact(const std::vector<float>& values, uint32_t frames, int channels,
                    const CodecOptions& options = {}) {
  std::vector<uint8_t> blob;
  const ChannelLinks links = ChainLinks(channels);
  ASSERT_TRUE(EncodeClipValues(values, frames, links, options, &blob).ok());
  std::vector<float> back;
  CodecInfo info;
  const Status s = DecodeClipValues(blob, &back, &info);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(info.frame_count, frames);
  EXPECT_EQ(info.channel_count, uint32_t(channels));
  ASSERT_EQ(back.size(), values.size());
  for (size_t i = 0; i < values.size(); ++i) {
    ASSERT_EQ(std::memcmp(&back[i], &values[i], 4), 0)
        << "value " << i << ": " << values[i] << " decoded as " << back[i];
  }
}

float Bits(uint32_t u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

uint32_t GetLE32(const std::vector<uint8_t>& bytes, size_t at) {
  uint32_t v;
  std::memcpy(&v, bytes.data() + at, 4);
  return v;
}

TEST(Codec, RandomFloatBitsIncludingNanPayloads) {
  std::mt19937 rng(7);
  const uint32_t frames = 57;
  const int channels = 9;
  std::vector<float> values(frames * channels);
  for (float& v : values)
    v = Bits(static_cast<uint32_t>(rng()));  // any 32-bit pattern: NaNs, infinities, denormals
  ExpectBitExact(values, frames, channels);
  ExpectBitExact(values, frames, channels, {CodecMode::kPaper});
}

TEST(Codec, SpecialValuesAndMixedChannels) {
  const uint32_t frames = 40;
  const int channels = 12;
  std::vector<float> values(frames * channels);
  const float specials[] = {0.0f,
                            -0.0f,
                            std::numeric_limits<float>::infinity(),
                            -std::numeric_limits<float>::infinity(),
                            std::numeric_limits<float>::quiet_NaN(),
                            Bits(0x7FC12345),
                            Bits(0xFFA00001),
                            std::numeric_limits<float>::denorm_min(),
                            -std::numeric_limits<float>::denorm_min(),
                            1e-40f,
                            std::numeric_limits<float>::max(),
                            -std::numeric_limits<float>::max()};
  for (uint32_t f = 0; f < frames; ++f) {
    for (int c = 0; c < channels; ++c) {
      float& v = values[f * channels + c];
      switch (c) {
        case 0:
          v = specials[f % 12];
          break;  // every special value
        case 1:
          v = 5.0f;
          break;  // constant
        case 2:
          v = f % 7 == 0 ? 1.0f : 0.0f;
          break;  // near-constant
        case 3:
          v = static_cast<float>(f) * 1e-30f;
          break;  // tiny magnitudes
        case 4:
          v = static_cast<float>(f) * 1e30f;
          break;  // huge magnitudes
        case 5:
          v = f == 0 ? -0.0f : 0.0f;
          break;  // signed zeros
        case 6:
          v = std::sin(0.1f * static_cast<float>(f)) * 90.0f;
          break;  // smooth, full precision
        case 7:
          v = std::round(std::sin(0.1f * static_cast<float>(f)) * 900000.0f) / 10000.0f;
          break;  // 4 decimals
        default:
          v = float(c) * 0.5f + float(f % 3);
      }
    }
  }
  ExpectBitExact(values, frames, channels);
  ExpectBitExact(values, frames, channels, {CodecMode::kPaper});
  CodecOptions float_only;
  float_only.decimal_values = false;
  ExpectBitExact(values, frames, channels, float_only);
}

TEST(Codec, DecimalFormatChangingMidClip) {
  // A channel printed with 4 decimals for half the clip, then 6 significant digits.
  const uint32_t frames = 100;
  std::vector<float> values(frames * 3);
  for (uint32_t f = 0; f < frames; ++f) {
    const double x = 37.0 * std::sin(0.05 * f) + 0.001 * f;
    char text[32];
    std::snprintf(text, sizeof(text), f < 50 ? "%.4f" : "%.6g", x);
    values[f * 3] = std::strtof(text, nullptr);
    std::snprintf(text, sizeof(text), "%.2f", x * 3);
    values[f * 3 + 1] = std::strtof(text, nullptr);
    values[f * 3 + 2] = float(x);
  }
  ExpectBitExact(values, frames, 3);
}

TEST(Codec, ValuesCrossingDecadesZeroAndBinades) {
  // Time predictions run on indices inside a class (one decimal exponent and sign, one binade)
  // and on values across classes: smooth channels that cross them in both directions.
  const uint32_t frames = 240;
  const double starts[] = {0.0999, 9.995, 99.97, -0.3, 0.9, 1e-5};
  const double speeds[] = {1e-6, 1e-4, 2e-3, 3e-3, 2e-3, 1e-7};
  const char* formats[] = {"%.6g", "%.6g", "%.6g", "%.4f", "float", "%.6g"};
  const int channels = 6;
  std::vector<float> values(size_t{frames} * channels);
  for (uint32_t f = 0; f < frames; ++f) {
    for (int c = 0; c < channels; ++c) {
      // Up, then back down across the same boundary, with a wobble.
      const double x = starts[c] + speeds[c] * (f < frames / 2 ? double(f) : double(frames - f)) +
                       0.1 * speeds[c] * std::sin(0.7 * f);
      char text[32];
      std::snprintf(text, sizeof(text), std::strcmp(formats[c], "float") == 0 ? "%.9g" : formats[c],
                    x);
      values[size_t{f} * channels + c] = std::strtof(text, nullptr);
    }
  }
  ExpectBitExact(values, frames, channels);
  CodecOptions paper;
  paper.mode = CodecMode::kPaper;
  ExpectBitExact(values, frames, channels, paper);
}

TEST(Codec, RefusesOtherFormatVersions) {
  std::vector<float> values(30);
  for (size_t i = 0; i < values.size(); ++i) values[i] = float(i) * 0.5f;
  std::vector<uint8_t> blob;
  ASSERT_TRUE(EncodeClipValues(values, 10, ChainLinks(3), {}, &blob).ok());
  blob[4] = 5, blob[5] = 0;  // version 5: no lead channels, an older build's
  const uint64_t h = dbformat::Hash64(std::span(blob).first(blob.size() - 8));
  std::memcpy(blob.data() + blob.size() - 8, &h, 8);
  CodecInfo info;
  const Status s = ReadCodecInfo(blob, &info);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("format version 5, this build reads versions 6 to 7"),
            std::string::npos)
      << s.message();
}

TEST(Codec, OneFrameZeroFramesAndTinyBlocks) {
  ExpectBitExact({1.5f, -2.25f, 3.0f}, 1, 3);
  ExpectBitExact({}, 0, 3);
  ExpectBitExact({}, 3, 0);  // frames without channels: nothing to write into (found by fuzzing)
  std::vector<float> values;
  for (int i = 0; i < 7 * 6; ++i) values.push_back(std::sin(float(i)) * 100);
  CodecOptions tiny;
  tiny.cluster_frames = 1;
  tiny.restart_clusters = 1;  // every frame a restart point
  ExpectBitExact(values, 7, 6, tiny);
  CodecOptions big;
  big.cluster_frames = 64;
  big.restart_clusters = 100;
  ExpectBitExact(values, 7, 6, big);
}

TEST(Codec, DecimalValuesCompressBetterThanFloatBits) {
  // 6 significant digits, like the Bandai files: coding decimal steps must pay.
  const uint32_t frames = 300;
  const int channels = 6;
  std::vector<float> values(frames * channels);
  for (uint32_t f = 0; f < frames; ++f) {
    for (int c = 0; c < channels; ++c) {
      char text[32];
      std::snprintf(text, sizeof(text), "%.6g",
                    40.0 * std::sin(0.03 * f + c) + 0.01 * std::cos(1.7 * f));
      values[f * channels + c] = std::strtof(text, nullptr);
    }
  }
  std::vector<uint8_t> decimal, floats;
  CodecOptions no_decimal;
  no_decimal.decimal_values = false;
  ASSERT_TRUE(EncodeClipValues(values, frames, ChainLinks(channels), {}, &decimal).ok());
  ASSERT_TRUE(EncodeClipValues(values, frames, ChainLinks(channels), no_decimal, &floats).ok());
  EXPECT_LT(decimal.size() * 10, floats.size() * 9) << decimal.size() << " vs " << floats.size();
  ExpectBitExact(values, frames, channels);
}

// glTF's normalized integers (gltfpack writes rotations as 16-bit ones): float(k) / N coded in
// steps of 1/N, bitstream version 7; a clip without them stays version 6.
TEST(Codec, NormalizedIntegersCodeInTheirSteps) {
  const uint32_t frames = 300;
  const int channels = 6;
  const float divisors[channels] = {32767, 32767, 32767, 65535, 127, 255};
  std::vector<float> values(frames * channels);
  for (uint32_t f = 0; f < frames; ++f) {
    for (int c = 0; c < channels; ++c) {
      const double x = c == 5 ? 0.5 + 0.5 * std::sin(0.05 * f) : std::sin(0.02 * f + c);
      // As the importer converts an integer (never -0, which nearbyint would give).
      values[f * channels + c] = float(std::lround(x * divisors[c])) / divisors[c];
    }
  }
  values[17 * channels + 0] = -1.0f;  // the ends of the range
  values[18 * channels + 1] = 1.0f;
  std::vector<uint8_t> blob;
  CodecStats stats;
  ASSERT_TRUE(EncodeClipValues(values, frames, ChainLinks(channels), {}, &blob, &stats).ok());
  EXPECT_EQ(stats.normalized_channels, uint32_t(channels));
  EXPECT_EQ(blob[4] | blob[5] << 8, 7);
  ExpectBitExact(values, frames, channels);
  // One value a float ulp off its step in every channel: float bits, at twice the size.
  std::vector<float> off = values;
  for (int c = 0; c < channels; ++c)
    off[100 * channels + c] = std::nextafter(off[100 * channels + c], 2.0f);
  std::vector<uint8_t> float_blob;
  CodecStats float_stats;
  ASSERT_TRUE(
      EncodeClipValues(off, frames, ChainLinks(channels), {}, &float_blob, &float_stats).ok());
  EXPECT_EQ(float_stats.normalized_channels, 0u);
  EXPECT_EQ(float_blob[4] | float_blob[5] << 8, 6);
  EXPECT_LT(blob.size() * 2, float_blob.size()) << blob.size() << " vs " << float_blob.size();
  ExpectBitExact(off, frames, channels);
  // -0 is no integer's quotient: that channel is not normalized, and still exact.
  std::vector<float> negative_zero = values;
  negative_zero[50 * channels + 2] = -0.0f;
  ASSERT_TRUE(
      EncodeClipValues(negative_zero, frames, ChainLinks(channels), {}, &float_blob, &stats).ok());
  EXPECT_EQ(stats.normalized_channels, uint32_t(channels - 1));
  ExpectBitExact(negative_zero, frames, channels);
  // A version 6 blob cannot hold the normalized system: refused, not misread.
  blob[4] = 6;
  const uint64_t h = dbformat::Hash64(std::span(blob).first(blob.size() - 8));
  std::memcpy(blob.data() + blob.size() - 8, &h, 8);
  std::vector<float> back;
  CodecInfo info;
  const Status s = DecodeClipValues(blob, &back, &info);
  EXPECT_NE(s.message().find("channel table entry 0"), std::string::npos) << s.message();
}

TEST(Codec, ConstantChannelsCostNextToNothing) {
  const uint32_t frames = 1000;
  std::vector<float> constant(frames * 20, 7.25f);
  std::vector<uint8_t> blob;
  CodecStats stats;
  ASSERT_TRUE(EncodeClipValues(constant, frames, ChainLinks(20), {}, &blob, &stats).ok());
  EXPECT_EQ(stats.constant_channels, 20u);
  EXPECT_LT(blob.size(), 20u * 6 + 1000);  // a few bytes per channel plus the block index
}

TEST(Codec, ConstantsFromDecimalTextTakeFewerBytes) {
  // The same number of constant channels: short decimals (as BVH offsets are written) cost less
  // than values that need their float bits; odd values keep their exact bits either way.
  const std::vector<float> decimal = {0.0f,     15.7357f, -0.406207f, 1.87007e-05f,
                                      93.3139f, -2.5f,    1e-30f,     123456.0f};
  const std::vector<float> odd = {-0.0f, Bits(0x7FC01234u), -INFINITY,         Bits(0x00000003u),
                                  3e38f, 0.1f + 1e-8f,      Bits(0x3F812345u), 1.0f / 3.0f};
  const uint32_t frames = 12;
  std::vector<uint8_t> blobs[2];
  for (int k = 0; k < 2; ++k) {
    const std::vector<float>& row = k == 0 ? decimal : odd;
    const int channels = static_cast<int>(row.size());
    std::vector<float> values;
    for (uint32_t f = 0; f < frames; ++f) values.insert(values.end(), row.begin(), row.end());
    ExpectBitExact(values, frames, channels);
    CodecStats stats;
    ASSERT_TRUE(EncodeClipValues(values, frames, ChainLinks(channels), {}, &blobs[k], &stats).ok());
    EXPECT_EQ(stats.constant_channels, row.size());
  }
  EXPECT_LE(blobs[0].size() + decimal.size(), blobs[1].size())
      << blobs[0].size() << " vs " << blobs[1].size();
}

TEST(Codec, ChannelsOfOneScaleShareTheClipsLengthModel) {
  // Noise of one scale on every channel: one stored distribution serves them all.
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 1.0);
  const uint32_t frames = 200;
  const int channels = 24;
  std::vector<float> values(frames * channels);
  for (uint32_t f = 0; f < frames; ++f) {
    for (int c = 0; c < channels; ++c) {
      char text[32];
      std::snprintf(text, sizeof(text), "%.4f", 10.0 * std::sin(0.01 * f + c) + noise(rng));
      values[f * channels + c] = std::strtof(text, nullptr);
    }
  }
  std::vector<uint8_t> blob;
  CodecStats stats;
  ASSERT_TRUE(EncodeClipValues(values, frames, ChainLinks(channels), {}, &blob, &stats).ok());
  EXPECT_GE(stats.shared_length_channels, 20u);
  EXPECT_LE(stats.shared_length_channels, uint32_t(channels));
  ExpectBitExact(values, frames, channels);
}

TEST(Codec, RestartValuesFarFromTheTypicalResidual) {
  // Restart residuals far above the channel's median length (jumps at every block start) and far
  // below it (a channel back at its frame-0 value at each restart): both need the escape.
  const uint32_t frames = 200;
  std::vector<float> values;
  for (uint32_t f = 0; f < frames; ++f) {
    const float noise = float((f * 7919u) % 13u) * 0.125f;
    values.push_back(float(f / 10) * 1e5f + noise);                     // jumps between clusters
    values.push_back(f % 10 == 0 ? 1000.0f : 1000.0f + noise * 64.0f);  // back to frame 0
  }
  for (int clusters : {1, 2, 3}) {
    CodecOptions options;
    options.restart_clusters = clusters;
    ExpectBitExact(values, frames, 2, options);
    ExpectBitExact(values, frames, 2, {CodecMode::kPaper, 10, clusters});
  }
}

TEST(Codec, BlockIndexWidthFollowsTheDataSize) {
  // Offsets in 2 bytes while the coded data fits 64 KB, in 4 beyond; byte 7 of the header.
  std::mt19937 rng(5);
  for (uint32_t frames : {40u, 4000u}) {
    const int channels = 8;
    std::vector<float> values(frames * channels);
    for (float& v : values) v = Bits(static_cast<uint32_t>(rng()));
    std::vector<uint8_t> blob;
    ASSERT_TRUE(EncodeClipValues(values, frames, ChainLinks(channels), {}, &blob).ok());
    EXPECT_EQ(blob[7], frames == 40u ? 2 : 4) << blob.size();
    CodecInfo info;
    ASSERT_TRUE(ReadCodecInfo(blob, &info).ok());
    std::vector<uint8_t> scratch(info.scratch_bytes);
    const uint32_t first = frames - 31;
    std::vector<float> window(size_t{25} * channels);
    ASSERT_TRUE((DecodeFramesJob{blob, first, 25, window, scratch}.Run().ok()));
    EXPECT_EQ(std::memcmp(window.data(), &values[size_t{first} * channels], window.size() * 4), 0);
  }
}

TEST(Codec, EncodingIsDeterministic) {
  std::vector<float> values;
  for (int i = 0; i < 50 * 9; ++i) values.push_back(std::cos(float(i) * 0.3f) * 12.5f);
  std::vector<uint8_t> a, b;
  ASSERT_TRUE(EncodeClipValues(values, 50, ChainLinks(9), {}, &a).ok());
  ASSERT_TRUE(EncodeClipValues(values, 50, ChainLinks(9), {}, &b).ok());
  EXPECT_EQ(a, b);
}

class CodecRandomAccess : public ::testing::Test {
 protected:
  void SetUp() override {
    for (uint32_t f = 0; f < frames_; ++f) {
      for (int c = 0; c < channels_; ++c) {
        char text[32];
        std::snprintf(text, sizeof(text), "%.6g", 50.0 * std::sin(0.02 * f * (c + 1)) + c);
        values_.push_back(std::strtof(text, nullptr));
      }
    }
    ASSERT_TRUE(EncodeClipValues(values_, frames_, ChainLinks(channels_), {}, &blob_).ok());
    ASSERT_TRUE(ReadCodecInfo(blob_, &info_).ok());
  }
  const uint32_t frames_ = 233;
  const int channels_ = 12;
  std::vector<float> values_;
  std::vector<uint8_t> blob_;
  CodecInfo info_;
};

TEST_F(CodecRandomAccess, EveryRangeMatchesTheSource) {
  std::vector<uint8_t> scratch(info_.scratch_bytes);
  std::vector<float> out(values_.size());
  for (uint32_t first = 0; first < frames_; first += 7) {
    for (uint32_t count : {1u, 2u, 19u, 20u, 21u, 30u, 95u}) {
      count = std::min(count, frames_ - first);
      const DecodeFramesJob job{blob_, first, count, out, scratch};
      ASSERT_TRUE(job.Run().ok());
      ASSERT_EQ(std::memcmp(out.data(), &values_[first * channels_], count * channels_ * 4), 0)
          << first << "+" << count;
    }
  }
}

// The scratch keeps the channel table it parsed last; it must be parsed again for any other
// table: another clip, or the same buffer rewritten in place.
TEST_F(CodecRandomAccess, ScratchParsesAgainForAnotherTable) {
  std::vector<float> other = values_;
  for (float& v : other) v = -2.0f * v + 1.0f;
  std::vector<uint8_t> blob_b;
  ASSERT_TRUE(EncodeClipValues(other, frames_, ChainLinks(channels_), {}, &blob_b).ok());
  CodecInfo info_b;
  ASSERT_TRUE(ReadCodecInfo(blob_b, &info_b).ok());
  std::vector<uint8_t> scratch(std::max(info_.scratch_bytes, info_b.scratch_bytes));
  std::vector<float> out(size_t{30} * channels_);
  const auto expect_window = [&](const std::vector<uint8_t>& blob, const std::vector<float>& src) {
    ASSERT_TRUE((DecodeFramesJob{blob, 50, 30, out, scratch}).Run().ok());
    ASSERT_EQ(std::memcmp(out.data(), &src[50 * channels_], out.size() * 4), 0);
  };
  expect_window(blob_, values_);
  expect_window(blob_b, other);
  expect_window(blob_, values_);

  // The channel table (docs/codec.md) starts after the 28-byte header with the clip-wide models:
  // a byte, then two weight lists. Then channel 0 (varying, no links, so its tag says "the same
  // links as before": none) and its frame-0 index. Change that index in place: the same buffer,
  // size and channel count, another table.
  size_t at = 28 + 1;
  for (int list = 0; list < 2; ++list) {
    const int range = blob_[at], lo = range & 15, hi = range >> 4;
    at += 1 + (range == 15 ? 1 : size_t(hi - lo + 3) / 2);
  }
  ASSERT_EQ(blob_[at] & 0x43, 0x40 | 2) << "channel 0: general decimal, links as before";
  std::vector<uint8_t> edited = blob_;
  expect_window(edited, values_);
  edited[at + 1] ^= 0x02;
  std::vector<float> cached(out.size()), fresh(out.size());
  ASSERT_TRUE((DecodeFramesJob{edited, 50, 30, cached, scratch}).Run().ok());
  std::vector<uint8_t> new_scratch(scratch.size());
  ASSERT_TRUE((DecodeFramesJob{edited, 50, 30, fresh, new_scratch}).Run().ok());
  EXPECT_EQ(std::memcmp(cached.data(), fresh.data(), fresh.size() * 4), 0);
  EXPECT_NE(std::memcmp(fresh.data(), &values_[50 * channels_], fresh.size() * 4), 0);
}

TEST_F(CodecRandomAccess, RejectsBadRangesAndSmallBuffers) {
  std::vector<uint8_t> scratch(info_.scratch_bytes);
  std::vector<float> out(values_.size());
  EXPECT_FALSE((DecodeFramesJob{blob_, frames_ - 1, 2, out, scratch}).Run().ok());
  EXPECT_FALSE((DecodeFramesJob{blob_, frames_ + 1, 0, out, scratch}).Run().ok());
  std::vector<float> small(channels_ * 2 - 1);
  EXPECT_FALSE((DecodeFramesJob{blob_, 0, 2, small, scratch}).Run().ok());
  std::vector<uint8_t> tiny(info_.scratch_bytes - 1);
  EXPECT_FALSE((DecodeFramesJob{blob_, 0, 2, out, tiny}).Run().ok());
}

TEST_F(CodecRandomAccess, DamagedBlobsFailTheHashOrDecodeSafely) {
  std::vector<float> out;
  size_t failures = 0;
  for (size_t pos = 0; pos < blob_.size(); pos += 3) {
    std::vector<uint8_t> bad = blob_;
    bad[pos] ^= 0x5A;
    failures += !DecodeClipValues(bad, &out).ok();
    // Without the hash check the decoder must still stay in bounds (ASan/valgrind catch it).
    CodecInfo info;
    std::vector<uint8_t> scratch(info_.scratch_bytes * 2);
    std::vector<float> buffer(values_.size());
    (void)(DecodeFramesJob{bad, 0, frames_, buffer, scratch}).Run();
    (void)info;
  }
  EXPECT_EQ(failures, (blob_.size() + 2) / 3);  // every flip is detected
  for (size_t len : {size_t{0}, size_t{10}, blob_.size() / 2, blob_.size() - 1}) {
    EXPECT_FALSE(DecodeClipValues(std::span(blob_).first(len), &out).ok()) << len;
  }
}

// The lead channels (ChannelLinks::lead) and the channels their predictions read come first in
// each block: a lead-only job writes exactly those and the constants, never reads the others'
// data, and a whole decode is unchanged.
TEST(Codec, LeadChannelsDecodeAlone) {
  const int channels = 12;  // four joints of three channels (ChainLinks)
  const uint32_t frames = 157;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> noise(-0.5, 0.5);
  std::vector<float> values;
  for (uint32_t f = 0; f < frames; ++f) {
    for (int c = 0; c < channels; ++c) {
      char text[32];
      std::snprintf(text, sizeof(text), "%.6g", 40.0 * std::sin(0.03 * f * (c + 1)) + noise(rng));
      values.push_back(c == 10 ? 7.5f : std::strtof(text, nullptr));
    }
  }
  ChannelLinks links = ChainLinks(channels);
  links.lead.assign(channels, 0);
  links.lead[7] = 1;
  // 7 reads its sibling 6 and its parent 4; 6 reads 3; 4 reads 3 and 1; 3 reads 0; 1 reads 0.
  const std::vector<int> expected_lead = {0, 1, 3, 4, 6, 7};
  std::vector<uint8_t> blob, plain;
  ASSERT_TRUE(EncodeClipValues(values, frames, links, {}, &blob).ok());
  ASSERT_TRUE(EncodeClipValues(values, frames, ChainLinks(channels), {}, &plain).ok());
  EXPECT_LE(blob.size(), plain.size() + 8);  // a few bytes of runs in the channel table
  std::vector<float> back;
  CodecInfo info;
  ASSERT_TRUE(DecodeClipValues(blob, &back, &info).ok());
  EXPECT_TRUE(SameBits(back, values));

  const float sentinel = Bits(0x7FC0BEEFu);
  std::vector<uint8_t> scratch(info.scratch_bytes);
  const auto expect_lead_only = [&](const std::vector<uint8_t>& b, uint32_t first, uint32_t count) {
    std::vector<float> out(size_t{count} * channels, sentinel);
    const Status s = DecodeFramesJob{b, first, count, out, scratch, true}.Run();
    ASSERT_TRUE(s.ok()) << s.message();
    for (uint32_t f = 0; f < count; ++f) {
      for (int c = 0; c < channels; ++c) {
        const bool written = c == 10 || std::find(expected_lead.begin(), expected_lead.end(), c) !=
                                            expected_lead.end();
        const float want = written ? values[size_t{first + f} * channels + c] : sentinel;
        ASSERT_EQ(std::memcmp(&out[size_t{f} * channels + c], &want, 4), 0)
            << "frame " << first + f << " channel " << c << " of " << first << "+" << count;
      }
    }
  };
  expect_lead_only(blob, 0, frames);
  for (uint32_t first : {0u, 5u, 20u, 33u, 150u}) {
    for (uint32_t count : {1u, 19u, 20u, 41u})
      expect_lead_only(blob, first, std::min(count, frames - first));
  }

  // The last data byte (before the hash) holds the last block's raw bits of channel 11, the last
  // channel coded: damaged, it changes a whole decode but not a lead-only one.
  std::vector<uint8_t> damaged = blob;
  damaged[damaged.size() - 9] ^= 0xFF;
  expect_lead_only(damaged, 0, frames);
  std::vector<float> whole(values.size());
  const Status s = DecodeFramesJob{damaged, 0, frames, whole, scratch}.Run();
  EXPECT_TRUE(!s.ok() || !SameBits(whole, values));

  // The runs end the channel table: lead 0-1, not 2, lead 3-4, not 5, lead 6-7 (the constant 10
  // joins the trailing run). Moved so that 7 stays lead and its parent 4 does not: damaged.
  const uint32_t table_end = 28 + GetLE32(blob, 24);
  const std::vector<uint8_t> runs(blob.begin() + table_end - 6, blob.begin() + table_end);
  ASSERT_EQ(runs, (std::vector<uint8_t>{5, 2, 1, 2, 1, 2}));
  std::vector<uint8_t> moved = blob;
  moved[table_end - 3] = 1, moved[table_end - 2] = 2;  // lead 3, not 4-5
  const uint64_t h = dbformat::Hash64(std::span(moved).first(moved.size() - 8));
  std::memcpy(moved.data() + moved.size() - 8, &h, 8);
  const Status bad = DecodeClipValues(moved, &back);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("lead channel 7 links to channel 4 outside the lead"),
            std::string::npos)
      << bad.message();
}

TEST(Codec, RejectsBadInput) {
  std::vector<uint8_t> blob;
  std::vector<float> values(10, 1.0f);
  EXPECT_FALSE(EncodeClipValues(values, 3, ChainLinks(3), {}, &blob).ok());  // 10 != 9
  ChannelLinks forward = ChainLinks(2);
  forward.parent[0] = 1;  // a link to a later channel
  EXPECT_FALSE(EncodeClipValues(std::span(values).first(4), 2, forward, {}, &blob).ok());
  CodecOptions zero;
  zero.cluster_frames = 0;
  EXPECT_FALSE(EncodeClipValues(std::span(values).first(9), 3, ChainLinks(3), zero, &blob).ok());
}

TEST(Codec, LinksFollowTheSkeleton) {
  Skeleton sk;
  const ChannelType root[] = {ChannelType::kTranslationX, ChannelType::kTranslationY,
                              ChannelType::kTranslationZ, ChannelType::kRotationZ,
                              ChannelType::kRotationX,    ChannelType::kRotationY};
  const ChannelType child[] = {ChannelType::kRotationZ, ChannelType::kRotationX};
  sk.AddJoint("root", -1, Eigen::Vector3f::Zero(), root);
  sk.AddJoint("child", 0, Eigen::Vector3f::Zero(), child);
  const ChannelLinks links = ChannelLinks::FromSkeleton(sk);
  EXPECT_EQ(links.parent, (std::vector<int32_t>{-1, -1, -1, -1, -1, -1, 3, 4}));
  EXPECT_EQ(links.sibling, (std::vector<int32_t>{-1, 0, 1, -1, 3, 4, -1, 6}));
}

// docs/limits.md: the codec's limits, at the limit and one past.
TEST(CodecLimits, ChannelsAtAndPastTheLimit) {
  const uint32_t at = CodecLimits::kMaxChannels;
  std::vector<float> values(2 * size_t(at));
  for (size_t i = 0; i < values.size(); ++i) values[i] = float(i % 97) * 0.5f;
  ExpectBitExact(values, 2, int(at));
  values.resize(2 * size_t(at + 1));
  std::vector<uint8_t> blob;
  const Status s = EncodeClipValues(values, 2, ChainLinks(int(at + 1)), {}, &blob);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("over the limits"), std::string::npos) << s.message();
}

TEST(CodecLimits, FramesAtAndPastTheLimit) {
  const uint32_t at = CodecLimits::kMaxFrames;
  std::vector<float> values(at);
  for (uint32_t f = 0; f < at; ++f) values[f] = float(f % 1000) * 0.25f;
  ExpectBitExact(values, at, 1);
  values.push_back(0.0f);
  std::vector<uint8_t> blob;
  EXPECT_FALSE(EncodeClipValues(values, at + 1, ChainLinks(1), {}, &blob).ok());
}

}  // namespace
}  // namespace mocapdb::runtime
