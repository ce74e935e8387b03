#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "mocapdb/runtime/clip.h"
#include "mocapdb/runtime/status.h"

namespace mocapdb::runtime {

// Lossless clip codec (docs/codec.md). A compressed clip is one self-contained blob: tag, version,
// per-channel number systems, a restart-point index and the coded blocks, closed by a hash that
// ReadCodecInfo checks before anything is decoded.
enum class CodecMode : uint8_t {
  kBest = 0,   // predictors chosen per cluster and channel by coded cost
  kPaper = 1,  // the paper's Alpha Parallelogram Predictor only (Wang et al. 2011, eq. 5)
};

// Input limits of a compressed clip (docs/limits.md): larger clips are refused by the encoder,
// and blobs claiming more by the decoder.
struct CodecLimits {
  static constexpr uint32_t kMaxChannels = 1u << 16;
  static constexpr uint32_t kMaxFrames = 10'000'000;
};

struct CodecOptions {
  CodecMode mode = CodecMode::kBest;
  int cluster_frames = 10;   // t: frames sharing one predictor choice (the paper's cluster)
  int restart_clusters = 2;  // clusters between restart points (random access granularity)
  // Ablation switches for the best mode (each measured in the benchmark's ablation table).
  bool decimal_values = true;      // code decimal steps instead of float32 bits where exact
  bool time_predictors = true;     // previous value and linear extrapolation
  bool parent_predictors = true;   // alpha * parent delta (APP) and its combination with time
  bool sibling_predictors = true;  // alpha * delta of the joint's previous channel

  // Both sizes positive and a restart block under 65536 frames (the blob's 16-bit field), for
  // any ints (the product taken without overflow): what the encoder and a database's
  // parameters must satisfy.
  bool sizes_valid() const {
    return cluster_frames >= 1 && restart_clusters >= 1 &&
           int64_t{cluster_frames} * restart_clusters <= 65535;
  }
  uint32_t block_frames() const { return uint32_t(cluster_frames) * uint32_t(restart_clusters); }
};

// What a blob holds, read from its header after its hash is checked.
struct CodecInfo {
  uint32_t frame_count = 0;
  uint32_t channel_count = 0;
  uint32_t block_frames = 0;  // frames between restart points
  uint32_t block_count = 0;
  CodecMode mode = CodecMode::kBest;
  size_t scratch_bytes = 0;  // what DecodeFramesJob needs as scratch
};

// The joint hierarchy as the codec sees it: for each channel, the channel of the same type on
// the parent joint (APP's p), and the joint's previous channel (the sibling), or -1.
struct ChannelLinks {
  std::vector<int32_t> parent;
  std::vector<int32_t> sibling;
  // Per channel, nonzero for a channel that readers want without the others (the ones a
  // search's features read: FeatureChannels). These and every channel their predictions read
  // are coded first in each block, so that DecodeFramesJob::lead_only stops after them. Empty:
  // no split (every channel is lead).
  std::vector<uint8_t> lead;
  static ChannelLinks FromSkeleton(const Skeleton& skeleton);
};

// Where the bytes of a blob went (bits are summed over the clip), for tools and benchmarks.
struct CodecStats {
  size_t header_bytes = 0;         // fixed header, channel table, block index, hash
  size_t entropy_coded_bytes = 0;  // residual and restart lengths, predictor-change flags
  uint64_t mantissa_bits = 0;      // raw residual bits below the leading one
  uint64_t restart_bits = 0;       // raw bits of the first frame of each block
  uint64_t choice_bits = 0;        // raw predictor ids (and the paper's alpha indices)
  uint32_t constant_channels = 0, float_channels = 0, general_channels = 0, fixed_channels = 0,
           normalized_channels = 0;
  uint32_t shared_length_channels = 0;  // varying channels coding lengths with the clip's model
  void Add(const CodecStats& o);
};

// The decimal a value was written as, digits * 10^exp (negative: with a minus sign, "-0" too),
// where its text has more digits than its float32 keeps: "%.6f" of a double such as
// "123.456789" reads as the float 123.45679, whose own shortest decimal is that. The value is the
// float nearest the decimal.
struct ValueDecimal {
  uint64_t value = 0;  // frame * channel_count + channel
  int64_t digits = 0;  // at most 18 decimal digits
  int32_t exp = 0;
  bool negative = false;
  bool operator==(const ValueDecimal&) const = default;
};

// Compresses frame-major values (frame_count x links.parent.size()). Deterministic: the same
// input and options give the same bytes.
//
// `decimals` (sorted by value, optional): the source text's decimals where it has more digits
// than the floats. A channel coded in decimal steps then codes those decimals instead of the
// floats' shortest ones (the same cost: its steps are as fine either way), so the blob holds the
// text's digits too and DecodeClipDecimals gives them back (a constant channel with such digits
// is coded as varying). A channel whose decimals fit no decimal system (more than 12 decimals, 18
// digits) is coded without them. `carried`
// (optional) receives the values whose decimals the blob holds, sorted: the given ones on
// decimal-coded channels that differ from the float's shortest decimal (the others need
// nothing). A decimal that does not read back as its value is an error.
Status EncodeClipValues(std::span<const float> values, uint32_t frame_count,
                        const ChannelLinks& links, const CodecOptions& options,
                        std::vector<uint8_t>* blob, CodecStats* stats = nullptr,
                        std::span<const ValueDecimal> decimals = {},
                        std::vector<uint64_t>* carried = nullptr);
// `lead`: ChannelLinks::lead (empty: no split).
Status EncodeClip(const Clip& clip, const CodecOptions& options, std::vector<uint8_t>* blob,
                  CodecStats* stats = nullptr, std::span<const uint8_t> lead = {},
                  std::span<const ValueDecimal> decimals = {},
                  std::vector<uint64_t>* carried = nullptr);

// Checks tag, version, sizes and hash, and reads the header.
Status ReadCodecInfo(std::span<const uint8_t> blob, CodecInfo* info);

// Decodes frames [first_frame, first_frame + frame_count) into output (frame-major,
// frame_count * channel_count floats), starting from the restart point before first_frame.
// Allocates nothing: scratch must hold CodecInfo::scratch_bytes. Any number of jobs may run on
// one blob at once, each with its own scratch. The scratch keeps the channel table the last job
// parsed: the next job on a blob with the same table (compared byte for byte) skips parsing it,
// so a player keeps one scratch per clip it streams; leave the scratch to the decoder between
// jobs. The blob must have passed ReadCodecInfo; a damaged blob gives an error or wrong values,
// never an out-of-bounds access.
struct DecodeFramesJob {
  std::span<const uint8_t> blob;
  uint32_t first_frame = 0;
  uint32_t frame_count = 0;
  std::span<float> output;
  std::span<uint8_t> scratch;
  // Only the lead channels (ChannelLinks::lead, with the channels their predictions read) and
  // the constant channels are written; the other channels of output keep what they held. The
  // other channels' data is not even read, so this costs about their share less. A blob without
  // a split decodes whole.
  bool lead_only = false;
  Status Run() const;
};

// Convenience: validates and decodes a whole blob into values (allocates; lead_only as in
// DecodeFramesJob, the other channels 0).
Status DecodeClipValues(std::span<const uint8_t> blob, std::vector<float>* values,
                        CodecInfo* info = nullptr, bool lead_only = false);

// Validates and decodes a whole blob, and gives back the decimals it carries (EncodeClipValues'
// `decimals`, those it reported as carried), sorted by value, with no trailing zeros in `digits`
// (a zero has exp 0). A tool's path (re-export), not a player's: it allocates.
Status DecodeClipDecimals(std::span<const uint8_t> blob, std::vector<float>* values,
                          std::vector<ValueDecimal>* decimals);

}  // namespace mocapdb::runtime
