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

// The files, each compressed (zstd), in a record: an error for an unsafe name or a file over
// the limits.
runtime::Status MakeSourceRecord(std::span<const SourceFile> files, std::vector<uint8_t>* record);
// The files back; a damaged record (or one naming an unsafe path) is an error, never more
// memory than its sizes, which are checked against the limits first.
runtime::Status ReadSourceRecord(std::span<const uint8_t> record, std::vector<SourceFile>* files);

}  // namespace mocapdb::baker
