#include "mocapdb/baker/source_record.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "mocapdb/runtime/database_format.h"
#include "zstd_frame.h"

namespace mocapdb::baker {

using runtime::Status;
namespace fmt = runtime::dbformat;

namespace {

constexpr uint32_t kMagic = 0x4352534Du;  // "MSRC"
// Version 2 adds kinds 3 and 4 (data URIs decoded) and each file's content size; version 3 kinds 5
// and 6 (the quantized prefix), written only where a file uses them (so that records of float
// motion stay version 2, byte for byte); version 1 records (kinds 0-2, content = the file) are
// still read.
constexpr uint8_t kVersion = 3;
// Level 15: a bake of glTF files with meshes runs at about 10 MB/s a core, level 9 at about 22,
// but level 15's records are 5-14% smaller than level 9's, and at level 9 an animation-only
// file's record is larger with its data URIs decoded than as text (docs/database.md).
constexpr int kLevel = 15;
// What a file is compressed against and how (a byte per file in the record): kDataUris is JSON
// whose base64 data URIs are stored decoded (base64 breaks the byte alignment of the floats and
// meshes in them, so that they compress much worse as text), against the float prefix.
// (kDataUrisAlone: the same without a prefix, where there is no motion to build one from).
// kQuantized and kDataUrisQuantized are kFloatPrefix and kDataUris against the quantized prefix:
// the floats, then the channel groups whose values are all normalized integers (gltfpack's 16-bit
// rotations) as those integers, as the file holds them.
enum Kind : uint8_t {
  kNoPrefix = 0,
  kFloatPrefix = 1,
  kBase64Prefix = 2,
  kDataUris = 3,
  kDataUrisAlone = 4,
  kQuantized = 5,
  kDataUrisQuantized = 6,
  kKindCount = 7
};
using Prefix = Kind;
constexpr bool HasDataUris(Kind kind) {
  return kind == kDataUris || kind == kDataUrisAlone || kind == kDataUrisQuantized;
}
constexpr Prefix PrefixOf(Kind kind) {
  return kind == kDataUris            ? kFloatPrefix
         : kind == kDataUrisAlone     ? kNoPrefix
         : kind == kDataUrisQuantized ? kQuantized
                                      : kind;
}
// A data URI shorter than this stays text: its entry would cost more than decoding saves.
constexpr size_t kMinPayloadChars = 256;
// A prefix of more than this is not built (the file is compressed on its own).
constexpr size_t kMaxPrefixBytes = size_t{1} << 29;

Status Damaged(const std::string& what) {
  return Status::Error("source record is damaged: " + what);
}

// Calls group(clip, first channel, end channel) for the clips' channel groups (each joint's
// consecutive translation, rotation or scale channels), in order.
template <typename Group>
void ForEachChannelGroup(std::span<const runtime::Clip* const> motion, const Group& group) {
  for (const runtime::Clip* clip : motion) {
    const runtime::Skeleton& sk = clip->skeleton;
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
        group(*clip, c, end);
        c = end;
      }
    }
  }
}

// The groups one after the other, each frame after frame: how a glTF file lays out its sampler
// outputs.
std::string MotionFloats(std::span<const runtime::Clip* const> motion) {
  std::string out;
  ForEachChannelGroup(motion, [&](const runtime::Clip& clip, uint32_t c, uint32_t end) {
    const size_t channels = clip.skeleton.channel_count();
    for (int32_t f = 0; f < clip.frame_count; ++f) {
      out.append(reinterpret_cast<const char*>(&clip.values[size_t(f) * channels + c]),
                 (end - c) * sizeof(float));
    }
  });
  return out;
}

// The groups whose every value is float(k) / N (a glTF normalized integer, as the importer reads
// it) as those integers k, little-endian, in the layout of MotionFloats; the other groups are left
// out. The first fitting type of short, unsigned short, byte, unsigned byte.
std::string MotionIntegers(std::span<const runtime::Clip* const> motion) {
  struct Type {
    int64_t n;
    int64_t lo;
    size_t bytes;
  };
  constexpr Type kTypes[] = {{32767, -32768, 2}, {65535, 0, 2}, {127, -128, 1}, {255, 0, 1}};
  std::string out;
  ForEachChannelGroup(motion, [&](const runtime::Clip& clip, uint32_t c, uint32_t end) {
    const size_t channels = clip.skeleton.channel_count();
    for (const Type& type : kTypes) {
      std::string ints;
      bool fits = true;
      for (int32_t f = 0; f < clip.frame_count && fits; ++f) {
        for (uint32_t k = c; k < end && fits; ++k) {
          const float v = clip.values[size_t(f) * channels + k];
          if (!(std::fabs(v) <= 1.0f)) {  // NaN too; and no conversion of a huge value
            fits = false;
            break;
          }
          const double scaled = std::floor(double(v) * double(type.n) + 0.5);
          const float back = static_cast<float>(scaled) / static_cast<float>(type.n);
          fits = scaled >= double(type.lo) && std::memcmp(&back, &v, 4) == 0;  // -0: no integer's
          const int64_t i = static_cast<int64_t>(scaled);
          ints.append(reinterpret_cast<const char*>(&i), type.bytes);
        }
      }
      if (fits) {
        out += ints;
        return;
      }
    }
  });
  return out;
}

constexpr int8_t Base64Value(char c) {
  return c >= 'A' && c <= 'Z'   ? int8_t(c - 'A')
         : c >= 'a' && c <= 'z' ? int8_t(c - 'a' + 26)
         : c >= '0' && c <= '9' ? int8_t(c - '0' + 52)
         : c == '+'             ? 62
         : c == '/'             ? 63
                                : -1;
}

// The bytes of `text` if it is the padded base64 that Base64() writes for them, and nothing else
// (other alphabets, missing padding, line breaks or stray low bits would not come back).
bool CanonicalBase64(std::string_view text, std::string* bytes) {
  if (text.size() % 4 != 0) return false;
  bytes->clear();
  bytes->reserve(text.size() / 4 * 3);
  for (size_t i = 0; i < text.size(); i += 4) {
    const bool last = i + 4 == text.size();
    const int pad = last ? (text[i + 3] == '=') + (text[i + 2] == '=' && text[i + 3] == '=') : 0;
    uint32_t v = 0;
    for (int k = 0; k < 4 - pad; ++k) {
      const int8_t d = Base64Value(text[i + k]);
      if (d < 0) return false;
      v = v << 6 | uint32_t(d);
    }
    v <<= 6 * pad;
    for (int k = 0; k < 3 - pad; ++k) *bytes += char(v >> (16 - 8 * k) & 0xFF);
  }
  return Base64(*bytes) == text;
}

// A data URI's payload that is stored decoded: where it starts in the file, its bytes.
struct Payload {
  size_t at = 0;
  std::string bytes;
};

std::vector<Payload> FindPayloads(std::string_view file) {
  std::vector<Payload> out;
  const std::string_view marker = ";base64,";
  for (size_t at = file.find(marker); at != std::string_view::npos; at = file.find(marker, at)) {
    at += marker.size();
    size_t end = at;
    while (end < file.size() && Base64Value(file[end]) >= 0) ++end;
    for (int k = 0; k < 2 && end < file.size() && file[end] == '='; ++k) ++end;
    Payload p;
    p.at = at;
    if (end - at >= kMinPayloadChars && CanonicalBase64(file.substr(at, end - at), &p.bytes)) {
      out.push_back(std::move(p));
    }
    at = end;
  }
  return out;
}

size_t Base64Length(uint64_t bytes) { return size_t((bytes + 2) / 3 * 4); }

// What a kDataUris file is stored as: varint count, per payload the varint distance of its place
// in the text from the previous one's and its varint size; the text without the payloads; the
// payloads' bytes.
std::string PackDataUris(std::string_view file, const std::vector<Payload>& payloads) {
  fmt::ByteWriter w;
  w.PutVarint(payloads.size());
  size_t file_at = 0;  // where the text after the previous data URI starts
  for (const Payload& p : payloads) {
    w.PutVarint(p.at - file_at);
    w.PutVarint(p.bytes.size());
    file_at = p.at + Base64Length(p.bytes.size());
  }
  std::string out(w.bytes().begin(), w.bytes().end());
  file_at = 0;
  for (const Payload& p : payloads) {
    out.append(file.substr(file_at, p.at - file_at));
    file_at = p.at + Base64Length(p.bytes.size());
  }
  out.append(file.substr(file_at));
  for (const Payload& p : payloads) out += p.bytes;
  return out;
}

// The file back from PackDataUris' bytes, if they say it has `size` bytes. The entries are read
// twice, to check them before anything is allocated and then to rebuild the file.
bool UnpackDataUris(std::string_view packed, uint64_t size, std::string* file) {
  const std::span<const uint8_t> span(reinterpret_cast<const uint8_t*>(packed.data()),
                                      packed.size());
  fmt::ByteReader r(span);
  const uint64_t count = r.GetVarint();
  uint64_t text_used = 0, payload_bytes = 0, rebuilt = 0;
  for (uint64_t i = 0; r.ok() && i < count; ++i) {
    const uint64_t distance = r.GetVarint(), bytes = r.GetVarint();
    if (distance > packed.size() || bytes > packed.size()) return false;
    text_used += distance, payload_bytes += bytes, rebuilt += Base64Length(bytes);
  }
  if (!r.ok() || payload_bytes > r.remaining()) return false;
  const size_t header = packed.size() - r.remaining();
  const uint64_t text_size = r.remaining() - payload_bytes;
  if (text_used > text_size || text_size + rebuilt != size) return false;
  const std::string_view text = packed.substr(header, size_t(text_size));
  std::string_view bytes = packed.substr(header + size_t(text_size));
  file->clear();
  file->reserve(size_t(size));
  fmt::ByteReader again(span);
  again.GetVarint();
  size_t text_at = 0;
  for (uint64_t i = 0; i < count; ++i) {
    const size_t distance = size_t(again.GetVarint()), n = size_t(again.GetVarint());
    file->append(text.substr(text_at, distance));
    text_at += distance;
    file->append(Base64(bytes.substr(0, n)));
    bytes.remove_prefix(n);
  }
  file->append(text.substr(text_at));
  return true;
}

// The prefix of a kind: the motion's floats (kQuantized: then its integer groups, empty where it
// has none), or their base64 text after 0, 1 and 2 leading bytes (a buffer's floats encode as one
// of the three, by their offset in it). Empty when too large.
std::string MakePrefix(Prefix kind, std::span<const runtime::Clip* const> motion) {
  if (kind == kNoPrefix) return {};
  // The integer groups first: float motion has none, and then the floats are not copied for it.
  const std::string ints = kind == kQuantized ? MotionIntegers(motion) : std::string();
  if (kind == kQuantized && ints.empty()) return {};
  std::string floats = MotionFloats(motion);
  if (floats.size() > kMaxPrefixBytes / 4) return {};
  if (kind == kFloatPrefix) return floats;
  if (kind == kQuantized) return floats += ints;
  std::string text;
  for (int shift = 0; shift < 3; ++shift) text += Base64(std::string(size_t(shift), '\0') + floats);
  return text;
}

}  // namespace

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
  std::string prefixes[kKindCount];  // by prefix kind, built when a file needs one
  bool quantized_built = false, quantized_used = false;
  fmt::ByteWriter w;
  w.Put<uint32_t>(kMagic);
  w.Put<uint8_t>(kVersion);  // or 2, below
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
    // Keyframes are raw floats in a .glb or a .bin, base64 in a .gltf's data URIs (stored
    // decoded where they re-encode exactly); JSON alone has none. One compression a file keeps
    // a bake of glTF sources at zstd's speed.
    size_t first = f.bytes.starts_with("\xEF\xBB\xBF") ? 3 : 0;  // a UTF-8 byte order mark
    first = f.bytes.find_first_not_of(" \t\r\n", first);
    const bool json = first != std::string::npos && f.bytes[first] == '{';
    const std::vector<Payload> payloads = json ? FindPayloads(f.bytes) : std::vector<Payload>{};
    Kind kind = !json                                           ? kFloatPrefix
                : !payloads.empty()                             ? kDataUris
                : f.bytes.find(";base64,") != std::string::npos ? kBase64Prefix
                                                                : kNoPrefix;
    std::string packed;
    if (HasDataUris(kind)) {
      packed = PackDataUris(f.bytes, payloads);
      std::string back;
      if (!UnpackDataUris(packed, f.bytes.size(), &back) || back != f.bytes) {
        return Status::Error("source record: '" + f.name + "': its data URIs do not come back");
      }
    }
    if (kind == kFloatPrefix || kind == kDataUris) {  // the quantized prefix where it exists
      if (!quantized_built) prefixes[kQuantized] = MakePrefix(kQuantized, motion);
      quantized_built = true;
      if (!prefixes[kQuantized].empty()) {
        kind = kind == kFloatPrefix ? kQuantized : kDataUrisQuantized;
        quantized_used = true;
      }
    }
    if (const Prefix prefix = PrefixOf(kind); prefix != kNoPrefix) {
      if (prefixes[prefix].empty()) prefixes[prefix] = MakePrefix(prefix, motion);
      if (prefixes[prefix].empty()) kind = HasDataUris(kind) ? kDataUrisAlone : kNoPrefix;
    }
    const std::string_view content = HasDataUris(kind) ? std::string_view(packed) : f.bytes;
    if (Status s = ZstdCompress(content, prefixes[PrefixOf(kind)], kLevel, "source record", &best);
        !s.ok()) {
      return s;
    }
    w.PutString(f.name);
    w.Put<uint8_t>(kind);
    w.Put<uint64_t>(f.bytes.size());
    w.Put<uint64_t>(content.size());
    w.Put<uint64_t>(best.size());
    w.PutBytes(best);
  }
  if (!quantized_used) w.bytes()[4] = 2;
  *record = std::move(w.bytes());
  return Status::Ok();
}

Status ReadSourceRecord(std::span<const uint8_t> record,
                        std::span<const runtime::Clip* const> motion,
                        std::vector<SourceFile>* files) {
  files->clear();
  fmt::ByteReader r(record);
  if (r.Get<uint32_t>() != kMagic) return Damaged("no MSRC tag");
  const uint8_t version = r.Get<uint8_t>();
  if (version < 1 || version > kVersion) {
    return Status::Error("source record version " + std::to_string(version) +
                         ", this build reads 1 to " + std::to_string(kVersion));
  }
  const uint32_t count = r.Get<uint32_t>();
  if (!r.ok() || count > SourceRecordLimits::kMaxFiles) return Damaged("file count");
  std::string prefixes[kKindCount];
  for (uint32_t i = 0; i < count; ++i) {
    SourceFile f;
    f.name = r.GetString();
    const uint8_t kind = r.Get<uint8_t>();
    const uint64_t size = r.Get<uint64_t>();
    const uint64_t content = version == 1 ? size : r.Get<uint64_t>();
    const uint64_t packed = r.Get<uint64_t>();
    if (!r.ok() || !IsSafeRelativeName(f.name)) {
      return Damaged("file " + std::to_string(i) + "'s name");
    }
    // A kDataUris file's content is smaller than the file (its data URIs are long); any other's
    // is the file.
    const Kind last = version == 1   ? kBase64Prefix
                      : version == 2 ? kDataUrisAlone
                                     : kDataUrisQuantized;
    if (kind > last || size > SourceRecordLimits::kMaxFileBytes ||
        (HasDataUris(Kind(kind)) ? content > size : content != size) || packed > r.remaining()) {
      return Damaged("'" + f.name + "': kind or sizes");
    }
    const std::span<const uint8_t> data = r.GetSpan(size_t(packed));
    // The frame must say it holds exactly `content` bytes before a prefix is built or they are
    // allocated.
    if (!ZstdFrameHolds(data, content)) {
      return Damaged("'" + f.name + "': its data is not a zstd frame of " +
                     std::to_string(content) + " bytes");
    }
    const Prefix prefix = PrefixOf(Kind(kind));
    if (prefix != kNoPrefix && prefixes[prefix].empty()) {
      prefixes[prefix] = MakePrefix(prefix, motion);
      if (prefixes[prefix].empty()) {
        return Damaged("'" + f.name + "': compressed against no motion");
      }
    }
    std::string bytes;
    if (!ZstdDecompress(data, prefixes[prefix], content, &bytes)) {
      return Damaged("'" + f.name + "': its data does not decode against its clips");
    }
    if (!HasDataUris(Kind(kind))) {
      f.bytes = std::move(bytes);
    } else if (!UnpackDataUris(bytes, size, &f.bytes)) {
      return Damaged("'" + f.name + "': its data URIs");
    }
    files->push_back(std::move(f));
  }
  if (!r.done()) return Damaged("bytes after the last file");
  return Status::Ok();
}

}  // namespace mocapdb::baker
