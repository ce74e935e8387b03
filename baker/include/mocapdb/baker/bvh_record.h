// A BVH clip's record in a database (FREC): its format record (importers::SerializeBvhFormat),
// packed where that keeps text. A format record is a few bytes when the motion lines follow one
// number format, but text that does not (numbers with more digits than the codec carries, as
// numpy's "%.18e" or Python's str() of doubles write them; a layout that varies) is kept in it,
// verbatim or as exceptions, and is then packed: exceptions that are the format's printing of a
// double near their float become integer codes given the float (importers::BvhDigitCode), and
// the rest is compressed with zstd against the clip's values as its number format prints them,
// whose leading digits that text shares (docs/database.md).
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "mocapdb/importers/bvh.h"
#include "mocapdb/runtime/status.h"

namespace mocapdb::baker {

// `format`'s record as a database stores it: packed where that is smaller, else
// SerializeBvhFormat(format).record. `values` and `channels` are the clip's.
runtime::Status PackBvhRecord(const importers::BvhFormat& format, std::span<const float> values,
                              uint32_t channels, std::vector<uint8_t>* stored);

// True for a packed record (its first byte; a format record starts with its version, 1 to 3).
bool IsPackedBvhRecord(std::span<const uint8_t> stored);

// The format back from a packed record and its header template, given the clip's values
// (decoded: the codec is lossless); a damaged record or other values are an error (the record
// has checksums), never more memory than its size, which is checked against the limit first.
runtime::Status UnpackBvhRecord(std::span<const uint8_t> stored, std::string_view header_template,
                                std::span<const float> values, uint32_t channels,
                                importers::BvhFormat* format);

}  // namespace mocapdb::baker
