#include "mocapdb/baker/source_record.h"

#include <zstd.h>

#include "mocapdb/runtime/database_format.h"

namespace mocapdb::baker {

using runtime::Status;
namespace fmt = runtime::dbformat;

namespace {

constexpr uint32_t kMagic = 0x4352534Du;  // "MSRC"
constexpr uint8_t kVersion = 1;
// Level 9: glTF text and buffers at about 3x in tens of MB/s, so that a bake of glTF sources is
// not held up by them (level 19 gains a few percent at a tenth of the speed).
constexpr int kLevel = 9;

Status Damaged(const std::string& what) {
  return Status::Error("source record is damaged: " + what);
}

}  // namespace

bool IsSafeRelativeName(std::string_view name) {
  if (name.empty() || name.size() > SourceRecordLimits::kMaxNameBytes) return false;
  for (const char c : name) {
    if (c == '\\' || c == ':' || c == '\0') return false;
  }
  size_t at = 0;
  while (at <= name.size()) {
    const size_t end = std::min(name.find('/', at), name.size());
    const std::string_view part = name.substr(at, end - at);
    if (part.empty() || part == "." || part == "..") return false;
    at = end + 1;
  }
  return true;
}

Status MakeSourceRecord(std::span<const SourceFile> files, std::vector<uint8_t>* record) {
  if (files.size() > SourceRecordLimits::kMaxFiles) {
    return Status::Error("source record: " + std::to_string(files.size()) + " files, over " +
                         std::to_string(SourceRecordLimits::kMaxFiles));
  }
  fmt::ByteWriter w;
  w.Put<uint32_t>(kMagic);
  w.Put<uint8_t>(kVersion);
  w.Put<uint32_t>(uint32_t(files.size()));
  std::vector<uint8_t> packed;
  for (const SourceFile& f : files) {
    if (!IsSafeRelativeName(f.name)) {
      return Status::Error("source record: '" + f.name +
                           "' is not a relative path below its folder");
    }
    if (f.bytes.size() > SourceRecordLimits::kMaxFileBytes) {
      return Status::Error("source record: '" + f.name + "' is over the 1 GiB limit");
    }
    packed.resize(ZSTD_compressBound(f.bytes.size()));
    const size_t n =
        ZSTD_compress(packed.data(), packed.size(), f.bytes.data(), f.bytes.size(), kLevel);
    if (ZSTD_isError(n)) {
      return Status::Error("source record: zstd: " + std::string(ZSTD_getErrorName(n)));
    }
    w.PutString(f.name);
    w.Put<uint64_t>(f.bytes.size());
    w.Put<uint64_t>(n);
    w.PutBytes({packed.data(), n});
  }
  *record = std::move(w.bytes());
  return Status::Ok();
}

Status ReadSourceRecord(std::span<const uint8_t> record, std::vector<SourceFile>* files) {
  files->clear();
  fmt::ByteReader r(record);
  if (r.Get<uint32_t>() != kMagic) return Damaged("no MSRC tag");
  if (const uint8_t v = r.Get<uint8_t>(); v != kVersion) {
    return Status::Error("source record version " + std::to_string(v) + ", this build reads " +
                         std::to_string(kVersion));
  }
  const uint32_t count = r.Get<uint32_t>();
  if (!r.ok() || count > SourceRecordLimits::kMaxFiles) return Damaged("file count");
  for (uint32_t i = 0; i < count; ++i) {
    SourceFile f;
    f.name = r.GetString();
    const uint64_t size = r.Get<uint64_t>(), packed = r.Get<uint64_t>();
    if (!r.ok() || !IsSafeRelativeName(f.name))
      return Damaged("file " + std::to_string(i) + "'s name");
    if (size > SourceRecordLimits::kMaxFileBytes || packed > r.remaining()) {
      return Damaged("'" + f.name + "': sizes");
    }
    const std::span<const uint8_t> data = r.GetSpan(size_t(packed));
    // The frame must say it holds exactly `size` bytes before they are allocated.
    if (ZSTD_getFrameContentSize(data.data(), data.size()) != size) {
      return Damaged("'" + f.name + "': its data is not a zstd frame of " + std::to_string(size) +
                     " bytes");
    }
    f.bytes.resize(size_t(size));
    const size_t n = ZSTD_decompress(f.bytes.data(), f.bytes.size(), data.data(), data.size());
    if (ZSTD_isError(n) || n != size) return Damaged("'" + f.name + "': its data does not decode");
    files->push_back(std::move(f));
  }
  if (!r.done()) return Damaged("bytes after the last file");
  return Status::Ok();
}

}  // namespace mocapdb::baker
