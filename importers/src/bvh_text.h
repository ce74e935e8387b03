// Internal to the BVH reader and writer: number parsing, and the motion-line layout they share.
#pragma once

#include <span>
#include <string>
#include <string_view>

#include "mocapdb/importers/bvh.h"
#include "mocapdb/runtime/clip_codec.h"

namespace mocapdb::importers {

// Room for any number FormatBvhNumber or FormatBvhDecimal writes.
constexpr size_t kNumberBuffer = 96;

// True if FormatBvhNumber(value, number) would print exactly `token` (which parsed to value).
bool TokenMatches(std::string_view token, float value, BvhNumberFormat number, char* buffer);

// The decimal a token spells ("-92.4693984" -> -924693984e-7), if the number format lays that
// decimal out as exactly this token (so that the decimal alone gives the token back), with no
// trailing zeros in its digits.
bool TokenDecimal(std::string_view token, BvhNumberFormat number, runtime::ValueDecimal* out);
// The token `number` lays a decimal out as, without rounding it (exact_float aside, which is
// about floats); 0 where the format would have to round (more digits than it prints).
size_t FormatBvhDecimal(const runtime::ValueDecimal& decimal, BvhNumberFormat number, char* buffer);

// printf of a double's own value as `number` prints it (repr: its shortest decimal), with the
// format's flags; 0 if it does not fit the buffer.
size_t FormatBvhDouble(double value, BvhNumberFormat number, char* buffer);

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
