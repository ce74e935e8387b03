#include "mocapdb/runtime/clip.h"

#include <cmath>
#include <cstring>

namespace mocapdb::runtime {

const std::string* FindLabel(std::span<const Label> labels, std::string_view key) {
  for (const Label& label : labels) {
    if (label.key == key) return &label.value;
  }
  return nullptr;
}

const std::string* Clip::FindLabel(std::string_view key) const {
  return runtime::FindLabel(labels, key);
}

void Clip::SetLabel(std::string_view key, std::string_view value) {
  for (Label& label : labels) {
    if (label.key == key) {
      label.value = value;
      return;
    }
  }
  labels.push_back({std::string(key), std::string(value)});
}

Status Clip::Validate() const {
  if (Status s = skeleton.Validate(); !s.ok()) return s.Prefixed("clip '" + name + "'");
  if (frame_count < 0) return Status::Error("clip '" + name + "': negative frame count");
  if (!(std::isfinite(frame_time) && frame_time > 0)) {
    return Status::Error("clip '" + name + "': frame time must be positive and finite");
  }
  if (values.size() != static_cast<size_t>(frame_count) * channel_count()) {
    return Status::Error("clip '" + name + "': " + std::to_string(values.size()) + " values for " +
                         std::to_string(frame_count) + " frames x " +
                         std::to_string(channel_count()) + " channels");
  }
  return Status::Ok();
}

bool SameBits(std::span<const float> a, std::span<const float> b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size_bytes()) == 0);
}

}  // namespace mocapdb::runtime
