// libFuzzer target: the glTF importer (tinygltf plus our skeleton and clip building), on .gltf
// text and .glb bytes. Any input fails with a message or gives clips that validate, and clips
// that can be written as glTF read back with the same skeleton and bit-identical values (what
// `mocapdb extract` promises for a glTF source).
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "mocapdb/importers/gltf.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocapdb;  // NOLINT
  std::vector<runtime::Clip> clips;
  // No folder beside the name: external buffers resolve to nothing readable.
  const runtime::Status s =
      importers::ReadGltf(std::string_view(reinterpret_cast<const char*>(data), size),
                          "/nonexistent/fuzz.gltf", {}, &clips);
  if (!s.ok()) {
    if (s.message().empty()) __builtin_trap();
    return 0;
  }
  for (const runtime::Clip& c : clips) {
    if (!c.Validate().ok()) __builtin_trap();
  }
  // The round trip for clips of up to a million values: a tiny input may legitimately resample
  // to the importer's limit (2^28 values), and its text would take gigabytes.
  size_t values = 0;
  for (const runtime::Clip& c : clips) values += c.values.size();
  std::string text;
  if (clips.empty() || values > (size_t{1} << 20) ||
      !importers::WriteGltf(clips, "fuzz_out.gltf", &text).ok()) {
    return 0;
  }
  std::vector<runtime::Clip> back;
  if (!importers::ReadGltf(text, "/nonexistent/fuzz_out.gltf", {}, &back).ok() ||
      back.size() != clips.size()) {
    __builtin_trap();
  }
  for (size_t i = 0; i < clips.size(); ++i) {
    const runtime::Clip& a = clips[i];
    const runtime::Clip& b = back[i];
    if (!(a.skeleton == b.skeleton) || a.frame_count != b.frame_count ||
        a.values.size() != b.values.size() ||
        std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(float)) != 0) {
      __builtin_trap();
    }
  }
  return 0;
}
