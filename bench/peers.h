// The comparison compressors, each behind the same two calls.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace mocapdb::bench {

// Byte compressors for the BVH text.
enum class TextCodec { kXz9, kZstd19, kBzip2_9 };
std::vector<uint8_t> CompressText(TextCodec codec, const std::string& text);
std::string DecompressText(TextCodec codec, const std::vector<uint8_t>& packed, size_t size);

// Float compressors for one clip's float32 channels, given channel-major (one series after
// another), which is how fpzip and zfp do best (1D per channel).
enum class FloatCodec { kFpzip1D, kZfpReversible1D, kBloscZstd, kBloscLz4 };
std::vector<uint8_t> CompressFloats(FloatCodec codec, std::span<const float> channel_major,
                                    uint32_t frames, uint32_t channels);
bool DecompressFloats(FloatCodec codec, const std::vector<uint8_t>& packed, uint32_t frames,
                      uint32_t channels, std::span<float> channel_major);

}  // namespace mocapdb::bench
