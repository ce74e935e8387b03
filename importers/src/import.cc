#include "mocapdb/importers/import.h"

#include <algorithm>
#include <filesystem>
#include <system_error>

namespace mocapdb::importers {

namespace fs = std::filesystem;

namespace {
std::string LowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}
}  // namespace

const char* SourceFormatName(SourceFormat format) {
  return format == SourceFormat::kBvh ? "bvh" : "gltf";
}

bool IsMotionFile(const std::string& path) {
  const std::string ext = LowerExtension(path);
  return ext == ".bvh" || ext == ".gltf" || ext == ".glb";
}

Status FindMotionFiles(const std::string& path, std::vector<std::string>* files) {
  files->clear();
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) return Status::Error(path + ": no such file or folder");
  if (!fs::is_directory(st)) {
    if (!IsMotionFile(path)) return Status::Error(path + ": not a .bvh, .gltf or .glb file");
    files->push_back(path);
    return Status::Ok();
  }
  for (auto it = fs::recursive_directory_iterator(path, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    if (it->is_regular_file(ec) && IsMotionFile(it->path().string())) {
      files->push_back(it->path().string());
    }
  }
  if (ec) return Status::Error(path + ": cannot list folder: " + ec.message());
  std::sort(files->begin(), files->end());
  return Status::Ok();
}

Status ImportFile(const std::string& path, const ImportOptions& options,
                  std::vector<ImportedClip>* clips, GltfSourceFiles* gltf_source) {
  clips->clear();
  const std::string ext = LowerExtension(path);
  if (ext == ".bvh") {
    ImportedClip imported;
    if (Status s = ReadBvhFile(path, &imported.clip, options.bvh_format ? &imported.bvh : nullptr);
        !s.ok()) {
      return s;
    }
    imported.format = SourceFormat::kBvh;
    clips->push_back(std::move(imported));
    return Status::Ok();
  }
  if (ext == ".gltf" || ext == ".glb") {
    std::vector<Clip> gltf_clips;
    if (Status s = ReadGltfFile(path, options.gltf, &gltf_clips, gltf_source); !s.ok()) return s;
    for (Clip& clip : gltf_clips) {
      ImportedClip imported;
      imported.clip = std::move(clip);
      imported.format = SourceFormat::kGltf;
      clips->push_back(std::move(imported));
    }
    return Status::Ok();
  }
  return Status::Error(path + ": unknown file type '" + ext + "' (expected .bvh, .gltf or .glb)");
}

}  // namespace mocapdb::importers
