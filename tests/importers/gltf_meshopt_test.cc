// glTF buffer views compressed with EXT_meshopt_compression: files built here with
// meshoptimizer's encoders, and files written by gltfpack (tests/data/gltfpack/README.md).
#include <gtest/gtest.h>
#include <meshoptimizer.h>

#include <cmath>
#include <cstring>
#include <map>

#include "gltf_test_util.h"
#include "mocapdb/importers/gltf.h"
#include "test_data.h"

namespace mocapdb::importers {
namespace {

using testing::GltfBuilder;

constexpr int kFrames = 40;

// What a filtered view stores before the filter is undone: the encoder's output.
struct Filtered {
  std::string filter;
  std::vector<uint8_t> encoded;
};

// `b` with every buffer view compressed (ATTRIBUTES, the accessor's element as the stride) into
// buffer 0, decoding into placeholder buffer 1, as gltfpack writes it; views in `filtered` are
// compressed from their encoded bytes under their filter.
GltfBuilder Compress(const GltfBuilder& b, const std::map<int, Filtered>& filtered = {}) {
  GltfBuilder out = b;
  out.bin.clear();
  out.j["buffers"] = nlohmann::json::array({nlohmann::json::object(
      {{"byteLength", b.bin.size()},
       {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}})});
  out.j["extensionsUsed"] = {"EXT_meshopt_compression"};
  out.j["extensionsRequired"] = {"EXT_meshopt_compression"};
  for (const auto& a : b.j["accessors"]) {
    const int view = a["bufferView"];
    nlohmann::json& v = out.j["bufferViews"][view];
    const size_t count = a["count"];
    const size_t stride = v["byteLength"].get<size_t>() / count;
    const uint8_t* plain = b.bin.data() + v["byteOffset"].get<size_t>();
    const auto f = filtered.find(view);
    if (f != filtered.end()) plain = f->second.encoded.data();
    std::vector<uint8_t> packed(meshopt_encodeVertexBufferBound(count, stride));
    packed.resize(meshopt_encodeVertexBuffer(packed.data(), packed.size(), plain, count, stride));
    while (out.bin.size() % 4) out.bin.push_back(0);
    nlohmann::json ext = {{"buffer", 0},
                          {"byteOffset", out.bin.size()},
                          {"byteLength", packed.size()},
                          {"byteStride", stride},
                          {"count", count},
                          {"mode", "ATTRIBUTES"}};
    if (f != filtered.end()) ext["filter"] = f->second.filter;
    out.bin.insert(out.bin.end(), packed.begin(), packed.end());
    v["buffer"] = 1;
    v["extensions"] = {{"EXT_meshopt_compression", ext}};
  }
  return out;
}

std::vector<Clip> Read(const std::string& bytes, const std::string& name) {
  std::vector<Clip> clips;
  const Status s = ReadGltf(bytes, name, {}, &clips);
  EXPECT_TRUE(s.ok()) << name << ": " << s.message();
  return clips;
}

void ExpectSameClips(const std::vector<Clip>& a, const std::vector<Clip>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].frame_count, b[i].frame_count);
    ASSERT_EQ(a[i].values.size(), b[i].values.size());
    EXPECT_EQ(std::memcmp(a[i].values.data(), b[i].values.data(), a[i].values.size() * 4), 0)
        << a[i].name;
  }
}

// A root that moves and turns, and a child that turns, at 30 fps.
struct Motion {
  std::vector<float> times, translations, rotations;
};
Motion MakeMotion() {
  Motion m;
  for (int f = 0; f < kFrames; ++f) {
    const float t = static_cast<float>(f) / 30.0f, a = 0.7f * std::sin(t * 3);
    m.times.push_back(t);
    m.translations.insert(m.translations.end(), {t * 1.5f, 0.9f + 0.05f * std::cos(t * 6), -t});
    m.rotations.insert(m.rotations.end(), {0, std::sin(a / 2), 0, std::cos(a / 2)});
  }
  return m;
}

GltfBuilder TwoNodes() {
  GltfBuilder b;
  b.AddNode("root");
  b.AddNode("child");
  b.j["nodes"][0]["children"] = {1};
  return b;
}

TEST(GltfMeshopt, CompressedViewsReadAsTheirPlainBytes) {
  const Motion m = MakeMotion();
  GltfBuilder b = TwoNodes();
  b.AddAnimation(
      "move", {{0, "translation", m.times, m.translations}, {1, "rotation", m.times, m.rotations}});
  const std::vector<Clip> plain = Read(b.Gltf(), "plain.gltf");
  const GltfBuilder packed = Compress(b);
  EXPECT_LT(packed.bin.size(), b.bin.size());
  ExpectSameClips(Read(packed.Gltf(), "packed.gltf"), plain);
  ExpectSameClips(Read(packed.Glb(), "packed.glb"), plain);
}

// gltfpack -cc: rotations as 16-bit quaternions under the QUATERNION filter, translations under
// EXPONENTIAL. The file decodes to what the filters give back, which is the motion quantized.
TEST(GltfMeshopt, FiltersAreUndone) {
  const Motion m = MakeMotion();
  std::vector<uint8_t> quat(kFrames * 8), exp(kFrames * 12);
  meshopt_encodeFilterQuat(quat.data(), kFrames, 8, 12, m.rotations.data());
  meshopt_encodeFilterExp(exp.data(), kFrames, 12, 15, m.translations.data());
  std::vector<uint8_t> quat_plain = quat, exp_plain = exp;
  meshopt_decodeFilterQuat(quat_plain.data(), kFrames, 8);
  meshopt_decodeFilterExp(exp_plain.data(), kFrames, 12);

  GltfBuilder b = TwoNodes();
  const int times = b.AddFloats(m.times, "SCALAR");
  const int translations = b.AddBytes(exp_plain, "VEC3", 5126, kFrames);
  const int rotations = b.AddBytes(quat_plain, "VEC4", 5122, kFrames, true);
  b.j["animations"] = {
      {{"samplers",
        {{{"input", times}, {"output", translations}}, {{"input", times}, {"output", rotations}}}},
       {"channels",
        {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}},
         {{"sampler", 1}, {"target", {{"node", 1}, {"path", "rotation"}}}}}}}};
  const std::vector<Clip> plain = Read(b.Gltf(), "plain.gltf");
  const GltfBuilder packed =
      Compress(b, {{b.j["accessors"][translations]["bufferView"], {"EXPONENTIAL", exp}},
                   {b.j["accessors"][rotations]["bufferView"], {"QUATERNION", quat}}});
  const std::vector<Clip> clips = Read(packed.Glb(), "packed.glb");
  ExpectSameClips(clips, plain);
  ASSERT_EQ(clips.size(), 1u);
  // And what the filters gave back is the motion, to their precision (a check that the filter
  // was applied: the encoded bytes read as they are would be far off).
  const Clip& c = clips[0];
  const int per_frame = static_cast<int>(c.values.size()) / c.frame_count;
  float worst = 0;
  for (int f = 0; f < kFrames; ++f) {
    for (int k = 0; k < 3; ++k) {
      worst = std::max(worst, std::fabs(c.values[f * per_frame + k] - m.translations[f * 3 + k]));
    }
  }
  EXPECT_LT(worst, 1e-3f);
}

// The file, its compressed views' JSON changed by `edit`.
std::string Edited(const GltfBuilder& packed, int view,
                   const std::function<void(nlohmann::json&)>& edit) {
  GltfBuilder damaged = packed;
  edit(damaged.j["bufferViews"][view]["extensions"]["EXT_meshopt_compression"]);
  return damaged.Glb();
}

void ExpectError(const std::string& bytes, const std::string& needle) {
  testing::ExpectGltfError(bytes, "x.glb", needle);
}

TEST(GltfMeshoptErrors, DamagedOrInconsistentViewsAreReported) {
  const Motion m = MakeMotion();
  GltfBuilder b = TwoNodes();
  b.AddAnimation("move", {{0, "translation", m.times, m.translations}});
  const GltfBuilder packed = Compress(b);
  const int view = 1;  // the translations
  const std::string where = "buffer view 1 (meshopt compressed): ";
  ExpectError(Edited(packed, view, [](nlohmann::json& e) { e["byteLength"] = 20; }),
              where + "the compressed data is damaged");
  ExpectError(Edited(packed, view, [](nlohmann::json& e) { e["count"] = kFrames - 1; }),
              where + "39 elements of 12 bytes do not make the view's byteLength 480");
  ExpectError(Edited(packed, view, [](nlohmann::json& e) { e["mode"] = "POINTS"; }),
              where + "unknown mode 'POINTS'");
  ExpectError(Edited(packed, view, [](nlohmann::json& e) { e["filter"] = "QUATERNION"; }),
              where + "filter QUATERNION with byteStride 12");
  ExpectError(Edited(packed, view, [](nlohmann::json& e) { e["byteOffset"] = 1 << 20; }),
              where + "compressed bytes [1048576, +");
  ExpectError(Edited(packed, view, [](nlohmann::json& e) { e.erase("count"); }),
              where + "has no count");
  ExpectError(Edited(packed, view, [](nlohmann::json& e) { e["buffer"] = 7; }),
              where + "compressed data in buffer 7, which does not exist");
  // A damaged header byte: the first byte of a stream gives its version.
  GltfBuilder bad_header = packed;
  bad_header
      .bin[packed.j["bufferViews"][view]["extensions"]["EXT_meshopt_compression"]["byteOffset"]
               .get<size_t>()] = 0x31;
  ExpectError(bad_header.Glb(), where + "a bitstream version the installed meshoptimizer");
  // A few bytes that claim a view of 400 MB: refused before any memory is committed.
  GltfBuilder huge = packed;
  huge.j["bufferViews"][view]["byteLength"] = 12 * 33'333'333;
  ExpectError(Edited(huge, view, [](nlohmann::json& e) { e["count"] = 33'333'333; }),
              where + "399999996 bytes decoded from");
}

// Real files: gltfpack 0.18 (Debian's) run on the bundled walk_004.gltf, with and without
// compression, and with its filters (tests/data/gltfpack/README.md).
std::vector<Clip> ReadFile(const std::string& name) {
  const std::string path = testing::TestData("gltfpack/" + name);
  std::vector<Clip> clips;
  const Status s = ReadGltfFile(path, {}, &clips);
  EXPECT_TRUE(s.ok()) << s.message();
  return clips;
}

TEST(GltfMeshopt, GltfpackFilesReadAsTheMotionTheyQuantize) {
  const std::vector<Clip> quantized = ReadFile("walk_004_q.gltf");   // KHR_mesh_quantization
  const std::vector<Clip> compressed = ReadFile("walk_004_c.gltf");  // + meshopt, no filters
  const std::vector<Clip> filtered = ReadFile("walk_004_cc.glb");    // + QUATERNION, EXPONENTIAL
  ExpectSameClips(compressed, quantized);
  std::vector<Clip> original;
  ASSERT_TRUE(ReadGltfFile(testing::Assets("gltf/walk_004.gltf"), {}, &original).ok());
  ASSERT_EQ(filtered.size(), 1u);
  ASSERT_EQ(original.size(), 1u);
  ASSERT_EQ(filtered[0].values.size(), original[0].values.size());
  // gltfpack keeps 12 bits of a rotation, and 16 of a translation's mantissa with one exponent
  // shared by the clip's translations: the motion comes back to about a thousandth (of a unit
  // quaternion; of the largest translation).
  const Clip& c = original[0];
  const size_t channels = c.skeleton.channels.size();
  float extent = 0;
  for (size_t i = 0; i < c.values.size(); ++i) {
    if (runtime::IsTranslation(c.skeleton.channels[i % channels])) {
      extent = std::max(extent, std::fabs(c.values[i]));
    }
  }
  float worst = 0;
  for (size_t i = 0; i < c.values.size(); ++i) {
    const bool translation = runtime::IsTranslation(c.skeleton.channels[i % channels]);
    const float error = std::fabs(filtered[0].values[i] - c.values[i]);
    worst = std::max(worst, translation ? error / extent : error);
  }
  EXPECT_LT(worst, 2e-3f);
  EXPECT_GT(worst, 0.0f);  // quantized: not the original's floats
}

}  // namespace
}  // namespace mocapdb::importers
