// A BVH clip's record in a database (FREC): its format record (importers::SerializeBvhFormat),
// packed where that keeps text. A format record is a few bytes when the motion lines follow one
// number format, but text that does not (numbers with more digits than the codec carries, as
// numpy's "%.18e" or Python's str() of doubles write them; a layout that varies) is kept in it,
// verbatim or as exceptions, and is then packed: zstd, compressed against the clip's values as
// its number format prints them, whose leading digits that text shares (docs/database.md).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "mocapdb/importers/bvh.h"
#include "mocapdb/runtime/status.h"

namespace mocapdb::baker {

// `record` as a database stores it: packed where that is smaller, else unchanged. `values` and
// `channels` are the clip's, `number` the format's number format.
runtime::Status PackBvhRecord(std::span<const uint8_t> record, importers::BvhNumberFormat number,
                              std::span<const float> values, uint32_t channels,
                              std::vector<uint8_t>* stored);

// True for a packed record (its first byte; a format record starts with its version, 1 to 3).
bool IsPackedBvhRecord(std::span<const uint8_t> stored);

// The format record back from a packed one, given the clip's values (decoded: the codec is
// lossless); a damaged record or other values are an error (the frame has a checksum), never
// more memory than its size, which is checked against the limit first.
runtime::Status UnpackBvhRecord(std::span<const uint8_t> stored, std::span<const float> values,
                                uint32_t channels, std::vector<uint8_t>* record);

}  // namespace mocapdb::baker
