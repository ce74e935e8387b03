// libFuzzer target: the database reader. The input is a database file whose header and section
// checksums (and file size field) are fixed up first, so the parsers of every section are
// reached; then open, verify, decode every clip and search: errors or results, never a crash,
// hang or unbounded memory. (Clip data and format records keep their own hashes: damage there is
// the damage sweep's part, tests/baker/damage_test.cc.)
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "mocapdb/runtime/database_format.h"
#include "mocapdb/runtime/search.h"

namespace {

using namespace mocapdb::runtime;  // NOLINT

template <typename T>
T Load(const std::vector<uint8_t>& b, size_t at) {
  T v{};
  if (at + sizeof(T) <= b.size()) std::memcpy(&v, b.data() + at, sizeof(T));
  return v;
}
template <typename T>
void Store(std::vector<uint8_t>* b, size_t at, T v) {
  if (at + sizeof(T) <= b->size()) std::memcpy(b->data() + at, &v, sizeof(T));
}

void FixChecksums(std::vector<uint8_t>* b) {
  if (b->size() < dbformat::kHeaderBytes) return;
  Store<uint64_t>(b, 16, b->size());
  const uint32_t count = std::min(Load<uint32_t>(*b, 8), dbformat::kMaxSections);
  const size_t table = dbformat::kHeaderBytes;
  for (uint32_t i = 0; i < count; ++i) {
    const size_t e = table + size_t(i) * dbformat::kSectionEntryBytes;
    const uint64_t offset = Load<uint64_t>(*b, e + 8), size = Load<uint64_t>(*b, e + 16);
    if (offset <= b->size() && size <= b->size() - offset) {
      Store<uint64_t>(b, e + 24, dbformat::Hash64(std::span(*b).subspan(offset, size)));
    }
  }
  const size_t table_end =
      std::min(b->size(), table + size_t(count) * dbformat::kSectionEntryBytes);
  std::vector<uint8_t> covered(b->begin(), b->begin() + 24);
  covered.insert(covered.end(), b->begin() + table, b->begin() + table_end);
  Store<uint64_t>(b, 24, dbformat::Hash64(covered));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint8_t> bytes(data, data + size);
  FixChecksums(&bytes);
  std::unique_ptr<Database> db;
  if (Database::Open(MemorySource(bytes, "fuzz.mocapdb"), {size_t{1} << 20}, &db).ok()) {
    (void)db->VerifySections();
    const uint32_t clips = std::min<uint32_t>(uint32_t(db->clips().size()), 16);
    for (uint32_t c = 0; c < clips; ++c) {
      std::shared_ptr<const std::vector<float>> values;
      (void)db->DecodedClip(c, &values);
      std::string tpl;
      std::vector<uint8_t> record;
      (void)db->ReadFormatRecord(c, &tpl, &record);
    }
    Query query;
    if (clips > 0 && PrepareQuery(*db, 0, {}, &query).ok()) {
      Searcher searcher(*db);
      std::vector<SearchHit> hits;
      SearchStats stats;
      SearchOptions options;
      options.top_k = 1;  // a threshold after one hit: the stored bounds of the others are used
      (void)searcher.Search(query, options, &hits, &stats);
    }
  }
  return 0;
}
