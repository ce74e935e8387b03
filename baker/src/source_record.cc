#include "mocapdb/baker/source_record.h"

#include <algorithm>

#include "mocapdb/runtime/database_format.h"
#include "zstd_frame.h"

namespace mocapdb::baker {

using runtime::Status;
namespace fmt = runtime::dbformat;

namespace {

constexpr uint32_t kMagic = 0x4352534Du;  // "MSRC"
constexpr uint8_t kVersion = 1;
// Level 9: glTF text and buffers at tens of MB/s, so that a bake of glTF sources is not held up
// by them (level 19 gains a few percent at a tenth of the speed).
constexpr int kLevel = 9;
// What a file is compressed against (a byte per file in the record).
enum Prefix : uint8_t { kNoPrefix = 0, kFloatPrefix = 1, kBase64Prefix = 2 };
// A prefix of more than this is not built (the file is compressed on its own).
constexpr size_t kMaxPrefixBytes = size_t{1} << 29;

Status Damaged(const std::string& what) {
  return Status::Error("source record is damaged: " + what);
}

// The clips' channel groups (each joint's consecutive translation, rotation or scale channels)
// one after the other, each frame after frame: how a glTF file lays out its sampler outputs.
std::string MotionFloats(std::span<const runtime::Clip* const> motion) {
  std::string out;
  for (const runtime::Clip* clip : motion) {
    const runtime::Skeleton& sk = clip->skeleton;
    const size_t channels = sk.channel_count();
    const auto kind = [&](uint32_t c) {
      const runtime::ChannelType t = sk.channels[c];
      return runtime::IsTranslation(t)  ? 0
             : runtime::IsQuaternion(t) ? 1
             : runtime::IsScale(t)      ? 2
                                        : 3;
    };
    for (int j = 0; j < sk.joint_count(); ++j) {
      for (uint32_t c = sk.channel_begin[j]; c < sk.channel_begin[j + 1];) {
        uint32_t end = c + 1;
        while (end < sk.channel_begin[j + 1] && kind(end) == kind(c)) ++end;
        for (int32_t f = 0; f < clip->frame_count; ++f) {
          out.append(reinterpret_cast<const char*>(&clip->values[size_t(f) * channels + c]),
                     (end - c) * sizeof(float));
        }
        c = end;
      }
    }
  }
  return out;
}

std::string Base64(std::string_view bytes) {
  static const char kTable[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t v = uint32_t(uint8_t(bytes[i])) << 16;
    if (i + 1 < bytes.size()) v |= uint32_t(uint8_t(bytes[i + 1])) << 8;
    if (i + 2 < bytes.size()) v |= uint8_t(bytes[i + 2]);
    out += kTable[v >> 18 & 63];
    out += kTable[v >> 12 & 63];
    out += i + 1 < bytes.size() ? kTable[v >> 6 & 63] : '=';
    out += i + 2 < bytes.size() ? kTable[v & 63] : '=';
  }
  return out;
}

// The prefix of a kind: the motion's floats, or their base64 text after 0, 1 and 2 leading bytes
// (a buffer's floats encode as one of the three, by their offset in it). Empty when too large.
std::string MakePrefix(Prefix kind, std::span<const runtime::Clip* const> motion) {
  if (kind == kNoPrefix) return {};
  std::string floats = MotionFloats(motion);
  if (floats.size() > kMaxPrefixBytes / 4) return {};
  if (kind == kFloatPrefix) return floats;
  std::string text;
  for (int shift = 0; shift < 3; ++shift) text += Base64(std::string(size_t(shift), '\0') + floats);
  return text;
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

Status MakeSourceRecord(std::span<const SourceFile> files,
                        std::span<const runtime::Clip* const> motion,
                        std::vector<uint8_t>* record) {
  if (files.size() > SourceRecordLimits::kMaxFiles) {
    return Status::Error("source record: " + std::to_string(files.size()) + " files, over " +
                         std::to_string(SourceRecordLimits::kMaxFiles));
  }
  std::string prefixes[3];  // by kind, built when a file needs one
  fmt::ByteWriter w;
  w.Put<uint32_t>(kMagic);
  w.Put<uint8_t>(kVersion);
  w.Put<uint32_t>(uint32_t(files.size()));
  std::vector<uint8_t> best;
  for (const SourceFile& f : files) {
    if (!IsSafeRelativeName(f.name)) {
      return Status::Error("source record: '" + f.name +
                           "' is not a relative path below its folder");
    }
    if (f.bytes.size() > SourceRecordLimits::kMaxFileBytes) {
      return Status::Error("source record: '" + f.name + "' is over the 1 GiB limit");
    }
    // Keyframes are raw floats in a .glb or a .bin, base64 in a .gltf's data URIs; JSON alone
    // has none. One compression a file keeps a bake of glTF sources at zstd's speed.
    size_t first = f.bytes.starts_with("\xEF\xBB\xBF") ? 3 : 0;  // a UTF-8 byte order mark
    first = f.bytes.find_first_not_of(" \t\r\n", first);
    const bool json = first != std::string::npos && f.bytes[first] == '{';
    Prefix kind = !json                                           ? kFloatPrefix
                  : f.bytes.find(";base64,") != std::string::npos ? kBase64Prefix
                                                                  : kNoPrefix;
    if (kind != kNoPrefix && prefixes[kind].empty()) prefixes[kind] = MakePrefix(kind, motion);
    if (prefixes[kind].empty()) kind = kNoPrefix;
    if (Status s = ZstdCompress(f.bytes, prefixes[kind], kLevel, "source record", &best); !s.ok())
      return s;
    w.PutString(f.name);
    w.Put<uint8_t>(kind);
    w.Put<uint64_t>(f.bytes.size());
    w.Put<uint64_t>(best.size());
    w.PutBytes(best);
  }
  *record = std::move(w.bytes());
  return Status::Ok();
}

Status ReadSourceRecord(std::span<const uint8_t> record,
                        std::span<const runtime::Clip* const> motion,
                        std::vector<SourceFile>* files) {
  files->clear();
  fmt::ByteReader r(record);
  if (r.Get<uint32_t>() != kMagic) return Damaged("no MSRC tag");
  if (const uint8_t v = r.Get<uint8_t>(); v != kVersion) {
    return Status::Error("source record version " + std::to_string(v) + ", this build reads " +
                         std::to_string(kVersion));
  }
  const uint32_t count = r.Get<uint32_t>();
  if (!r.ok() || count > SourceRecordLimits::kMaxFiles) return Damaged("file count");
  std::string prefixes[3];
  for (uint32_t i = 0; i < count; ++i) {
    SourceFile f;
    f.name = r.GetString();
    const uint8_t kind = r.Get<uint8_t>();
    const uint64_t size = r.Get<uint64_t>(), packed = r.Get<uint64_t>();
    if (!r.ok() || !IsSafeRelativeName(f.name)) {
      return Damaged("file " + std::to_string(i) + "'s name");
    }
    if (kind > kBase64Prefix || size > SourceRecordLimits::kMaxFileBytes ||
        packed > r.remaining()) {
      return Damaged("'" + f.name + "': kind or sizes");
    }
    const std::span<const uint8_t> data = r.GetSpan(size_t(packed));
    // The frame must say it holds exactly `size` bytes before a prefix is built or they are
    // allocated.
    if (!ZstdFrameHolds(data, size)) {
      return Damaged("'" + f.name + "': its data is not a zstd frame of " + std::to_string(size) +
                     " bytes");
    }
    if (kind != kNoPrefix && prefixes[kind].empty()) {
      prefixes[kind] = MakePrefix(Prefix(kind), motion);
      if (prefixes[kind].empty()) return Damaged("'" + f.name + "': compressed against no motion");
    }
    if (!ZstdDecompress(data, prefixes[kind], size, &f.bytes)) {
      return Damaged("'" + f.name + "': its data does not decode against its clips");
    }
    files->push_back(std::move(f));
  }
  if (!r.done()) return Damaged("bytes after the last file");
  return Status::Ok();
}

}  // namespace mocapdb::baker
