// Internal to the BVH reader and writer: number parsing, and the motion-line layout they share.
#pragma once

#include <span>
#include <string>
#include <string_view>

#include "mocapdb/importers/bvh.h"

namespace mocapdb::importers {

// Parses one BVH number as a correctly rounded float32: finite values only, a leading '+'
// allowed, underflow rounds to a signed zero. The message names the token, not the position.
Status ParseBvhFloat(std::string_view token, float* out);

// Appends one frame line's content (prefix, values, suffix; no line end). first_index is the
// index of frame[0] in the clip; *next_exception walks format.exceptions across calls.
void AppendFrameLine(std::span<const float> frame, uint64_t first_index, const BvhFormat& format,
                     size_t* next_exception, std::string* out);

// Fills the motion-line fields of `format` so that the frame lines of `clip` printed with them
// reproduce `motion` (the text after the header) exactly; sets motion_verbatim otherwise.
void DetectMotionLayout(std::string_view motion, const Clip& clip, BvhFormat* format);

}  // namespace mocapdb::importers
