#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "gltf_test_util.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/gltf.h"
#include "mocapdb/runtime/kinematics.h"
#include "test_data.h"

namespace mocapdb::importers {
namespace {

using runtime::ChannelType;
using testing::GltfBuilder;

int ChannelIndex(const Clip& clip, int joint, ChannelType type) {
  const auto& sk = clip.skeleton;
  for (uint32_t c = sk.channel_begin[joint]; c < sk.channel_begin[joint + 1]; ++c) {
    if (sk.channels[c] == type) return static_cast<int>(c);
  }
  return -1;
}

TEST(GltfSharedData, FoxAnimationsJointsAndDurations) {
  MOCAPDB_REQUIRE_SHARED_DATA("gltf/Fox.gltf");
  std::vector<Clip> clips;
  const Status s = ReadGltfFile(testing::SharedData("gltf/Fox.gltf"), {}, &clips);
  ASSERT_TRUE(s.ok()) << s.message();
  ASSERT_EQ(clips.size(), 3u);
  EXPECT_EQ(clips[0].name, "Survey");
  EXPECT_EQ(clips[1].name, "Walk");
  EXPECT_EQ(clips[2].name, "Run");
  for (const Clip& c : clips) EXPECT_EQ(c.skeleton.joint_count(), 25);  // 24 and their root node
  EXPECT_TRUE(clips[0].skeleton == clips[2].skeleton);
  // Survey and Walk: uniform 24 fps keys, imported as they are.
  EXPECT_EQ(clips[0].frame_count, 83);
  EXPECT_NEAR(clips[0].duration(), 3.4166667, 1e-5);
  EXPECT_NEAR(clips[0].fps(), 24.0, 1e-3);
  EXPECT_EQ(clips[0].FindLabel("gltf_resampled_fps"), nullptr);
  EXPECT_EQ(clips[1].frame_count, 18);
  EXPECT_NEAR(clips[1].duration(), 0.7083333, 1e-5);
  // Run's 25 keys over 1.158 s are not evenly spaced: resampled at 30 fps.
  ASSERT_NE(clips[2].FindLabel("gltf_resampled_fps"), nullptr);
  EXPECT_EQ(*clips[2].FindLabel("gltf_resampled_fps"), "30");
  EXPECT_NEAR(clips[2].duration(), 1.1666667, 1e-5);  // 36 frames cover the 1.158 s
  EXPECT_EQ(clips[2].frame_count, 36);
}

// Every keyframe value of Survey against the file decoded here without tinygltf.
TEST(GltfSharedData, FoxSurveyKeyframesMatchIndependentDecode) {
  MOCAPDB_REQUIRE_SHARED_DATA("gltf/Fox.gltf");
  std::vector<Clip> clips;
  ASSERT_TRUE(ReadGltfFile(testing::SharedData("gltf/Fox.gltf"), {}, &clips).ok());
  std::ifstream in(testing::SharedData("gltf/Fox.gltf"));
  const nlohmann::json gltf = nlohmann::json::parse(in);
  const auto& anim = gltf["animations"][0];
  const Clip& clip = clips[0];
  int checked = 0;
  for (const auto& ch : anim["channels"]) {
    const auto& sampler = anim["samplers"][ch["sampler"].get<int>()];
    const std::string path = ch["target"]["path"];
    const std::string node_name = gltf["nodes"][ch["target"]["node"].get<int>()]["name"];
    const int joint = clip.skeleton.FindJoint(node_name);
    ASSERT_GE(joint, 0) << node_name;
    const std::vector<float> times = testing::DecodeFloatAccessor(gltf, sampler["input"]);
    const std::vector<float> values = testing::DecodeFloatAccessor(gltf, sampler["output"]);
    const int width = path == "rotation" ? 4 : 3;
    const ChannelType first = path == "rotation"      ? ChannelType::kQuaternionX
                              : path == "translation" ? ChannelType::kTranslationX
                                                      : ChannelType::kScaleX;
    const int c0 = ChannelIndex(clip, joint, first);
    ASSERT_GE(c0, 0) << node_name << " " << path;
    ASSERT_EQ(times.size(), size_t(clip.frame_count));
    for (int f = 0; f < clip.frame_count; ++f) {
      for (int k = 0; k < width; ++k) {
        const float expected = values[f * width + k];
        const float got = clip.frame(f)[c0 + k];
        ASSERT_EQ(std::memcmp(&expected, &got, 4), 0) << node_name << " " << path << " key " << f;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(GltfSharedData, RiggedSimpleAndFigure) {
  MOCAPDB_REQUIRE_SHARED_DATA("gltf/RiggedSimple.gltf");
  std::vector<Clip> clips;
  ASSERT_TRUE(ReadGltfFile(testing::SharedData("gltf/RiggedSimple.gltf"), {}, &clips).ok());
  ASSERT_EQ(clips.size(), 1u);
  EXPECT_EQ(clips[0].skeleton.joint_count(), 4);  // Z_UP and Armature, then the skin's 2
  EXPECT_EQ(clips[0].frame_count, 50);
  ASSERT_NE(clips[0].FindLabel("gltf_start_time"), nullptr);  // keys start at 1/24 s
  EXPECT_NEAR(std::stod(*clips[0].FindLabel("gltf_start_time")), 0.0416666, 1e-5);
  int translation = 0, rotation = 0, scale = 0;
  for (ChannelType t : clips[0].skeleton.channels) {
    translation += runtime::IsTranslation(t);
    rotation += runtime::IsQuaternion(t);
    scale += runtime::IsScale(t);
  }
  EXPECT_GT(translation, 0);
  EXPECT_GT(rotation, 0);
  EXPECT_GT(scale, 0);

  ASSERT_TRUE(ReadGltfFile(testing::SharedData("gltf/RiggedFigure.gltf"), {}, &clips).ok());
  ASSERT_EQ(clips.size(), 1u);
  EXPECT_EQ(clips[0].skeleton.joint_count(), 21);  // Z_UP and Armature, then the skin's 19
  EXPECT_EQ(clips[0].skeleton.joint_names[0], "Z_UP");
  EXPECT_NEAR(clips[0].duration(), 1.25, 1e-6);
}

GltfBuilder OneNodeBuilder() {
  GltfBuilder b;
  b.AddNode("root");
  b.j["nodes"][0]["translation"] = {5, 6, 7};
  return b;
}

// A constant channel left one key and a sparsely keyed one beside a channel keyed every frame but
// one (where it holds still: exporters drop such keys): the frames are the grid all keys lie on,
// every key exact.
TEST(Gltf, SparseTracksOnTheKeyGridAreNotResampled) {
  for (const float sparse_end : {6.0f / 24, 0.23f}) {  // on the grid; between its frames
    GltfBuilder b = OneNodeBuilder();
    b.AddNode("constant");
    b.AddNode("sparse");
    b.j["nodes"][0]["children"] = {1, 2};
    std::vector<float> times, dense, all;
    for (int f = 0; f < 10; ++f) {
      const float x = f == 4 ? std::sin(3.0f) : std::sin(float(f));  // still from frame 3 to 5
      all.insert(all.end(), {f == 5 ? std::sin(3.0f) : x, 2.0f * float(f), 0.1f});
      if (f == 4) continue;  // dropped
      times.push_back(float(f) / 24);
      dense.insert(dense.end(), all.end() - 3, all.end());
    }
    b.AddAnimation("a", {{0, "translation", times, dense},
                         {1, "rotation", {2.0f / 24}, {0.0f, 0.6f, 0.0f, 0.8f}},
                         {2, "translation", {0.0f, sparse_end}, {0, 0, 0, 12, 6, 0}}});
    std::vector<Clip> clips;
    const Status s = ReadGltf(b.Gltf(), "mem.gltf", {}, &clips);
    ASSERT_TRUE(s.ok()) << s.message();
    const Clip& c = clips[0];
    const int tx = ChannelIndex(c, 0, ChannelType::kTranslationX);
    const int qy = ChannelIndex(c, 1, ChannelType::kQuaternionY);
    const int sx = ChannelIndex(c, 2, ChannelType::kTranslationX);
    ASSERT_GE(tx, 0);
    ASSERT_GE(qy, 0);
    ASSERT_GE(sx, 0);
    if (sparse_end != 0.23f) {
      EXPECT_EQ(c.FindLabel("gltf_resampled_fps"), nullptr);
      ASSERT_EQ(c.frame_count, 10);
      EXPECT_NEAR(c.frame_time, 1.0 / 24, 1e-7);
      for (int f = 0; f < 10; ++f) {
        EXPECT_EQ(c.frame(f)[tx], all[size_t(f) * 3]) << f;  // bit for bit, the dropped key too
        EXPECT_EQ(c.frame(f)[qy], 0.6f) << f;                // held before and after its key
      }
      EXPECT_FLOAT_EQ(c.frame(3)[sx], 6.0f);  // halfway between the sparse track's keys
      EXPECT_EQ(c.frame(6)[sx], 12.0f);
      EXPECT_EQ(c.frame(9)[sx], 12.0f);
    } else {  // a key off the grid: resampled
      EXPECT_EQ(*c.FindLabel("gltf_resampled_fps"), "30");
      EXPECT_EQ(c.frame_count, 13);  // 0.375 s at 30 fps
    }
  }
  // Keys so uneven that their shortest interval would make a grid mostly of missing points:
  // resampled (the next test's keys, at 0, 0.5 and 2 s, are such keys too).
  GltfBuilder b = OneNodeBuilder();
  b.AddAnimation("a", {{0, "translation", {0.0f, 0.1f, 0.2f, 1.0f}, std::vector<float>(12, 1)}});
  std::vector<Clip> clips;
  ASSERT_TRUE(ReadGltf(b.Gltf(), "mem.gltf", {}, &clips).ok());
  EXPECT_EQ(*clips[0].FindLabel("gltf_resampled_fps"), "30");
}

TEST(Gltf, NonUniformKeysAreResampledWithEachInterpolation) {
  for (const std::string interp : {"LINEAR", "STEP", "CUBICSPLINE"}) {
    GltfBuilder b = OneNodeBuilder();
    std::vector<float> values = {0, 1, 0, 0, 4, 0, 0, 10, 0};
    if (interp == "CUBICSPLINE") {  // in-tangent, value, out-tangent per key, all tangents zero
      std::vector<float> cubic;
      for (int k = 0; k < 3; ++k) {
        cubic.insert(cubic.end(), {0, 0, 0});
        cubic.insert(cubic.end(), values.begin() + 3 * k, values.begin() + 3 * k + 3);
        cubic.insert(cubic.end(), {0, 0, 0});
      }
      values = cubic;
    }
    b.AddAnimation("a", {{0, "translation", {0.0f, 0.5f, 2.0f}, values, interp}});
    std::vector<Clip> clips;
    const Status s = ReadGltf(b.Gltf(), "mem.gltf", {}, &clips);
    ASSERT_TRUE(s.ok()) << s.message();
    const Clip& c = clips[0];
    EXPECT_EQ(c.frame_count, 61);  // 2 s at 30 fps
    EXPECT_EQ(*c.FindLabel("gltf_resampled_fps"), "30");
    EXPECT_FLOAT_EQ(c.frame(15)[1], 4.0f) << interp;  // t = 0.5 hits a key
    // t = 1.0 is a third of the way from the key at 0.5 (4) to the key at 2.0 (10).
    // Cubic Hermite with zero tangents at s = 1/3 weighs the next key by 3s^2 - 2s^3 = 7/27.
    const float at_1 = c.frame(30)[1];
    const float expected = interp == "STEP"     ? 4.0f
                           : interp == "LINEAR" ? 6.0f
                                                : 4.0f + 6.0f * 7 / 27;
    EXPECT_NEAR(at_1, expected, 1e-5) << interp;
    EXPECT_EQ(c.frame(60)[1], 10.0f);
    EXPECT_EQ(c.frame(30)[0], 0.0f);  // x stays at its keys' value
  }
}

// A skin's joints hang below nodes that are no joints (a Blender "Armature" turning a Z-up scene
// and scaling centimetres to metres): those nodes become joints without channels, so the joints'
// poses are the scene's, as glTF defines them.
TEST(Gltf, NodesAboveASkinAreJointsWithoutChannels) {
  GltfBuilder b;
  const float h = std::sqrt(0.5f);
  b.AddNode("Armature");  // 90 degrees about x: the skin's +y goes to +z; and centimetres
  b.j["nodes"][0]["rotation"] = {h, 0, 0, h};
  b.j["nodes"][0]["scale"] = {0.01, 0.01, 0.01};
  b.j["nodes"][0]["children"] = {1};
  b.AddNode("hips");
  b.j["nodes"][1]["translation"] = {0, 90, 0};
  b.j["nodes"][1]["children"] = {2};
  b.AddNode("foot");
  b.j["nodes"][2]["translation"] = {0, -80, 0};
  b.j["skins"] = {{{"joints", {1, 2}}}};
  b.AddAnimation("a", {{1, "rotation", {0.0f, 1.0f}, {0, 0, 0, 1, 0, 0, 0, 1}}});
  std::vector<Clip> clips;
  const Status s = ReadGltf(b.Gltf(), "mem.gltf", {}, &clips);
  ASSERT_TRUE(s.ok()) << s.message();
  const runtime::Skeleton& sk = clips[0].skeleton;
  ASSERT_EQ(sk.joint_count(), 3);
  EXPECT_EQ(sk.joint_names[0], "Armature");
  EXPECT_EQ(sk.channel_begin[1], 0u);  // no channels
  EXPECT_EQ(sk.parents[1], 0);
  std::vector<Eigen::Affine3f> globals(size_t(clips[0].frame_count) * 3);
  ASSERT_TRUE((runtime::GlobalTransformsJob{&sk, clips[0].values, globals}).Run().ok());
  EXPECT_TRUE(globals[1].translation().isApprox(Eigen::Vector3f(0, 0, 0.9f), 1e-5f));
  EXPECT_TRUE(globals[2].translation().isApprox(Eigen::Vector3f(0, 0, 0.1f), 1e-5f));
}

TEST(Gltf, RotationsSlerpAndUnanimatedPropertiesKeepRest) {
  GltfBuilder b = OneNodeBuilder();
  const float h = std::sqrt(0.5f);
  b.AddNode("child");
  b.j["nodes"][0]["children"] = {1};
  b.j["nodes"][1]["translation"] = {1, 2, 3};
  b.AddAnimation("spin", {{0, "rotation", {0.0f, 1.0f}, {0, 0, 0, 1, 0, 0, h, h}},
                          {1, "translation", {0.0f, 0.25f, 1.0f}, {1, 2, 3, 1, 2, 3, 1, 2, 4}}});
  b.AddAnimation("still", {{1, "translation", {0.0f, 1.0f}, {0, 0, 0, 1, 1, 1}}});
  std::vector<Clip> clips;
  ASSERT_TRUE(ReadGltf(b.Gltf(), "mem.gltf", {}, &clips).ok());
  ASSERT_EQ(clips.size(), 2u);
  const Clip& spin = clips[0];
  ASSERT_EQ(spin.skeleton.joint_count(), 2);
  // Joint 0 has rotation channels (x,y,z,w) and no translation channel: it keeps (5,6,7).
  EXPECT_EQ(spin.skeleton.channels[0], ChannelType::kQuaternionX);
  EXPECT_EQ(spin.skeleton.rest_translations[0], Eigen::Vector3f(5, 6, 7));
  const auto mid = spin.frame(15);  // t = 0.5: 45 degrees about z
  EXPECT_NEAR(mid[2], std::sin(M_PI / 8), 1e-5);
  EXPECT_NEAR(mid[3], std::cos(M_PI / 8), 1e-5);
  // "still" does not animate the root's rotation: it holds the rest rotation (identity).
  const Clip& still = clips[1];
  EXPECT_TRUE(still.skeleton == spin.skeleton);
  EXPECT_EQ(still.frame(0)[3], 1.0f);
  EXPECT_EQ(still.frame_count, 2);  // uniform keys: exact
}

TEST(Gltf, GlbFromMemory) {
  GltfBuilder b = OneNodeBuilder();
  b.AddAnimation("a", {{0, "translation", {0.0f, 0.1f, 0.2f}, {1, 2, 3, 4, 5, 6, 7, 8, 9}}});
  std::vector<Clip> clips;
  const Status s = ReadGltf(b.Glb(), "mem.glb", {}, &clips);
  ASSERT_TRUE(s.ok()) << s.message();
  ASSERT_EQ(clips.size(), 1u);
  EXPECT_EQ(clips[0].frame_count, 3);
  EXPECT_EQ(clips[0].values, (std::vector<float>{1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_EQ(clips[0].name, "a");
}

using testing::ExpectGltfError;

TEST(GltfErrors, MissingBuffer) {
  GltfBuilder b = OneNodeBuilder();
  b.AddAnimation("a", {{0, "translation", {0.0f, 1.0f}, {1, 2, 3, 4, 5, 6}}});
  nlohmann::json j = nlohmann::json::parse(b.Gltf());
  j["buffers"][0]["uri"] = "missing.bin";
  ExpectGltfError(j.dump(), "/tmp/mocapdb-no-such-dir/x.gltf", "missing.bin");
}

// A buffer uri that names a FIFO: refused at once (tinygltf's own existence check opened it, and
// waited for a writer forever).
TEST(GltfErrors, BufferThatIsAFifo) {
  const std::string dir = ::testing::TempDir() + "/gltf_fifo_buffer";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  ASSERT_EQ(::mkfifo((dir + "/pipe.bin").c_str(), 0644), 0);
  GltfBuilder b = OneNodeBuilder();
  b.AddAnimation("a", {{0, "translation", {0.0f, 1.0f}, {1, 2, 3, 4, 5, 6}}});
  nlohmann::json j = nlohmann::json::parse(b.Gltf());
  j["buffers"][0]["uri"] = "pipe.bin";
  ExpectGltfError(j.dump(), dir + "/x.gltf", "pipe.bin: not a regular file");
}

TEST(GltfErrors, AccessorOutOfRange) {
  GltfBuilder b = OneNodeBuilder();
  b.AddAnimation("a", {{0, "translation", {0.0f, 1.0f}, {1, 2, 3, 4, 5, 6}}});
  nlohmann::json j = nlohmann::json::parse(b.Gltf());
  j["accessors"][1]["count"] = 1000;
  ExpectGltfError(j.dump(), "x.gltf", "reach past the end of buffer view");
  j = nlohmann::json::parse(b.Gltf());
  j["animations"][0]["samplers"][0]["output"] = 99;
  ExpectGltfError(j.dump(), "x.gltf", "accessor 99 does not exist");
}

TEST(GltfErrors, WrongComponentType) {
  GltfBuilder b = OneNodeBuilder();
  b.AddAnimation("a", {{0, "translation", {0.0f, 1.0f}, {1, 2, 3, 4, 5, 6}}});
  nlohmann::json j = nlohmann::json::parse(b.Gltf());
  j["accessors"][1]["componentType"] = 5123;  // UNSIGNED_SHORT translation
  ExpectGltfError(j.dump(), "x.gltf", "component type 5123 is not float");
}

TEST(GltfErrors, NodeCycleAndSharedChild) {
  GltfBuilder b = OneNodeBuilder();
  b.AddNode("other");
  b.AddAnimation("a", {{0, "translation", {0.0f, 1.0f}, {1, 2, 3, 4, 5, 6}}});
  nlohmann::json j = nlohmann::json::parse(b.Gltf());
  j["nodes"][0]["children"] = {1};
  j["nodes"][1]["children"] = {0};
  ExpectGltfError(j.dump(), "x.gltf", "node cycle");
  j["nodes"][1]["children"] = {1};
  ExpectGltfError(j.dump(), "x.gltf", "its own child");
  j = nlohmann::json::parse(b.Gltf());
  j["nodes"].push_back({{"name", "third"}, {"children", {1}}});
  j["nodes"][0]["children"] = {1};
  ExpectGltfError(j.dump(), "x.gltf", "two parents");
}

TEST(GltfErrors, DecreasingKeyTimesAndCountMismatch) {
  GltfBuilder b = OneNodeBuilder();
  b.AddAnimation("a", {{0, "translation", {0.0f, 1.0f, 0.5f}, {1, 2, 3, 4, 5, 6, 7, 8, 9}}});
  ExpectGltfError(b.Gltf(), "x.gltf", "strictly increasing");
  GltfBuilder c = OneNodeBuilder();
  c.AddAnimation("a", {{0, "translation", {0.0f, 1.0f, 2.0f}, {1, 2, 3, 4, 5, 6}}});
  ExpectGltfError(c.Gltf(), "x.gltf", "3 key times and 2 output elements");
}

TEST(GltfErrors, NotGltfAtAll) {
  ExpectGltfError("{ this is not json", "x.gltf", "x.gltf");
  ExpectGltfError(std::string("glTF\x02\0\0\0garbage", 15), "x.glb", "x.glb");
}

TEST(Gltf, WriterRoundTripsBitExact) {
  // A clip with translation, quaternion and scale groups, odd float values included.
  Clip clip;
  clip.name = "take";
  const ChannelType trs[] = {ChannelType::kTranslationX, ChannelType::kTranslationY,
                             ChannelType::kTranslationZ, ChannelType::kQuaternionX,
                             ChannelType::kQuaternionY,  ChannelType::kQuaternionZ,
                             ChannelType::kQuaternionW,  ChannelType::kScaleX,
                             ChannelType::kScaleY,       ChannelType::kScaleZ};
  clip.skeleton.AddJoint("root", -1, Eigen::Vector3f(0, 1, 0), trs);
  const ChannelType q[] = {ChannelType::kQuaternionX, ChannelType::kQuaternionY,
                           ChannelType::kQuaternionZ, ChannelType::kQuaternionW};
  clip.skeleton.AddJoint("child", 0, Eigen::Vector3f(0, 2, 0), q);
  clip.skeleton.AddJoint("leaf", 1, Eigen::Vector3f(0, 3, 0), {});
  clip.frame_time = 1.0 / 30;
  clip.frame_count = 40;
  for (int f = 0; f < clip.frame_count; ++f) {
    for (int c = 0; c < clip.channel_count(); ++c) {
      clip.values.push_back(std::sin(0.37f * float(f * 14 + c)) * (c == 1 ? 1e-30f : 1.0f));
    }
  }
  const std::string path = ::testing::TempDir() + "/roundtrip.gltf";
  ASSERT_TRUE(WriteGltfFile({clip, clip}, path).ok());
  std::vector<Clip> back;
  const Status s = ReadGltfFile(path, {}, &back);
  ASSERT_TRUE(s.ok()) << s.message();
  ASSERT_EQ(back.size(), 2u);
  EXPECT_TRUE(back[0].skeleton == clip.skeleton);
  ASSERT_EQ(back[0].values.size(), clip.values.size());
  EXPECT_TRUE(runtime::SameBits(back[0].values, clip.values));
  EXPECT_NEAR(back[0].frame_time, clip.frame_time, 1e-7);
  EXPECT_EQ(back[0].FindLabel("gltf_start_time"), nullptr);

  // A clip whose keys started later (the importer's label) starts there again, with the same
  // values; so late that float key times would look uneven, it starts at 0 instead (a reader
  // would resample rather than take the frames).
  for (const char* start : {"0.0416666679084301", "100000"}) {
    Clip late = clip;
    late.SetLabel("gltf_start_time", start);
    ASSERT_TRUE(WriteGltfFile({late}, path).ok());
    ASSERT_TRUE(ReadGltfFile(path, {}, &back).ok());
    ASSERT_EQ(back.size(), 1u);
    EXPECT_TRUE(runtime::SameBits(back[0].values, clip.values)) << start;
    EXPECT_EQ(back[0].FindLabel("gltf_resampled_fps"), nullptr) << start;
    const std::string* label = back[0].FindLabel("gltf_start_time");
    if (std::string(start) == "100000") {
      EXPECT_EQ(label, nullptr);
    } else {
      ASSERT_NE(label, nullptr);
      EXPECT_EQ(*label, start);
    }
  }
  // A clip of over 1024 s at 30 fps: its float key times are off their grid points by more than
  // 0.1% of a step (by their rounding), and are still its frames (found by fuzz_gltf).
  Clip take = clip;
  take.frame_count = 40000;
  take.values.clear();
  for (int f = 0; f < take.frame_count; ++f) {
    for (int c = 0; c < take.channel_count(); ++c) {
      take.values.push_back(std::sin(0.01f * float(f) + float(c)));
    }
  }
  ASSERT_TRUE(WriteGltfFile({take}, path).ok());
  ASSERT_TRUE(ReadGltfFile(path, {}, &back).ok());
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].FindLabel("gltf_resampled_fps"), nullptr);
  ASSERT_EQ(back[0].frame_count, take.frame_count);
  EXPECT_TRUE(runtime::SameBits(back[0].values, take.values));
  std::filesystem::remove(path);
}

TEST(Gltf, WriterRejectsEulerSkeletons) {
  Clip clip;
  const ChannelType e[] = {ChannelType::kRotationZ};
  clip.skeleton.AddJoint("j", -1, Eigen::Vector3f::Zero(), e);
  clip.frame_count = 1;
  clip.values = {1};
  const std::string path = ::testing::TempDir() + "/euler.gltf";
  EXPECT_FALSE(WriteGltfFile({clip}, path).ok());
  EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
}  // namespace mocapdb::importers
