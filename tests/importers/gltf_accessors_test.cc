// Accessor forms that exporters write besides plain float views: sparse accessors (with and
// without a base view) and normalized integer rotations of every width.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include "gltf_test_util.h"
#include "mocapdb/importers/gltf.h"

namespace mocapdb::importers {
namespace {

using runtime::Clip;
using runtime::Status;
using testing::ExpectGltfError;
using testing::GltfBuilder;

template <typename T>
std::vector<uint8_t> Bytes(const std::vector<T>& v) {
  std::vector<uint8_t> out(v.size() * sizeof(T));
  std::memcpy(out.data(), v.data(), out.size());
  return out;
}

// A buffer view of its own holding `bytes` (4-byte aligned), with no accessor.
int AddView(GltfBuilder& b, const std::vector<uint8_t>& bytes) {
  while (b.bin.size() % 4) b.bin.push_back(0);
  const size_t offset = b.bin.size();
  b.bin.insert(b.bin.end(), bytes.begin(), bytes.end());
  b.j["bufferViews"].push_back(
      {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes.size()}});
  return int(b.j["bufferViews"].size()) - 1;
}

// One node translated over 4 frames at 10 fps; the output accessor is made sparse: `base` (empty:
// no base view, zeros) with the elements at `indices` replaced by `values`.
std::string SparseTranslation(const std::vector<float>& base, const std::vector<uint16_t>& indices,
                              const std::vector<float>& values, int index_type = 5123) {
  GltfBuilder b;
  b.AddNode("root");
  b.AddAnimation("a", {{0, "translation", {0.0f, 0.1f, 0.2f, 0.3f}, std::vector<float>(12, 0)}});
  nlohmann::json& out = b.j["accessors"][1];
  if (base.empty()) {
    out.erase("bufferView");
  } else {
    out["bufferView"] = AddView(b, Bytes(base));
  }
  const std::vector<uint8_t> index_bytes =
      index_type == 5121   ? Bytes(std::vector<uint8_t>(indices.begin(), indices.end()))
      : index_type == 5125 ? Bytes(std::vector<uint32_t>(indices.begin(), indices.end()))
                           : Bytes(indices);
  out["sparse"] = {
      {"count", indices.size()},
      {"indices", {{"bufferView", AddView(b, index_bytes)}, {"componentType", index_type}}},
      {"values", {{"bufferView", AddView(b, Bytes(values))}}}};
  return b.Gltf();
}

TEST(GltfAccessors, SparseValuesReplaceTheBaseView) {
  const std::vector<float> base = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  for (const int index_type : {5121, 5123, 5125}) {  // unsigned byte, short and int indices
    std::vector<Clip> clips;
    const Status s =
        ReadGltf(SparseTranslation(base, {1, 3}, {-1, -2, -3, 0.5f, -0.0f, 1e-40f}, index_type),
                 "sparse.gltf", {}, &clips);
    ASSERT_TRUE(s.ok()) << s.message();
    ASSERT_EQ(clips.size(), 1u);
    ASSERT_EQ(clips[0].frame_count, 4);  // the keys are uniform: copied, not resampled
    const std::vector<float> expected = {1, 2, 3, -1, -2, -3, 7, 8, 9, 0.5f, -0.0f, 1e-40f};
    ASSERT_EQ(clips[0].values.size(), expected.size());
    // Bit for bit: -0 and the denormal too.
    EXPECT_EQ(std::memcmp(clips[0].values.data(), expected.data(), expected.size() * 4), 0);
  }
}

TEST(GltfAccessors, SparseWithoutABaseViewStartsFromZeros) {
  std::vector<Clip> clips;
  const Status s = ReadGltf(SparseTranslation({}, {2}, {4, 5, 6}), "sparse.gltf", {}, &clips);
  ASSERT_TRUE(s.ok()) << s.message();
  ASSERT_EQ(clips.size(), 1u);
  EXPECT_EQ(clips[0].values, (std::vector<float>{0, 0, 0, 0, 0, 0, 4, 5, 6, 0, 0, 0}));
}

TEST(GltfAccessors, DamagedSparseAccessorsAreErrors) {
  const std::vector<float> base(12, 1.0f);
  ExpectGltfError(SparseTranslation(base, {1, 7}, {0, 0, 0, 0, 0, 0}), "sparse.gltf",
                  "sparse index 7 out of range");
  std::string text = SparseTranslation(base, {1}, {0, 0, 0});
  nlohmann::json j = nlohmann::json::parse(text);
  j["accessors"][1]["sparse"]["count"] = 5;  // more than the accessor's 4 elements
  ExpectGltfError(j.dump(), "sparse.gltf", "sparse count 5 out of range");
  j = nlohmann::json::parse(text);
  j["accessors"][1]["sparse"]["count"] = 3;  // the views hold one index and one value
  ExpectGltfError(j.dump(), "sparse.gltf", "reach past the end of buffer view");
  j = nlohmann::json::parse(text);
  j["accessors"][1]["sparse"]["indices"]["componentType"] = 5122;  // signed short
  ExpectGltfError(j.dump(), "sparse.gltf", "sparse indices must be unsigned integers");
  j = nlohmann::json::parse(text);
  j["accessors"][1]["sparse"]["values"]["bufferView"] = 99;
  ExpectGltfError(j.dump(), "sparse.gltf", "sparse values: buffer view 99 does not exist");
}

// Rotation keys as normalized integers of each width (glTF allows all four for rotations), read
// as the spec converts them: c / 127 (at least -1), c / 255, c / 32767 (at least -1), c / 65535.
TEST(GltfAccessors, NormalizedRotationsOfEveryWidth) {
  struct Case {
    int component_type;
    std::vector<uint8_t> bytes;  // two keys of four components
    std::vector<float> expected;
  };
  const auto shorts = [](std::vector<int16_t> v) { return Bytes(v); };
  const auto ushorts = [](std::vector<uint16_t> v) { return Bytes(v); };
  const Case cases[] = {
      {5120,
       {0, 0, 0, 127, uint8_t(int8_t(-128)), 0, uint8_t(int8_t(-127)), 64},
       {0, 0, 0, 1, -1, 0, -1, 64.0f / 127.0f}},
      {5121, {0, 0, 0, 255, 255, 0, 0, 128}, {0, 0, 0, 1, 1, 0, 0, 128.0f / 255.0f}},
      {5122,
       shorts({0, 0, 0, 32767, -32768, 0, -32767, 100}),
       {0, 0, 0, 1, -1, 0, -1, 100.0f / 32767.0f}},
      {5123,
       ushorts({0, 0, 0, 65535, 65535, 0, 0, 1000}),
       {0, 0, 0, 1, 1, 0, 0, 1000.0f / 65535.0f}},
  };
  for (const Case& c : cases) {
    GltfBuilder b;
    b.AddNode("root");
    b.AddAnimation("a", {{0, "rotation", {0.0f, 0.5f}, {0, 0, 0, 1, 0, 0, 0, 1}}});
    const int view = AddView(b, c.bytes);
    nlohmann::json& out = b.j["accessors"][1];
    out["bufferView"] = view;
    out["componentType"] = c.component_type;
    out["normalized"] = true;
    std::vector<Clip> clips;
    const Status s = ReadGltf(b.Gltf(), "normalized.gltf", {}, &clips);
    ASSERT_TRUE(s.ok()) << c.component_type << ": " << s.message();
    ASSERT_EQ(clips.size(), 1u);
    EXPECT_EQ(clips[0].values, c.expected) << c.component_type;
    // Not normalized, the same integers are refused: glTF only allows normalized ones here.
    out["normalized"] = false;
    ExpectGltfError(b.Gltf(), "normalized.gltf", "is neither float nor a normalized integer");
  }
}

}  // namespace
}  // namespace mocapdb::importers
