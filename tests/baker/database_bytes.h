// What the baker's tests share: temporary paths, whole files as bytes, and edits of a database's
// bytes that keep its hashes valid (so that a test reaches the check it means to reach).
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "mocapdb/importers/file_io.h"
#include "mocapdb/runtime/database_format.h"

namespace mocapdb::testing {

inline std::string Temp(const std::string& name) { return ::testing::TempDir() + "/" + name; }

inline std::string Bytes(const std::string& path) {
  std::string s;
  EXPECT_TRUE(importers::ReadFile(path, 1u << 30, &s).ok()) << path;
  return s;
}

// BVH text with its motion values scaled in double precision and printed with "%.6f", as a
// program that keeps doubles writes them (Blender's exporter): above 16 such a token has more
// digits than its float keeps. The scale makes more values large.
inline std::string DoublePrinted(const std::string& source, double scale) {
  const size_t motion = source.find('\n', source.find("Frame Time:")) + 1;
  std::string text = source.substr(0, motion);
  for (size_t p = motion; p < source.size();) {
    size_t end = source.find('\n', p);
    if (end == std::string::npos) end = source.size();
    const std::string line = source.substr(p, end - p);
    const char* at = line.c_str();
    char* next = nullptr;
    std::string out;
    for (double v = std::strtod(at, &next); next != at; v = std::strtod(at, &next)) {
      char token[64];
      std::snprintf(token, sizeof(token), "%s%.6f", out.empty() ? "" : " ", v * scale);
      out += token;
      at = next;
    }
    text += out + "\n";
    p = end + 1;
  }
  return text;
}

// A plain overwrite (no fsync): the flip tests write thousands of variants.
inline void Overwrite(const std::string& path, const std::string& bytes) {
  FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  ASSERT_EQ(std::fwrite(bytes.data(), 1, bytes.size(), f), bytes.size());
  std::fclose(f);
}

// Rewrites the header's hash (over the header before it and the section table).
inline void FixHeaderHash(std::string* db) {
  namespace fmt = runtime::dbformat;
  uint32_t count;
  std::memcpy(&count, db->data() + 8, 4);
  const std::string covered =
      db->substr(0, 24) + db->substr(fmt::kHeaderBytes, count * fmt::kSectionEntryBytes);
  const uint64_t header =
      fmt::Hash64({reinterpret_cast<const uint8_t*>(covered.data()), covered.size()});
  std::memcpy(&(*db)[24], &header, 8);
}

// Rewrites the hash of the section at table entry `entry`, then the header's hash.
inline void FixHashes(std::string* db, uint32_t entry) {
  namespace fmt = runtime::dbformat;
  const size_t e = fmt::kHeaderBytes + size_t(entry) * fmt::kSectionEntryBytes;
  uint64_t offset, size;
  std::memcpy(&offset, &(*db)[e + 8], 8);
  std::memcpy(&size, &(*db)[e + 16], 8);
  const uint64_t h = fmt::Hash64({reinterpret_cast<const uint8_t*>(db->data()) + offset, size});
  std::memcpy(&(*db)[e + 24], &h, 8);
  FixHeaderHash(db);
}

// The section table entry of `tag` in a database's bytes, and where its offset and size are.
struct SectionEntry {
  uint32_t entry = 0;
  size_t at = 0;  // of the entry in the file
  uint64_t offset = 0, size = 0;
};
inline SectionEntry FindEntry(const std::string& db, uint32_t tag) {
  namespace fmt = runtime::dbformat;
  uint32_t count;
  std::memcpy(&count, db.data() + 8, 4);
  for (uint32_t i = 0; i < count; ++i) {
    SectionEntry s{i, fmt::kHeaderBytes + size_t(i) * fmt::kSectionEntryBytes};
    uint32_t t;
    std::memcpy(&t, &db[s.at], 4);
    if (t != tag) continue;
    std::memcpy(&s.offset, &db[s.at + 8], 8);
    std::memcpy(&s.size, &db[s.at + 16], 8);
    return s;
  }
  ADD_FAILURE() << "no section " << tag;
  return {};
}

}  // namespace mocapdb::testing
