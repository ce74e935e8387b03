#include "gltf_meshopt.h"

#include <meshoptimizer.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>

#include "mocapdb/importers/gltf.h"

namespace mocapdb::importers::gltf_detail {

using runtime::Status;

namespace {

constexpr const char* kExtensionNames[] = {"EXT_meshopt_compression", "KHR_meshopt_compression"};

// The attribute codec spends at least two header bits per 16 elements of each byte, so it cannot
// expand its input more than 64 times (the index codecs far less); a view claiming more is damaged,
// and must not make a small file commit memory.
constexpr uint64_t kMaxExpansion = 256;
constexpr uint64_t kExpansionSlack = 4096;

// A non-negative integer property; `fallback` where it is absent and optional.
bool Integer(const tinygltf::Value& ext, const char* key, bool required, uint64_t fallback,
             uint64_t* out, std::string* error) {
  if (!ext.Has(key)) {
    if (required) *error = std::string("has no ") + key;
    *out = fallback;
    return !required;
  }
  const tinygltf::Value& v = ext.Get(key);
  const double d = v.IsNumber() ? v.GetNumberAsDouble() : -1;
  if (!(d >= 0 && d <= 0x1p53 && std::floor(d) == d)) {
    *error = std::string(key) + " is not a non-negative integer";
    return false;
  }
  *out = static_cast<uint64_t>(d);
  return true;
}

std::string Text(const tinygltf::Value& ext, const char* key, const char* fallback) {
  if (!ext.Has(key)) return fallback;
  const tinygltf::Value& v = ext.Get(key);
  return v.IsString() ? v.Get<std::string>() : std::string("(not a string)");
}

}  // namespace

const tinygltf::Value* MeshoptExtension(const tinygltf::BufferView& view) {
  for (const char* name : kExtensionNames) {
    const auto it = view.extensions.find(name);
    if (it != view.extensions.end()) return &it->second;
  }
  return nullptr;
}

Status DecodeMeshoptView(const tinygltf::Model& model, int index, const tinygltf::Value& ext,
                         std::vector<unsigned char>* out) {
  const std::string where = "buffer view " + std::to_string(index) + " (meshopt compressed): ";
  const auto fail = [&](const std::string& what) { return Status::Error(where + what); };
  if (!ext.IsObject()) return fail("its extension is not an object");
  uint64_t buffer = 0, offset = 0, length = 0, stride = 0, count = 0;
  std::string error;
  if (!Integer(ext, "buffer", true, 0, &buffer, &error) ||
      !Integer(ext, "byteOffset", false, 0, &offset, &error) ||
      !Integer(ext, "byteLength", true, 0, &length, &error) ||
      !Integer(ext, "byteStride", true, 0, &stride, &error) ||
      !Integer(ext, "count", true, 0, &count, &error)) {
    return fail(error);
  }
  const std::string mode = Text(ext, "mode", "");
  const std::string filter = Text(ext, "filter", "NONE");
  const tinygltf::BufferView& view = model.bufferViews[index];
  if (buffer >= model.buffers.size()) {
    return fail("compressed data in buffer " + std::to_string(buffer) + ", which does not exist");
  }
  const std::vector<unsigned char>& source = model.buffers[buffer].data;
  if (offset > source.size() || length > source.size() - offset) {
    return fail("compressed bytes [" + std::to_string(offset) + ", +" + std::to_string(length) +
                ") reach past the end of buffer " + std::to_string(buffer) + " (" +
                std::to_string(source.size()) + " bytes)");
  }
  if (view.byteStride != 0 && view.byteStride != stride) {
    return fail("byteStride " + std::to_string(stride) + " differs from the view's " +
                std::to_string(view.byteStride));
  }
  // count * stride, without overflow: stride is at most 256 once the mode's rule holds.
  if (stride == 0 || stride > 256 || count > (uint64_t{1} << 40) ||
      count * stride != view.byteLength) {
    return fail(std::to_string(count) + " elements of " + std::to_string(stride) +
                " bytes do not make the view's byteLength " + std::to_string(view.byteLength));
  }
  const uint64_t size = count * stride;
  if (size > GltfLimits::kMaxFileBytes || size > kMaxExpansion * length + kExpansionSlack) {
    return fail(std::to_string(size) + " bytes decoded from " + std::to_string(length) +
                " is over the limit");
  }
  if (mode == "ATTRIBUTES") {
    if (stride % 4 != 0) return fail("ATTRIBUTES with a byteStride not a multiple of 4");
  } else if (mode == "TRIANGLES" || mode == "INDICES") {
    if (stride != 2 && stride != 4) return fail(mode + " with a byteStride other than 2 or 4");
    if (mode == "TRIANGLES" && count % 3 != 0) return fail("TRIANGLES count not a multiple of 3");
    if (filter != "NONE") return fail(mode + " with filter " + filter);
  } else {
    return fail("unknown mode '" + mode + "'");
  }
  if ((filter == "OCTAHEDRAL" && stride != 4 && stride != 8) ||
      (filter == "QUATERNION" && stride != 8) || (filter == "EXPONENTIAL" && stride % 4 != 0)) {
    return fail("filter " + filter + " with byteStride " + std::to_string(stride));
  }
  if (filter != "NONE" && filter != "OCTAHEDRAL" && filter != "QUATERNION" &&
      filter != "EXPONENTIAL") {
    return fail("unknown filter '" + filter + "'");
  }
  out->assign(size, 0);
  const unsigned char* data = source.data() + offset;
  const int rc =
      mode == "ATTRIBUTES"  ? meshopt_decodeVertexBuffer(out->data(), count, stride, data, length)
      : mode == "TRIANGLES" ? meshopt_decodeIndexBuffer(out->data(), count, stride, data, length)
                            : meshopt_decodeIndexSequence(out->data(), count, stride, data, length);
  if (rc != 0) {
    // -1: a bitstream version this meshoptimizer does not know; otherwise damaged data.
    return fail(rc == -1 ? "a bitstream version the installed meshoptimizer does not decode"
                         : "the compressed data is damaged (meshoptimizer error " +
                               std::to_string(rc) + ")");
  }
  if (filter == "OCTAHEDRAL") meshopt_decodeFilterOct(out->data(), count, stride);
  if (filter == "QUATERNION") meshopt_decodeFilterQuat(out->data(), count, stride);
  if (filter == "EXPONENTIAL") meshopt_decodeFilterExp(out->data(), count, stride);
  return Status::Ok();
}

bool StandInPlaceholderBuffers(std::string_view bytes, bool binary, std::string* out) {
  std::string_view json_text = bytes;
  uint32_t json_length = 0;
  if (binary) {
    // GLB: a 12-byte header, then the JSON chunk (length, type, text), then the rest.
    if (bytes.size() < 20) return false;
    std::memcpy(&json_length, bytes.data() + 12, 4);
    if (bytes.substr(16, 4) != "JSON" || json_length > bytes.size() - 20) return false;
    json_text = bytes.substr(20, json_length);
  }
  if (json_text.find("meshopt_compression") == std::string_view::npos) return false;
  nlohmann::json doc = nlohmann::json::parse(json_text, nullptr, /*allow_exceptions=*/false);
  if (!doc.is_object() || !doc.contains("buffers") || !doc["buffers"].is_array()) return false;
  bool changed = false;
  nlohmann::json& buffers = doc["buffers"];
  for (size_t i = binary ? 1 : 0; i < buffers.size(); ++i) {
    nlohmann::json& b = buffers[i];
    if (!b.is_object() || b.contains("uri")) continue;
    b["uri"] = "data:application/octet-stream;base64,AAAAAA==";
    b["byteLength"] = 4;
    changed = true;
  }
  if (!changed) return false;
  std::string text = doc.dump();
  if (!binary) {
    *out = std::move(text);
    return true;
  }
  text.resize((text.size() + 3) / 4 * 4,
              ' ');  // chunks are 4-byte aligned, JSON padded with spaces
  const std::string_view rest = bytes.substr(20 + json_length);
  const uint64_t total = 20 + text.size() + rest.size();
  if (total > UINT32_MAX) return false;
  const auto u32 = [](uint64_t v) {
    const uint32_t w = static_cast<uint32_t>(v);
    return std::string(reinterpret_cast<const char*>(&w), 4);
  };
  *out = std::string(bytes.substr(0, 8)) + u32(total) + u32(text.size()) + "JSON" + text +
         std::string(rest);
  return true;
}

}  // namespace mocapdb::importers::gltf_detail
