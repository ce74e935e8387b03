#include "mocapdb/baker/bvh_record.h"

#include <string>

#include "mocapdb/runtime/database_format.h"
#include "zstd_frame.h"

namespace mocapdb::baker {

using runtime::Status;
namespace fmt = runtime::dbformat;

namespace {

// A format record starts with its version (1 to 3); a packed one with this.
constexpr uint8_t kPackedTag = 0x80;
// Records this short are mostly numbers and flags: packing would not pay.
constexpr size_t kMinPackedBytes = 64;
// zstd's optimal parsers: only they find the digits that the text shares with the printed
// values (on a 17 MB take printed with "%.18e": its record 3.71 MB at level 19, 3.69 MB at 16,
// 7.14-7.18 MB at 12 to 15). Level 19 for records of up to a MiB, 16 above, at about twice its
// speed.
int Level(size_t bytes) { return bytes <= (size_t{1} << 20) ? 19 : 16; }

// What a packed record may unpack to: a record is layout and text for its values, so its size
// follows theirs (a larger one is stored unpacked); checked before allocating.
uint64_t MaxUnpackedBytes(size_t values) { return 64 * uint64_t(values) + (uint64_t{1} << 20); }

// The clip's values as its number format prints them, one frame per line (channels > 0 unless
// there are no values: a clip of no frames).
std::string PrintedValues(std::span<const float> values, uint32_t channels,
                          importers::BvhNumberFormat number) {
  std::string out;
  char buffer[96];
  for (size_t i = 0; i < values.size(); ++i) {
    out.append(buffer, importers::FormatBvhNumber(values[i], number, buffer));
    out += (i + 1) % channels == 0 ? '\n' : ' ';
  }
  return out;
}

}  // namespace

bool IsPackedBvhRecord(std::span<const uint8_t> stored) {
  return !stored.empty() && stored[0] == kPackedTag;
}

Status PackBvhRecord(std::span<const uint8_t> record, importers::BvhNumberFormat number,
                     std::span<const float> values, uint32_t channels,
                     std::vector<uint8_t>* stored) {
  stored->assign(record.begin(), record.end());
  if (record.size() <= kMinPackedBytes || record.size() > MaxUnpackedBytes(values.size()) ||
      (channels == 0 && !values.empty())) {
    return Status::Ok();
  }
  const std::string_view bytes(reinterpret_cast<const char*>(record.data()), record.size());
  std::vector<uint8_t> frame;
  if (Status s = ZstdCompress(bytes, PrintedValues(values, channels, number), Level(record.size()),
                              "BVH record", &frame);
      !s.ok()) {
    return s;
  }
  fmt::ByteWriter w;
  w.Put<uint8_t>(kPackedTag);
  w.Put<uint8_t>(static_cast<uint8_t>(static_cast<int>(number.kind) | (number.exact_float ? 4 : 0) |
                                      (number.plus ? 8 : 0) | (number.upper ? 16 : 0)));
  w.Put<uint8_t>(number.digits);
  w.PutVarint(record.size());
  w.PutBytes(frame);
  if (w.bytes().size() < record.size()) *stored = std::move(w.bytes());
  return Status::Ok();
}

Status UnpackBvhRecord(std::span<const uint8_t> stored, std::span<const float> values,
                       uint32_t channels, std::vector<uint8_t>* record) {
  fmt::ByteReader r(stored);
  const uint8_t tag = r.Get<uint8_t>(), flags = r.Get<uint8_t>(), digits = r.Get<uint8_t>();
  const uint64_t size = r.GetVarint();
  if (!r.ok() || tag != kPackedTag || flags >= 32 || digits > 24 ||
      (channels == 0 && !values.empty()) || size > MaxUnpackedBytes(values.size())) {
    return Status::Error("packed BVH record is damaged: header or size");
  }
  importers::BvhNumberFormat number;
  number.kind = static_cast<importers::BvhNumberFormat::Kind>(flags & 3);
  number.exact_float = flags & 4;
  number.plus = flags & 8;
  number.upper = flags & 16;
  number.digits = digits;
  const std::span<const uint8_t> frame = r.GetSpan(r.remaining());
  if (!ZstdFrameHolds(frame, size)) {  // before the values are printed for it
    return Status::Error("packed BVH record is damaged: its data is not a zstd frame of " +
                         std::to_string(size) + " bytes");
  }
  std::string bytes;
  if (!ZstdDecompress(frame, PrintedValues(values, channels, number), size, &bytes)) {
    return Status::Error("packed BVH record is damaged: its data does not decode against its clip");
  }
  record->assign(bytes.begin(), bytes.end());
  return Status::Ok();
}

}  // namespace mocapdb::baker
