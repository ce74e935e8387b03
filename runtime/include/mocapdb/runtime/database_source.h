#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "mocapdb/runtime/status.h"

namespace mocapdb::runtime {

// Where a database's bytes come from: a file, memory the engine already holds (an asset loaded
// from its pak files, a mapped file), or the engine's own file system. A Database reads its
// index when it opens and clip data and format records on demand, from every thread that uses
// it, so Read must be safe to call from many threads at once. Every byte read is checked
// against the database's hashes before use, so a source needs no checks of its own.
class DatabaseSource {
 public:
  virtual ~DatabaseSource() = default;
  // What error messages call the database (a path, or a name the caller chose).
  virtual const std::string& name() const = 0;
  virtual uint64_t size() const = 0;
  // Exactly `count` bytes at `offset` into `out`; the caller keeps the range within size().
  virtual Status Read(uint64_t offset, uint64_t count, uint8_t* out) const = 0;
  // The same range where the source already holds it in memory that stays valid and unchanged
  // while the source lives, else empty (the default): the database then decodes a clip straight
  // from it, without a copy (it still checks its hash first).
  virtual std::span<const uint8_t> View(uint64_t offset, uint64_t count) const {
    (void)offset, (void)count;
    return {};
  }
};

// A regular file (a UTF-8 path), read with pread, on Windows ReadFile at an offset (no file
// position, so reads from threads do not interfere); the file is closed with the source.
Status OpenFileSource(const std::string& path, std::unique_ptr<DatabaseSource>* out);

// Bytes the caller keeps alive and unchanged while the database is open. They are not copied:
// opening copies the index out of them, and clips are decoded from them in place (View).
std::unique_ptr<DatabaseSource> MemorySource(std::span<const uint8_t> bytes, std::string name);

}  // namespace mocapdb::runtime
