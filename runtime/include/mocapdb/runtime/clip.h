#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mocapdb/runtime/skeleton.h"

namespace mocapdb::runtime {

struct Label {
  std::string key;
  std::string value;
  bool operator==(const Label&) const = default;
};

// The value of the label with this key, or nullptr (clips and database clips alike).
const std::string* FindLabel(std::span<const Label> labels, std::string_view key);

// A motion clip: a skeleton and a frames x channels matrix of float32 values.
//
// Values are frame-major (values[frame * channel_count + channel]): a frame is one contiguous row,
// which is what forward kinematics, pose sampling and BVH text read and write, and a frame range
// [a, b) is one contiguous span, so a streaming decoder can write it straight into the caller's
// buffer. The codec reads per-channel time series with a stride of channel_count.
struct Clip {
  std::string name;
  std::string source_path;
  Skeleton skeleton;
  double frame_time = 1.0 / 30.0;  // seconds between frames
  int32_t frame_count = 0;
  std::vector<float> values;
  std::vector<Label> labels;

  int channel_count() const { return skeleton.channel_count(); }
  std::span<const float> frame(int f) const {
    return std::span<const float>(values).subspan(static_cast<size_t>(f) * channel_count(),
                                                  channel_count());
  }
  std::span<float> frame(int f) {
    return std::span<float>(values).subspan(static_cast<size_t>(f) * channel_count(),
                                            channel_count());
  }
  double fps() const { return frame_time > 0 ? 1.0 / frame_time : 0.0; }
  // Time of the last frame: a clip of n frames spans (n - 1) frame times.
  double duration() const { return frame_count > 1 ? (frame_count - 1) * frame_time : 0.0; }

  // Value of a label, or nullptr.
  const std::string* FindLabel(std::string_view key) const;
  // Sets (replacing) or adds a label.
  void SetLabel(std::string_view key, std::string_view value);

  // Skeleton valid, values sized frame_count x channel_count, frame time positive and finite.
  Status Validate() const;
};

// True if both hold the same float32 bit patterns (so -0 differs from 0 and NaN payloads count),
// the definition of "lossless" everywhere in mocapdb. Safe on empty spans.
bool SameBits(std::span<const float> a, std::span<const float> b);

}  // namespace mocapdb::runtime
