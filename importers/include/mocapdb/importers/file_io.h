#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "mocapdb/runtime/status.h"

namespace mocapdb::importers {

// Reads a whole file; fails with a clear message if it is missing, unreadable or larger than
// max_bytes (so a wrong path to a huge file cannot exhaust memory).
runtime::Status ReadFile(const std::string& path, uint64_t max_bytes, std::string* out);

// Writes to "<path>.tmp-<pid>" in the same folder, flushes it to disk, then renames it over
// path: readers see the old file or the new one, never a half-written one, and a failed write
// removes its temporary file.
runtime::Status WriteFileAtomic(const std::string& path, std::string_view bytes);

}  // namespace mocapdb::importers
