// libFuzzer target: the glTF importer (tinygltf plus our skeleton and clip building), on .gltf
// text and .glb bytes. Any input fails with a message or gives clips that validate.
#include <cstdint>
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
  return 0;
}
