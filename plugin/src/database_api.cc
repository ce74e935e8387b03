// Opening and closing databases (from a path, from memory, or through the engine's reader), and
// what an open one reports about its memory and I/O.

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <string>

#include "mocapdb/runtime/database_source.h"
#include "plugin_internal.h"

using namespace mocapdb::plugin;  // NOLINT: the plugin's internal namespace

namespace {

// The engine's reader as a database source; a failed read is an I/O error.
class ReaderSource final : public rt::DatabaseSource {
 public:
  explicit ReaderSource(const mocapdb_reader& reader) : reader_(reader) {}
  ~ReaderSource() override {
    if (reader_.release != nullptr) reader_.release(reader_.user);
  }
  ReaderSource(const ReaderSource&) = delete;
  ReaderSource& operator=(const ReaderSource&) = delete;

  const std::string& name() const override { return name_; }
  uint64_t size() const override { return reader_.size; }
  rt::Status Read(uint64_t offset, uint64_t count, uint8_t* out) const override {
    if (const int code = reader_.read(reader_.user, offset, count, out); code != 0) {
      return rt::Status::IoError(name_ + ": read of " + std::to_string(count) +
                                 " bytes at offset " + std::to_string(offset) +
                                 " failed (the reader returned " + std::to_string(code) + ")");
    }
    return rt::Status::Ok();
  }

 private:
  mocapdb_reader reader_{};
  std::string name_ = "reader";
};

mocapdb_status Open(std::unique_ptr<rt::DatabaseSource> source, const mocapdb_open_options* options,
                    mocapdb_database** database) {
  rt::Database::Options o;
  if (options != nullptr && options->cache_bytes != 0) o.cache_bytes = options->cache_bytes;
  auto d = std::make_unique<mocapdb_database>();
  if (rt::Status s = rt::Database::Open(std::move(source), o, &d->db); !s.ok()) {
    return RuntimeFailure(s);
  }
  for (const rt::DatabaseClip& c : d->db->clips()) {
    d->labels.emplace_back();
    for (const rt::Label& l : c.labels)
      d->labels.back().push_back({l.key.c_str(), l.value.c_str()});
  }
  *database = d.release();
  return MOCAPDB_OK;
}

}  // namespace

mocapdb_status mocapdb_open(const char* path, const mocapdb_open_options* options,
                            mocapdb_database** database) {
  return Guard([&] {
    MOCAPDB_REQUIRE(path != nullptr && database != nullptr, "open: path or database is null");
    *database = nullptr;
    std::unique_ptr<rt::DatabaseSource> file;
    if (rt::Status s = rt::OpenFileSource(path, &file); !s.ok()) {
      return RuntimeFailure(s);  // I/O: the file cannot be opened
    }
    return Open(std::move(file), options, database);
  });
}

mocapdb_status mocapdb_open_memory(const void* data, size_t size,
                                   const mocapdb_open_options* options,
                                   mocapdb_database** database) {
  return Guard([&] {
    MOCAPDB_REQUIRE(database != nullptr && (data != nullptr || size == 0),
                    "open_memory: data or database is null");
    *database = nullptr;
    const std::span<const uint8_t> bytes(static_cast<const uint8_t*>(data), size);
    return Open(rt::MemorySource(bytes, "memory"), options, database);
  });
}

mocapdb_status mocapdb_open_reader(const mocapdb_reader* reader,
                                   const mocapdb_open_options* options,
                                   mocapdb_database** database) {
  return Guard([&] {
    // Whatever happens from here, the reader is released exactly once.
    std::unique_ptr<ReaderSource> source;
    if (reader != nullptr) source = std::make_unique<ReaderSource>(*reader);
    MOCAPDB_REQUIRE(reader != nullptr && database != nullptr,
                    "open_reader: reader or database is null");
    *database = nullptr;
    MOCAPDB_REQUIRE(reader->read != nullptr, "open_reader: the reader has no read function");
    return Open(std::move(source), options, database);
  });
}

mocapdb_status mocapdb_close(mocapdb_database* database) {
  return Guard([&] {
    MOCAPDB_REQUIRE(database != nullptr, "close: database is null");
    delete database;
    return MOCAPDB_OK;
  });
}

mocapdb_status mocapdb_get_stats(const mocapdb_database* database, mocapdb_database_stats* stats) {
  return Guard([&] {
    MOCAPDB_REQUIRE(database != nullptr && stats != nullptr,
                    "get_stats: database or stats is null");
    MOCAPDB_REQUIRE(stats->struct_size >= offsetof(mocapdb_database_stats, reads),
                    "get_stats: struct_size is too small");
    const rt::Database::Stats s = database->db->stats();
    mocapdb_database_stats out{};
    out.struct_size = stats->struct_size;
    out.reads = s.reads;
    out.bytes_read = s.bytes_read;
    out.decodes = s.decodes;
    out.values_decoded = s.values_decoded;
    out.cache_hits = s.cache_hits;
    out.evictions = s.evictions;
    out.cache_bytes = s.cache_bytes;
    out.cache_entries = s.cache_entries;
    out.cache_budget = s.cache_budget;
    out.scratch_bytes = s.scratch_bytes;
    {
      std::lock_guard<std::mutex> lock(database->mutex);
      out.feature_bytes = database->features != nullptr ? database->features->bytes() : 0;
    }
    // A caller built against an older header has a shorter struct: only what fits is written.
    std::memcpy(stats, &out, std::min<size_t>(stats->struct_size, sizeof out));
    return MOCAPDB_OK;
  });
}

mocapdb_status mocapdb_trim_cache(mocapdb_database* database, size_t max_bytes) {
  return Guard([&] {
    MOCAPDB_REQUIRE(database != nullptr, "trim_cache: database is null");
    database->db->TrimCache(max_bytes);
    return MOCAPDB_OK;
  });
}
