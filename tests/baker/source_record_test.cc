// glTF sources kept in the database: the record of a file and its external buffers round trips,
// refuses names that leave its folder and damage of any kind; bake + extract gives glTF files
// back byte for byte, external buffers included.
#include "mocapdb/baker/source_record.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "database_bytes.h"
#include "mocapdb/baker/bake.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/gltf.h"
#include "mocapdb/runtime/database.h"
#include "test_data.h"

namespace mocapdb::baker {
namespace {

using runtime::Database;
using testing::Bytes;
using testing::Temp;

TEST(SourceRecord, NamesMustStayBelowTheirFolder) {
  for (const char* good : {"Fox.gltf", "sub/dir/motion data.bin", "a.b.c", "..bin", "x.."}) {
    EXPECT_TRUE(IsSafeRelativeName(good)) << good;
  }
  for (const char* bad : {"", "/etc/x", "../x.bin", "a/../../x", "a//b", "a/./b", "a/", ".",
                          "c:\\x.bin", "c:x", "a\\b"}) {
    EXPECT_FALSE(IsSafeRelativeName(bad)) << bad;
  }
  EXPECT_FALSE(IsSafeRelativeName(std::string("a\0b", 3)));
  EXPECT_FALSE(IsSafeRelativeName(std::string(SourceRecordLimits::kMaxNameBytes + 1, 'a')));
  std::vector<uint8_t> record;
  EXPECT_FALSE(MakeSourceRecord({{{"../escape.bin", "x"}}}, {}, &record).ok());
}

// Floats of a mesh or keyframes, here on a grid of 1/64: their bytes repeat (the low bytes of
// each float are zero), their base64 text much less (its characters mix bytes of neighbours).
std::string SmoothFloats(size_t count, float phase) {
  std::string out;
  for (size_t i = 0; i < count; ++i) {
    const float v = std::round(std::sin(phase + 0.01f * float(i)) * 640.0f) / 64.0f;
    out.append(reinterpret_cast<const char*>(&v), sizeof(v));
  }
  return out;
}

// A glTF-like JSON holding `uris` as data URIs.
std::string JsonWithDataUris(const std::vector<std::string>& uris) {
  std::string json = "{\"asset\":{\"version\":\"2.0\"},\"buffers\":[";
  for (const std::string& uri : uris) {
    json += std::string(json.back() == '[' ? "" : ",") + "{\"uri\":\"data:application/" +
            "octet-stream;base64," + uri + "\"}";
  }
  return json + "]}\n";
}

TEST(SourceRecord, RoundTripsAndRefusesDamage) {
  std::string binary(70000, '\0');
  for (size_t i = 0; i < binary.size(); ++i) binary[i] = char((i * 7919) >> 5);
  // Data URIs stored decoded (padded with one '=', with two, with none), and some that stay
  // text: too short, without its padding, with a line break.
  const std::string one = Base64(SmoothFloats(700, 0.5f).substr(2));
  const std::string two = Base64(SmoothFloats(900, 1.5f));
  const std::string three = Base64(SmoothFloats(300, 2.5f).substr(2));
  ASSERT_TRUE(one.ends_with("=") && !one.ends_with("=="));
  ASSERT_TRUE(three.ends_with("=="));
  const std::string json =
      JsonWithDataUris({one, Base64("short"), two, three, one.substr(0, one.size() - 1),
                        two.substr(0, 400) + "\n" + two.substr(400)});
  const std::vector<SourceFile> files = {{"take.gltf", json},
                                         {"bin/take.bin", binary},
                                         {"empty", ""},
                                         {"plain.gltf", "{\"asset\":{\"version\":\"2.0\"}}"}};
  std::vector<uint8_t> record;
  ASSERT_TRUE(MakeSourceRecord(files, {}, &record).ok());
  EXPECT_LT(record.size(), binary.size());  // compressed
  std::vector<SourceFile> back;
  ASSERT_TRUE(ReadSourceRecord(record, {}, &back).ok());
  ASSERT_EQ(back.size(), files.size());
  for (size_t i = 0; i < files.size(); ++i) {
    EXPECT_EQ(back[i].name, files[i].name);
    EXPECT_EQ(back[i].bytes, files[i].bytes);
  }
  // Every truncation, and a flip of every byte of the first file's entry (tag, version, count,
  // name, sizes, its zstd frame): an error, or (a flip inside a frame's literal bytes that zstd
  // cannot tell) the same sizes, never a crash or more memory than the limits.
  for (size_t n = 0; n < record.size(); ++n) {
    EXPECT_FALSE(ReadSourceRecord(std::span(record).first(n), {}, &back).ok()) << n;
  }
  for (size_t at = 0; at < 60; ++at) {
    std::vector<uint8_t> bad = record;
    bad[at] ^= 0x40;
    const runtime::Status s = ReadSourceRecord(bad, {}, &back);
    if (s.ok()) {
      ASSERT_EQ(back.size(), files.size()) << at;
      for (size_t i = 0; i < files.size(); ++i)
        EXPECT_EQ(back[i].bytes.size(), files[i].bytes.size());
    } else {
      EXPECT_FALSE(s.message().empty());
    }
  }
  // A record of version 1 (no content sizes, no decoded data URIs) still reads.
  std::vector<uint8_t> v2;
  ASSERT_TRUE(MakeSourceRecord(std::span(files).subspan(1, 1), {}, &v2).ok());
  std::vector<uint8_t> v1 = v2;
  ASSERT_EQ(v1[4], 2);
  v1[4] = 1;
  const size_t content = 4 + 1 + 4 + 1 + files[1].name.size() + 1 + 8;  // after its size
  v1.erase(v1.begin() + long(content), v1.begin() + long(content) + 8);
  ASSERT_TRUE(ReadSourceRecord(v1, {}, &back).ok());
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].bytes, binary);
  v1[4] = 4;
  EXPECT_NE(ReadSourceRecord(v1, {}, &back).message().find("version 4"), std::string::npos);

  // A record naming a path outside its folder (written by hand: MakeSourceRecord refuses it).
  std::vector<uint8_t> escape;
  ASSERT_TRUE(MakeSourceRecord({{{"xx/evil.bin", "x"}}}, {}, &escape).ok());
  const std::string name = "xx/evil.bin";
  auto it = std::search(escape.begin(), escape.end(), name.begin(), name.end());
  ASSERT_NE(it, escape.end());
  it[0] = '.', it[1] = '.';  // "../evil.bin"
  const runtime::Status s = ReadSourceRecord(escape, {}, &back);
  EXPECT_NE(s.message().find("name"), std::string::npos) << s.message();
}

TEST(SourceRecord, DataUrisAreStoredDecoded) {
  // RFC 4648's test vectors, and the two characters past the letters and digits.
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(Base64("\xFB\xFF"), "+/8=");
  // The same floats, once as a data URI that re-encodes exactly and once broken by line breaks
  // (kept as text): decoded, they compress to less than a third (6,279 against 23,316 bytes).
  const std::string uri = Base64(SmoothFloats(20000, 0.0f));
  std::string wrapped;
  for (size_t at = 0; at < uri.size(); at += 76) wrapped += uri.substr(at, 76) + "\n";
  std::vector<uint8_t> decoded, text;
  ASSERT_TRUE(MakeSourceRecord({{{"a.gltf", JsonWithDataUris({uri})}}}, {}, &decoded).ok());
  ASSERT_TRUE(MakeSourceRecord({{{"a.gltf", JsonWithDataUris({wrapped})}}}, {}, &text).ok());
  EXPECT_LT(decoded.size() * 3, text.size()) << decoded.size() << " " << text.size();
  std::vector<SourceFile> back;
  ASSERT_TRUE(ReadSourceRecord(decoded, {}, &back).ok());
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].bytes, JsonWithDataUris({uri}));
}

// A file and its buffers as the baker records them, with the clips they import to.
struct Imported {
  std::vector<SourceFile> files;
  std::vector<runtime::Clip> clips;
  std::vector<const runtime::Clip*> motion;
};
Imported Import(const std::string& path) {
  Imported out;
  importers::GltfSourceFiles source;
  EXPECT_TRUE(importers::ReadGltfFile(path, {}, &out.clips, &source).ok()) << path;
  out.files.push_back({std::filesystem::path(path).filename().string(), source.file});
  for (const importers::GltfBufferFile& b : source.buffers) out.files.push_back({b.uri, b.bytes});
  for (const runtime::Clip& c : out.clips) out.motion.push_back(&c);
  return out;
}

// gltfpack's quantized keys (16-bit normalized rotations in a .bin) are found in the motion as
// those integers: the record is version 3 and a tenth of what it is against the floats alone.
// Motion of floats keeps version 2 records, byte for byte what they were.
TEST(SourceRecord, QuantizedKeysAreFoundInTheMotion) {
  const Imported q = Import(testing::TestData("gltfpack/walk_004_q.gltf"));
  ASSERT_EQ(q.files.size(), 2u);  // the .gltf and its .bin
  std::vector<uint8_t> record, alone;
  ASSERT_TRUE(MakeSourceRecord(q.files, q.motion, &record).ok());
  ASSERT_TRUE(MakeSourceRecord(q.files, {}, &alone).ok());
  EXPECT_EQ(record[4], 3);
  EXPECT_EQ(alone[4], 2);
  EXPECT_LT(record.size() * 5, alone.size()) << record.size() << " " << alone.size();
  std::vector<SourceFile> back;
  ASSERT_TRUE(ReadSourceRecord(record, q.motion, &back).ok());
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].bytes, q.files[0].bytes);
  EXPECT_EQ(back[1].bytes, q.files[1].bytes);
  // Against other motion (the walk's floats, which have no integer groups): damaged, not wrong.
  const Imported floats = Import(testing::Assets("gltf/walk_004.gltf"));
  const runtime::Status s = ReadSourceRecord(record, floats.motion, &back);
  EXPECT_NE(s.message().find("compressed against no motion"), std::string::npos) << s.message();
  std::vector<uint8_t> float_record;
  ASSERT_TRUE(MakeSourceRecord(floats.files, floats.motion, &float_record).ok());
  EXPECT_EQ(float_record[4], 2);
  // Motion far outside any normalized range (and NaN) is simply not an integer group.
  runtime::Clip odd = q.clips[0];
  const size_t channels = odd.skeleton.channel_count();
  for (size_t c = 0; c < channels; ++c) {
    odd.values[c] = c % 2 ? 1e30f : std::numeric_limits<float>::quiet_NaN();
  }
  const runtime::Clip* odd_motion[] = {&odd};
  ASSERT_TRUE(MakeSourceRecord(q.files, odd_motion, &record).ok());
  ASSERT_TRUE(ReadSourceRecord(record, odd_motion, &back).ok());
  EXPECT_EQ(back[1].bytes, q.files[1].bytes);
}

// Base64 of a data: URI (the bundled glTF files embed their buffer so).
std::string Base64Decoded(std::string_view text) {
  std::string out;
  uint32_t bits = 0;
  int count = 0;
  for (const char c : text) {
    const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const char* p = std::strchr(table, c);
    if (c == '=' || p == nullptr) break;
    bits = bits << 6 | uint32_t(p - table);
    if ((count += 6) >= 8) out += char(bits >> (count -= 8));
  }
  return out;
}

TEST(SourceRecord, BakeKeepsGltfFilesAndTheirBuffersByteForByte) {
  // A bundled glTF file, and the same motion with its buffer in an external file whose name
  // needs percent-decoding.
  const std::string dir = Temp("gltf_sources");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir + "/in");
  const std::string embedded = Bytes(testing::Assets("gltf/walk_004.gltf"));
  const std::string prefix = "data:application/octet-stream;base64,";
  const size_t from = embedded.find(prefix);
  ASSERT_NE(from, std::string::npos);
  const size_t to = embedded.find('"', from);
  std::string external = embedded;
  external.replace(from, to - from, "motion%20data.bin");
  const std::string bin = Base64Decoded(
      std::string_view(embedded).substr(from + prefix.size(), to - from - prefix.size()));
  ASSERT_GT(bin.size(), 1000u);
  ASSERT_TRUE(importers::WriteFileAtomic(dir + "/in/walk_embedded.gltf", embedded).ok());
  ASSERT_TRUE(importers::WriteFileAtomic(dir + "/in/walk_external.gltf", external).ok());
  ASSERT_TRUE(importers::WriteFileAtomic(dir + "/in/motion data.bin", bin).ok());
  // And as a .glb: the JSON without the buffer's uri, then the buffer as its BIN chunk.
  std::string json = embedded;
  const size_t uri = json.rfind(",", from);
  json.erase(uri, to + 1 - uri);  // `, "uri": "data:..."`
  while (json.size() % 4 != 0) json += ' ';
  std::string binary = bin;
  while (binary.size() % 4 != 0) binary += '\0';
  const auto u32 = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
  const std::string glb = "glTF" + u32(2) +
                          u32(uint32_t(12 + 8 + json.size() + 8 + binary.size())) +
                          u32(uint32_t(json.size())) + "JSON" + json +
                          u32(uint32_t(binary.size())) + std::string("BIN\0", 4) + binary;
  ASSERT_TRUE(importers::WriteFileAtomic(dir + "/in/walk_binary.glb", glb).ok());

  const std::string db_path = dir + "/sources.mocapdb";
  BakeStats stats;
  ASSERT_TRUE(Bake({dir + "/in"}, db_path, {}, &stats).ok());
  std::unique_ptr<Database> db;
  ASSERT_TRUE(Database::Open(db_path, {}, &db).ok());
  ASSERT_EQ(db->clips().size(), 3u);
  std::vector<uint8_t> record;
  std::vector<SourceFile> files;
  for (uint32_t c = 0; c < 3; ++c) {
    // Each file's record is compressed against its clip, as the database decodes it.
    runtime::Clip clip;
    clip.skeleton = db->skeletons()[db->clips()[c].skeleton];
    clip.frame_count = int32_t(db->clips()[c].frame_count);
    ASSERT_TRUE(db->DecodeUncached(c, &clip.values).ok());
    const runtime::Clip* motion[] = {&clip};
    ASSERT_TRUE(db->ReadClipRecord(c, &record).ok());
    ASSERT_TRUE(ReadSourceRecord(record, motion, &files).ok());
    // Against other motion the record does not decode (its frames carry checksums).
    runtime::Clip other = clip;
    other.values[other.values.size() / 2] += 1.0f;
    const runtime::Clip* wrong[] = {&other};
    std::vector<SourceFile> unused;
    EXPECT_FALSE(ReadSourceRecord(record, wrong, &unused).ok());
    const std::string& source = db->clips()[c].source_path;
    const bool is_external = source.ends_with("walk_external.gltf");
    ASSERT_EQ(files.size(), is_external ? 2u : 1u);
    EXPECT_EQ(files[0].bytes, is_external ? external : source.ends_with(".glb") ? glb : embedded);
    // The keyframes the file repeats cost next to nothing: the record is about its JSON.
    EXPECT_LT(record.size(), embedded.size() / 8) << record.size();
    if (is_external) {
      EXPECT_EQ(files[1].name, "motion data.bin");
      EXPECT_EQ(files[1].bytes, bin);
    }
  }
  // Without them (the option), the records are empty and the database smaller.
  BakeOptions lean;
  lean.gltf_sources = false;
  BakeStats lean_stats;
  ASSERT_TRUE(Bake({dir + "/in"}, dir + "/lean.mocapdb", lean, &lean_stats).ok());
  EXPECT_LT(lean_stats.file_bytes, stats.file_bytes);
  EXPECT_GT(stats.source_bytes, 0u);  // counted apart from the (BVH) format records
  EXPECT_EQ(lean_stats.source_bytes, 0u);
  EXPECT_EQ(lean_stats.format_bytes, stats.format_bytes);
  ASSERT_TRUE(Database::Open(dir + "/lean.mocapdb", {}, &db).ok());
  ASSERT_TRUE(db->ReadClipRecord(0, &record).ok());
  EXPECT_TRUE(record.empty());
}

}  // namespace
}  // namespace mocapdb::baker
