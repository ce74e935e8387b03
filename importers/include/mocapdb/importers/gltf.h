#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "mocapdb/runtime/clip.h"
#include "mocapdb/runtime/status.h"

namespace mocapdb::importers {

using runtime::Clip;
using runtime::Status;

struct GltfImportOptions {
  // Rate used when an animation's channels do not share one uniform keyframe grid.
  double resample_fps = 30.0;
};

// Input limits (docs/limits.md), each checked before memory is committed to it.
struct GltfLimits {
  static constexpr int kMaxFrames = 10'000'000;
  static constexpr int kMaxJoints = 4096;
  static constexpr uint64_t kMaxFileBytes = uint64_t{1} << 30;  // the file and each buffer
  // Frames x channels of one clip (1 GiB of float32): keyframes shared by many channels, or a
  // long resampled animation, could otherwise ask for far more than the file holds.
  static constexpr uint64_t kMaxValues = uint64_t{1} << 28;
};

// Imports every animation of a glTF 2.0 file (.gltf with embedded or external buffers, or .glb)
// as one clip each. All clips of a file share one skeleton: the joints of the skin (or, without a
// skin, the animated nodes and their ancestors), parents first, rest pose from the nodes' TRS, and
// a channel group (translation xyz, rotation quaternion xyzw, scale xyz) for every property any
// animation of the file animates; a property an animation leaves alone holds its rest value.
//
// Where every key of an animation lies on one uniform grid (that of the channel with the most
// keys, a few of whose points may lack a key; a constant channel's single key, or a sparse
// channel's few, may sit beside it), the frames are that grid, every key copied exactly and a
// channel's frames between its keys sampled; otherwise
// the animation is resampled at options.resample_fps and the clip is labelled
// gltf_resampled_fps. A grid not starting at 0 is labelled gltf_start_time.
//
// `source`, when given, receives the bytes the import read, as read: the file, and the external
// buffer files it names (`uri`s that are not data: URIs, percent-decoded, relative to the file's
// folder): what re-creating the source byte for byte needs, without reading it again.
struct GltfBufferFile {
  std::string uri;
  std::string bytes;
};
struct GltfSourceFiles {
  std::string file;
  std::vector<GltfBufferFile> buffers;
};
Status ReadGltfFile(const std::string& path, const GltfImportOptions& options,
                    std::vector<Clip>* clips, GltfSourceFiles* source = nullptr);
// Same, from bytes in memory; external buffers are looked up beside file_name (and, with
// `buffers`, handed out).
Status ReadGltf(std::string_view bytes, const std::string& file_name,
                const GltfImportOptions& options, std::vector<Clip>* clips,
                std::vector<GltfBufferFile>* buffers = nullptr);

// Writes clips that share one skeleton of translation/quaternion/scale channels as a .gltf with
// embedded buffers: one node per joint, one skin, one animation per clip with its frames as
// LINEAR keyframes. Reading the file back gives the same skeleton and bit-identical values.
Status WriteGltfFile(const std::vector<Clip>& clips, const std::string& path);
// The same text in memory (`path` names the file in errors).
Status WriteGltf(const std::vector<Clip>& clips, const std::string& path, std::string* text);

}  // namespace mocapdb::importers
