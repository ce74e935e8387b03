// libFuzzer target: the BVH parser. Any input either fails with a message or parses, and what
// parses re-exports byte for byte: directly, through the database's serialized record, and the
// way a database gives it back (the values through the codec, the digits beyond the floats
// carried in the compressed clip, the rest of the format in the record, packed where it keeps
// text).
#include <cstdint>
#include <string>
#include <vector>

#include "mocapdb/baker/bvh_record.h"
#include "mocapdb/importers/bvh.h"
#include "mocapdb/runtime/clip_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocapdb;  // NOLINT
  const std::string text(reinterpret_cast<const char*>(data), size);
  runtime::Clip clip;
  importers::BvhFormat format;
  const runtime::Status s = importers::ReadBvh(text, "fuzz.bvh", &clip, &format);
  if (!s.ok()) {
    if (s.message().empty()) __builtin_trap();  // errors say what is wrong
    return 0;
  }
  std::string out;
  if (!importers::WriteBvh(clip, format, &out).ok() || out != text) __builtin_trap();
  const importers::SerializedBvhFormat record = importers::SerializeBvhFormat(format);
  importers::BvhFormat back;
  if (!importers::DeserializeBvhFormat(record.header_template, record.record, &back).ok() ||
      !(back == format)) {
    __builtin_trap();
  }

  // As the baker stores it and `mocapdb extract` writes it back.
  const std::vector<runtime::ValueDecimal> decimals = importers::BvhExceptionDecimals(format, clip);
  std::vector<uint8_t> blob;
  std::vector<uint64_t> carried;
  if (!runtime::EncodeClip(clip, {}, &blob, nullptr, {}, decimals, &carried).ok()) return 0;
  importers::DropCarriedExceptions(carried, &format);
  const std::string header_template = importers::SerializeBvhFormat(format).header_template;
  const uint32_t channels = static_cast<uint32_t>(clip.channel_count());
  std::vector<uint8_t> packed;
  if (!baker::PackBvhRecord(format, clip.values, channels, &packed).ok()) __builtin_trap();
  importers::BvhFormat restored;
  runtime::Clip decoded = clip;
  std::vector<runtime::ValueDecimal> from_blob;
  if (!runtime::DecodeClipDecimals(blob, &decoded.values, &from_blob).ok()) __builtin_trap();
  const runtime::Status unpacked =
      baker::IsPackedBvhRecord(packed)
          ? baker::UnpackBvhRecord(packed, header_template, decoded.values, channels, &restored)
          : importers::DeserializeBvhFormat(header_template, packed, &restored);
  if (!unpacked.ok() || !(restored == format) ||
      !importers::RestoreCarriedExceptions(from_blob, &restored).ok() ||
      !importers::WriteBvh(decoded, restored, &out).ok() || out != text) {
    __builtin_trap();
  }
  return 0;
}
