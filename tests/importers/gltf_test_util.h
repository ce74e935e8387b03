// Builds small glTF files in tests, decodes accessors independently of tinygltf, and checks the
// importer's errors.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mocapdb/importers/gltf.h"

namespace mocapdb::testing {

// Importing `text` as `file` fails with a message that starts with the file and holds `needle`.
inline void ExpectGltfError(const std::string& text, const std::string& file,
                            const std::string& needle) {
  std::vector<runtime::Clip> clips;
  const runtime::Status s = importers::ReadGltf(text, file, {}, &clips);
  ASSERT_FALSE(s.ok()) << needle;
  EXPECT_EQ(s.message().rfind(file + ": ", 0), 0u) << s.message();
  EXPECT_NE(s.message().find(needle), std::string::npos) << s.message();
}

inline std::string Base64(const std::vector<uint8_t>& in) {
  static const char* kChars = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < in.size(); i += 3) {
    uint32_t v = uint32_t(in[i]) << 16;
    if (i + 1 < in.size()) v |= uint32_t(in[i + 1]) << 8;
    if (i + 2 < in.size()) v |= in[i + 2];
    out += kChars[(v >> 18) & 63];
    out += kChars[(v >> 12) & 63];
    out += i + 1 < in.size() ? kChars[(v >> 6) & 63] : '=';
    out += i + 2 < in.size() ? kChars[v & 63] : '=';
  }
  return out;
}

inline std::vector<uint8_t> Unbase64(const std::string& in) {
  std::vector<uint8_t> out;
  uint32_t acc = 0;
  int bits = 0;
  for (char c : in) {
    int v = -1;
    if (c >= 'A' && c <= 'Z') v = c - 'A';
    if (c >= 'a' && c <= 'z') v = c - 'a' + 26;
    if (c >= '0' && c <= '9') v = c - '0' + 52;
    if (c == '+') v = 62;
    if (c == '/') v = 63;
    if (v < 0) continue;
    acc = (acc << 6) | uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(uint8_t(acc >> bits));
    }
  }
  return out;
}

// Reads accessor `index` of a parsed glTF with embedded buffers as floats (float data only).
inline std::vector<float> DecodeFloatAccessor(const nlohmann::json& gltf, int index) {
  const auto& a = gltf["accessors"][index];
  const auto& view = gltf["bufferViews"][a["bufferView"].get<int>()];
  const std::string uri = gltf["buffers"][view["buffer"].get<int>()]["uri"];
  const std::vector<uint8_t> buffer = Unbase64(uri.substr(uri.find(',') + 1));
  const std::string type = a["type"];
  const size_t comps = type == "SCALAR" ? 1 : type == "VEC3" ? 3 : 4;
  const size_t offset = view.value("byteOffset", 0) + a.value("byteOffset", 0);
  const size_t stride = view.value("byteStride", 0) ? view.value("byteStride", 0) : comps * 4;
  std::vector<float> out(a["count"].get<size_t>() * comps);
  for (size_t i = 0; i < a["count"].get<size_t>(); ++i) {
    std::memcpy(&out[i * comps], buffer.data() + offset + i * stride, comps * 4);
  }
  return out;
}

// A one-buffer glTF under construction.
struct GltfBuilder {
  nlohmann::json j = {{"asset", {{"version", "2.0"}}},
                      {"nodes", nlohmann::json::array()},
                      {"accessors", nlohmann::json::array()},
                      {"bufferViews", nlohmann::json::array()},
                      {"animations", nlohmann::json::array()}};
  std::vector<uint8_t> bin;

  int AddFloats(const std::vector<float>& v, const std::string& type, int component_type = 5126) {
    const size_t comps = type == "SCALAR" ? 1 : type == "VEC3" ? 3 : 4;
    std::vector<uint8_t> bytes(v.size() * 4);
    std::memcpy(bytes.data(), v.data(), bytes.size());
    const int index = AddBytes(bytes, type, component_type, v.size() / comps);
    if (type == "SCALAR") {
      j["accessors"][index]["min"] = {v.front()};
      j["accessors"][index]["max"] = {v.back()};
    }
    return index;
  }
  // An accessor of `count` elements over its own buffer view holding `bytes` (4-byte aligned).
  int AddBytes(const std::vector<uint8_t>& bytes, const std::string& type, int component_type,
               size_t count, bool normalized = false) {
    while (bin.size() % 4) bin.push_back(0);
    const size_t offset = bin.size();
    bin.insert(bin.end(), bytes.begin(), bytes.end());
    j["bufferViews"].push_back(
        {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes.size()}});
    nlohmann::json acc = {{"bufferView", j["bufferViews"].size() - 1},
                          {"componentType", component_type},
                          {"count", count},
                          {"type", type}};
    if (normalized) acc["normalized"] = true;
    j["accessors"].push_back(acc);
    return int(j["accessors"].size()) - 1;
  }
  int AddNode(const std::string& name) {
    j["nodes"].push_back({{"name", name}});
    return int(j["nodes"].size()) - 1;
  }
  // One animation with one sampler per (node, path, times, values, interpolation).
  struct Channel {
    int node;
    std::string path;
    std::vector<float> times;
    std::vector<float> values;
    std::string interpolation = "LINEAR";
  };
  void AddAnimation(const std::string& name, const std::vector<Channel>& channels) {
    nlohmann::json anim = {{"name", name},
                           {"samplers", nlohmann::json::array()},
                           {"channels", nlohmann::json::array()}};
    for (const Channel& c : channels) {
      const int in = AddFloats(c.times, "SCALAR");
      const int out = AddFloats(c.values, c.path == "rotation" ? "VEC4" : "VEC3");
      anim["samplers"].push_back(
          {{"input", in}, {"output", out}, {"interpolation", c.interpolation}});
      anim["channels"].push_back({{"sampler", anim["samplers"].size() - 1},
                                  {"target", {{"node", c.node}, {"path", c.path}}}});
    }
    j["animations"].push_back(anim);
  }
  std::string Gltf() const {
    nlohmann::json out = j;
    if (!out.contains("buffers")) out["buffers"] = nlohmann::json::array();
    out["buffers"].insert(
        out["buffers"].begin(),
        nlohmann::json::object({{"byteLength", bin.size()},
                                {"uri", "data:application/octet-stream;base64," + Base64(bin)}}));
    return out.dump();
  }
  // Buffer 0 is the binary chunk; buffers in `j` (if any) follow it.
  std::string Glb() const {
    nlohmann::json out = j;
    if (!out.contains("buffers")) out["buffers"] = nlohmann::json::array();
    out["buffers"].insert(out["buffers"].begin(),
                          nlohmann::json::object({{"byteLength", bin.size()}}));
    std::string json = out.dump();
    while (json.size() % 4) json += ' ';
    std::vector<uint8_t> payload = bin;
    while (payload.size() % 4) payload.push_back(0);
    std::string glb;
    auto u32 = [&glb](uint32_t v) { glb.append(reinterpret_cast<const char*>(&v), 4); };
    glb += "glTF";
    u32(2);
    u32(uint32_t(12 + 8 + json.size() + 8 + payload.size()));
    u32(uint32_t(json.size()));
    glb += "JSON";
    glb += json;
    u32(uint32_t(payload.size()));
    glb += std::string("BIN\0", 4);
    glb.append(reinterpret_cast<const char*>(payload.data()), payload.size());
    return glb;
  }
};

}  // namespace mocapdb::testing
