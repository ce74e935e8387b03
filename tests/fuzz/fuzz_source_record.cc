// libFuzzer target: glTF source records (baker/source_record.h), which extract and verify read
// from a database. Any input fails with a message or gives files with safe names and the sizes
// the record states, never a crash or more memory than its limits. The clips records are
// compressed against are fixed here: the seeds in corpus/source_record/ were made against them
// (`fuzz_source_record --write-seeds DIR`), so that mutations reach the prefixed frames.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "mocapdb/baker/source_record.h"
#include "mocapdb/importers/file_io.h"

namespace {

using namespace mocapdb;  // NOLINT

// A root with translation and rotation and a child with rotation, 12 frames.
const runtime::Clip& Motion() {
  static const runtime::Clip clip = [] {
    runtime::Clip c;
    using runtime::ChannelType;
    const ChannelType root[] = {ChannelType::kTranslationX, ChannelType::kTranslationY,
                                ChannelType::kTranslationZ, ChannelType::kQuaternionX,
                                ChannelType::kQuaternionY,  ChannelType::kQuaternionZ,
                                ChannelType::kQuaternionW};
    const ChannelType child[] = {ChannelType::kQuaternionX, ChannelType::kQuaternionY,
                                 ChannelType::kQuaternionZ, ChannelType::kQuaternionW};
    c.skeleton.AddJoint("root", -1, Eigen::Vector3f::Zero(), root);
    c.skeleton.AddJoint("child", 0, Eigen::Vector3f(0, 1, 0), child);
    c.frame_count = 12;
    c.frame_time = 1.0 / 30;
    for (int f = 0; f < c.frame_count; ++f) {
      for (int k = 0; k < c.channel_count(); ++k)
        c.values.push_back(std::sin(0.3f * float(f * 11 + k)));
    }
    return c;
  }();
  return clip;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const runtime::Clip* motion[] = {&Motion()};
  std::vector<baker::SourceFile> files;
  const runtime::Status s = baker::ReadSourceRecord({data, size}, motion, &files);
  if (!s.ok()) {
    if (s.message().empty()) __builtin_trap();
    return 0;
  }
  for (const baker::SourceFile& f : files) {
    if (!baker::IsSafeRelativeName(f.name)) __builtin_trap();
  }
  return 0;
}

// Seeds: a binary buffer of the motion, a glTF-like JSON naming it, and one holding it as a
// data URI (stored decoded).
extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  if (*argc < 3 || std::strcmp((*argv)[1], "--write-seeds") != 0) return 0;
  const runtime::Clip& c = Motion();
  const std::string floats(reinterpret_cast<const char*>(c.values.data()), c.values.size() * 4);
  const runtime::Clip* motion[] = {&c};
  const std::vector<std::pair<const char*, std::vector<baker::SourceFile>>> seeds = {
      {"binary.rec", {{"take.bin", floats}}},
      {"json_and_buffer.rec",
       {{"take.gltf", "{\"asset\":{\"version\":\"2.0\"},\"buffers\":[{\"uri\":\"take.bin\"}]}"},
        {"take.bin", floats}}},
      {"json_data_uri.rec",
       {{"take.gltf", "{\"asset\":{\"version\":\"2.0\"},\"buffers\":[{\"uri\":\"data:application/" +
                          std::string("octet-stream;base64,") + baker::Base64(floats) + "\"}]}"}}}};
  for (const auto& [name, files] : seeds) {
    std::vector<uint8_t> record;
    if (!baker::MakeSourceRecord(files, motion, &record).ok()) return 1;
    const std::string path = std::string((*argv)[2]) + "/" + name;
    if (!importers::WriteFileAtomic(path,
                                    {reinterpret_cast<const char*>(record.data()), record.size()})
             .ok())
      return 1;
    std::printf("wrote %s (%zu bytes)\n", path.c_str(), record.size());
  }
  std::exit(0);
}
