// zstd frames compressed against a prefix (motion that a database holds anyway): what the glTF
// source records and the packed BVH records are made of. Internal to the baker.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mocapdb/runtime/status.h"

namespace mocapdb::baker {

// One frame of `bytes` with its content size and a checksum (a wrong prefix is caught), at
// `level`, compressed against `prefix` (may be empty). `what` names the caller in errors.
runtime::Status ZstdCompress(std::string_view bytes, std::string_view prefix, int level,
                             const std::string& what, std::vector<uint8_t>* out);

// True if `frame` is exactly one zstd frame that says it holds `size` bytes: what a reader checks
// before it builds a prefix or allocates for the content.
bool ZstdFrameHolds(std::span<const uint8_t> frame, uint64_t size);

// The frame's content, if ZstdFrameHolds(frame, size) (checked before allocating) and it
// decodes against `prefix` with a matching checksum; false otherwise.
bool ZstdDecompress(std::span<const uint8_t> frame, std::string_view prefix, uint64_t size,
                    std::string* out);

}  // namespace mocapdb::baker
