// libFuzzer target: the clip codec. Odd first byte: the rest is a compressed blob (its hash fixed
// up, so the decoder itself is reached) and any frame window decodes or fails, never reading
// outside the blob. Even first byte: the rest is float32 values (any bits: NaN payloads, -0,
// denormals) that must encode and decode bit for bit, whole and by window.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include "mocapdb/runtime/clip_codec.h"
#include "mocapdb/runtime/database_format.h"  // Hash64: XXH3-64, the blob's hash too

namespace {

using namespace mocapdb::runtime;  // NOLINT

void DecodeBlob(std::vector<uint8_t> blob) {
  if (blob.size() >= 8) {
    const uint64_t h = dbformat::Hash64(std::span(blob).first(blob.size() - 8));
    std::memcpy(blob.data() + blob.size() - 8, &h, 8);
  }
  CodecInfo info;
  if (!ReadCodecInfo(blob, &info).ok()) return;
  const uint32_t F = info.frame_count, C = info.channel_count;
  std::vector<uint8_t> scratch(info.scratch_bytes);
  // Bounded windows: a blob may claim millions of frames.
  const uint32_t first = F > 0 ? uint32_t(blob.size() * 2654435761u % F) : 0;
  for (uint32_t begin : {0u, first}) {
    const uint32_t count =
        std::min<uint32_t>(F - begin, std::max<uint32_t>(1, (1u << 20) / std::max(C, 1u)));
    std::vector<float> out(size_t(count) * C);
    for (const bool lead_only : {false, true}) {
      const DecodeFramesJob job{blob, begin, std::min(count, F - begin), out, scratch, lead_only};
      (void)job.Run();  // an error or values; the sanitizers watch the memory
    }
  }
  if (uint64_t{F} * C <= (1u << 20)) {
    std::vector<float> values;
    std::vector<ValueDecimal> decimals;
    (void)DecodeClipDecimals(blob, &values, &decimals);
  }
}

// Decimals of the values with one more digit than their shortest ("%.6f" of doubles), where
// that still reads as the value: `digit` is the one appended.
std::vector<ValueDecimal> LongerDecimals(const std::vector<float>& values, int digit) {
  std::vector<ValueDecimal> out;
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isnormal(values[i])) continue;
    char text[64];
    const auto r =
        std::to_chars(text, text + sizeof(text), values[i], std::chars_format::scientific);
    ValueDecimal d{i, 0, 0, text[0] == '-'};
    const char* p = text + d.negative;
    int decimals = 0;
    for (bool point = false; p < r.ptr && *p != 'e'; ++p) {
      if (*p == '.') {
        point = true;
      } else {
        d.digits = d.digits * 10 + (*p - '0');
        decimals += point;
      }
    }
    int exp = 0;
    std::from_chars(p + 1 + (p[1] == '+'), r.ptr, exp);
    d.digits = d.digits * 10 + digit;
    d.exp = exp - decimals - 1;
    const int n = std::snprintf(text, sizeof(text), "%s%llde%d", d.negative ? "-" : "",
                                static_cast<long long>(d.digits), d.exp);
    float back = 0;
    if (std::from_chars(text, text + n, back).ec == std::errc() &&
        std::memcmp(&back, &values[i], 4) == 0) {
      out.push_back(d);
    }
  }
  return out;
}

void RoundTrip(const uint8_t* data, size_t size) {
  if (size < 4) return;
  const uint32_t C = 1 + data[0] % 12;
  CodecOptions options;
  options.mode = data[1] & 1 ? CodecMode::kPaper : CodecMode::kBest;
  options.cluster_frames = 1 + (data[1] >> 1) % 16;
  options.restart_clusters = 1 + (data[1] >> 5) % 4;
  ChannelLinks links;
  for (uint32_t c = 0; c < C; ++c) {
    const uint8_t b = data[2 + c % 2];
    links.parent.push_back(c == 0 || (b >> c % 8 & 1) ? -1 : int32_t((b + c) % c));
    links.sibling.push_back(c == 0 ? -1 : int32_t(c - 1));
    links.lead.push_back(data[3] >> c % 8 &
                         1);  // the split a reader asked for, closed by the codec
  }
  data += 4;
  size -= 4;
  const uint32_t F = uint32_t(size / 4 / C);
  if (F == 0) return;
  std::vector<float> values(size_t(F) * C);
  std::memcpy(values.data(), data, values.size() * 4);
  std::vector<uint8_t> blob;
  if (!EncodeClipValues(values, F, links, options, &blob).ok()) __builtin_trap();  // any floats
  std::vector<float> back;
  CodecInfo info;
  if (!DecodeClipValues(blob, &back, &info).ok() || !SameBits(values, back)) __builtin_trap();
  std::vector<uint8_t> scratch(info.scratch_bytes);
  const uint32_t a = uint32_t(size % F), n = std::min<uint32_t>(F - a, 1 + data[0] % 40);
  std::vector<float> window(size_t(n) * C);
  if (!DecodeFramesJob{blob, a, n, window, scratch}.Run().ok() ||
      !SameBits(window, std::span<const float>(values).subspan(size_t(a) * C, window.size()))) {
    __builtin_trap();
  }
  // The text's decimals: every one the encoder says it carried comes back, nothing else.
  const std::vector<ValueDecimal> decimals = LongerDecimals(values, 1 + data[0] % 9);
  std::vector<uint64_t> carried;
  std::vector<ValueDecimal> decoded;
  if (!EncodeClipValues(values, F, links, options, &blob, nullptr, decimals, &carried).ok() ||
      !DecodeClipDecimals(blob, &back, &decoded).ok() || !SameBits(values, back) ||
      decoded.size() != carried.size()) {
    __builtin_trap();
  }
  for (size_t i = 0, j = 0; i < decoded.size(); ++i) {
    while (j < decimals.size() && decimals[j].value < carried[i]) ++j;
    if (decoded[i].value != carried[i] || j == decimals.size() ||
        decoded[i].digits != decimals[j].digits || decoded[i].exp != decimals[j].exp ||
        decoded[i].negative != decimals[j].negative) {
      __builtin_trap();
    }
  }
  if (!EncodeClipValues(values, F, links, options, &blob).ok()) __builtin_trap();
  // Lead only: at least the channels asked for are the source's.
  std::fill(window.begin(), window.end(), 0.0f);
  if (!DecodeFramesJob{blob, a, n, window, scratch, true}.Run().ok()) __builtin_trap();
  for (uint32_t f = 0; f < n; ++f) {
    for (uint32_t c = 0; c < C; ++c) {
      const size_t i = size_t(f) * C + c;
      if (links.lead[c] && std::memcmp(&window[i], &values[size_t(a) * C + i], 4) != 0) {
        __builtin_trap();
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  if (data[0] & 1) {
    DecodeBlob(std::vector<uint8_t>(data + 1, data + size));
  } else {
    RoundTrip(data + 1, size - 1);
  }
  return 0;
}
