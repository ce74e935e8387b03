// libFuzzer target: the BVH parser. Any input either fails with a message or parses, and what
// parses re-exports byte for byte (directly and through the database's serialized record).
#include <cstdint>
#include <string>

#include "mocapdb/importers/bvh.h"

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
  return 0;
}
