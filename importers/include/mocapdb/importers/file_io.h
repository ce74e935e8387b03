#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mocapdb/runtime/status.h"

namespace mocapdb::importers {

// Reads a whole file; fails with a clear message if it is missing, unreadable or larger than
// max_bytes (so a wrong path to a huge file cannot exhaust memory).
runtime::Status ReadFile(const std::string& path, uint64_t max_bytes, std::string* out);

// Writes to "<path>.tmp-<pid>" in the same folder, flushes it to disk, then renames it over
// path (and flushes the folder): readers see the old file or the new one, never a half-written
// one, even if the process is killed; a failed write removes its temporary file. A killed
// writer's temporary file is removed by the next write to the same path. A symbolic link at
// path is followed (its target is replaced, the link stays); a path that is a folder, a device, a
// FIFO or a socket is refused.
runtime::Status WriteFileAtomic(const std::string& path, std::string_view bytes);
// The same for a file given as pieces in order (a database's sections and each clip's data):
// written one after the other, never joined in memory.
runtime::Status WriteFileAtomic(const std::string& path, std::span<const std::string_view> pieces);

// Files written as one set (what `mocapdb extract` writes): each is written to its temporary
// file and flushed as it comes, and only Commit renames them all into place, so that an error
// midway leaves the folder as it was. Destroyed without a Commit, it removes its temporaries.
// Unlike WriteFileAtomic it replaces a symbolic link by the file instead of following it, so
// that names from a database never write outside their folder through a link found there.
// (Commit's renames can still fail midway, on a folder that stops being writable: the files
// renamed before stay.)
class FileSetWriter {
 public:
  FileSetWriter() = default;
  FileSetWriter(const FileSetWriter&) = delete;
  FileSetWriter& operator=(const FileSetWriter&) = delete;
  ~FileSetWriter();
  runtime::Status Add(const std::string& path, std::string_view bytes);
  runtime::Status Commit();
  size_t size() const { return files_.size(); }

 private:
  struct File {
    std::string path, temporary;
  };
  std::vector<File> files_;
};

// Removes "<path>.tmp-<pid>" files left by writers that no longer run (killed mid-write). Files
// of live processes are kept (a pid reused since is taken for alive: the file then waits for a
// later write).
void RemoveStaleTemporaries(const std::string& path);

}  // namespace mocapdb::importers
