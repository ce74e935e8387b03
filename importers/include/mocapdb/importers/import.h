#pragma once

#include <string>
#include <vector>

#include "mocapdb/importers/bvh.h"
#include "mocapdb/importers/gltf.h"

namespace mocapdb::importers {

enum class SourceFormat : uint8_t { kBvh, kGltf };
const char* SourceFormatName(SourceFormat format);

// A clip as imported, with what re-exporting its source needs.
struct ImportedClip {
  Clip clip;
  SourceFormat format = SourceFormat::kBvh;
  BvhFormat bvh;  // byte-exact record, for BVH sources
};

struct ImportOptions {
  GltfImportOptions gltf;
  // False: BVH clips come without their format record (ImportedClip::bvh stays empty), which is
  // most of the reader's time on a large file; for readers that never write the file back, such
  // as a search's query.
  bool bvh_format = true;
};

// True for the extensions the importers read (.bvh, .gltf, .glb; any case).
bool IsMotionFile(const std::string& path);

// Motion files at a path: the file itself, or every motion file below a folder, sorted by path so
// that imports are deterministic.
Status FindMotionFiles(const std::string& path, std::vector<std::string>* files);

// Imports one file by its extension: one clip for BVH, one per animation for glTF. For a glTF
// file, `gltf_source` (when given) receives the bytes it read (ReadGltfFile).
Status ImportFile(const std::string& path, const ImportOptions& options,
                  std::vector<ImportedClip>* clips, GltfSourceFiles* gltf_source = nullptr);

}  // namespace mocapdb::importers
