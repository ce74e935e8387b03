// The bytes of a glTF source kept beside its clips, so that `mocapdb extract` gives the files
// back byte for byte (docs/database.md, "Source records"): the file itself, then the external
// buffers it names. BVH sources need none of this: their format records and the codec's decimals
// rebuild them (importers::BvhFormat).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mocapdb/runtime/clip.h"
#include "mocapdb/runtime/status.h"

namespace mocapdb::baker {

struct SourceFile {
  std::string name;  // relative to the folder extract writes to: the file's name, a buffer's uri
  std::string bytes;
};

// Limits of a record (docs/limits.md): what the reader accepts before it allocates.
struct SourceRecordLimits {
  static constexpr uint32_t kMaxFiles = 256;
  static constexpr uint32_t kMaxNameBytes = 4096;
  static constexpr uint64_t kMaxFileBytes = uint64_t{1} << 30;
};

// A name that stays below the folder it is written to: relative, '/'-separated, no empty, "."
// or ".." component, no backslash, colon or NUL (a record names files that extract writes).
bool IsSafeRelativeName(std::string_view name);

// The padded, standard-alphabet base64 of `bytes` (RFC 4648): the form of a data URI that a
// record stores decoded (any other is kept as text).
std::string Base64(std::string_view bytes);

// The files, each compressed (zstd), in a record: an error for an unsafe name or a file over
// the limits. `motion` is the file's clips in the database's order, which the database holds
// anyway: each file is compressed against them (a zstd prefix of their channel groups, frame
// after frame, as float bytes), so that the keyframes a glTF file repeats cost next to nothing.
// A JSON file's base64 data URIs are stored decoded where they re-encode exactly (else the prefix
// is the motion as base64 text at each byte alignment).
runtime::Status MakeSourceRecord(std::span<const SourceFile> files,
                                 std::span<const runtime::Clip* const> motion,
                                 std::vector<uint8_t>* record);
// The files back, given the same clips (decoded: the codec is lossless); a damaged record (or
// one naming an unsafe path), or other clips, are an error (each file's frame has a checksum),
// never more memory than its sizes, which are checked against the limits first.
runtime::Status ReadSourceRecord(std::span<const uint8_t> record,
                                 std::span<const runtime::Clip* const> motion,
                                 std::vector<SourceFile>* files);

}  // namespace mocapdb::baker
