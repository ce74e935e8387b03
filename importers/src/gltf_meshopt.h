// Internal to the glTF reader: buffer views compressed with EXT_meshopt_compression (gltfpack -c
// and -cc, the usual way to ship compact glTF for the web and for games), decoded with the
// meshoptimizer library. The ratified KHR_meshopt_compression has the same JSON and is read the
// same way (its newer bitstream versions only as far as the installed library decodes them).
#pragma once

#include <tiny_gltf.h>

#include <string>
#include <string_view>
#include <vector>

#include "mocapdb/runtime/status.h"

namespace mocapdb::importers::gltf_detail {

// The view's meshopt extension object, or nullptr where the view is stored plainly.
const tinygltf::Value* MeshoptExtension(const tinygltf::BufferView& view);

// Decodes buffer view `index` of `model` (its MeshoptExtension is `ext`) into `out`: the view's
// byteLength bytes, as a plain view would hold them. The error says what is wrong with the
// view, without the file's name.
runtime::Status DecodeMeshoptView(const tinygltf::Model& model, int index,
                                  const tinygltf::Value& ext, std::vector<unsigned char>* out);

// A file whose compressed views decode into a placeholder buffer (one without a uri, and in a
// .glb not the binary chunk) cannot be loaded by tinygltf, which wants every buffer's bytes. Gives
// each such buffer of a file that uses meshopt compression a 4-byte data URI as a stand-in (its
// views are decoded, never read from it) and returns the rewritten file in `out`; false, with
// `out` untouched, where the file needs no change or is not one tinygltf could read anyway.
bool StandInPlaceholderBuffers(std::string_view bytes, bool binary, std::string* out);

}  // namespace mocapdb::importers::gltf_detail
