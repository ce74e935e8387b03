// `mocapdb bake | info | verify | extract`: database construction and inspection.

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>

#include "commands.h"
#include "mocapdb/baker/bake.h"
#include "mocapdb/baker/json_text.h"
#include "mocapdb/baker/source_record.h"
#include "mocapdb/importers/bvh.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/gltf.h"
#include "mocapdb/runtime/database.h"
#include "mocapdb/runtime/database_format.h"

namespace mocapdb::baker {

namespace {

std::string TagName(uint32_t tag) {
  return {char(tag), char(tag >> 8), char(tag >> 16), char(tag >> 24)};
}

uint64_t SectionBytes(const runtime::Database& db, uint32_t tag) {
  const runtime::DatabaseSection* s = db.FindSection(tag);
  return s != nullptr ? s->size : 0;
}

// One row per clip: where its bytes went and which group holds it, for finding the clips that
// compress worst or the groups a library's takes fell into.
nlohmann::json ClipTable(const runtime::Database& db) {
  nlohmann::json rows = nlohmann::json::array();
  for (const runtime::DatabaseClip& c : db.clips()) {
    nlohmann::json labels = nlohmann::json::object();
    for (const runtime::Label& l : c.labels) labels[l.key] = l.value;
    const uint64_t stored = c.data_size + c.record_size;
    rows.push_back(
        {{"name", c.name},
         {"source", c.source_path},
         {"format", c.source_format == 0 ? "bvh" : "gltf"},
         {"skeleton", c.skeleton},
         {"group", c.group == runtime::kNoGroup ? nlohmann::json(nullptr)  // unindexed
                                                : nlohmann::json(c.group)},
         {"frames", c.frame_count},
         {"fps", c.frame_time > 0 ? 1.0 / c.frame_time : 0.0},
         {"original_bytes", c.original_bytes},
         {"data_bytes", c.data_size},
         {"record_bytes", c.record_size},
         {"percent", c.original_bytes ? 100.0 * double(stored) / double(c.original_bytes) : 0.0},
         {"labels", labels}});
  }
  return rows;
}

void PrintClipTable(const runtime::Database& db, const nlohmann::json& rows) {
  std::printf("%-32s %5s %4s %7s %7s %11s %9s %7s %7s  %s\n", "clip", "group", "skel", "frames",
              "fps", "original", "data", "record", "%", "labels");
  for (size_t i = 0; i < rows.size(); ++i) {
    const nlohmann::json& r = rows[i];
    const std::string group =
        r["group"].is_null() ? "-" : std::to_string(r["group"].get<unsigned>());  // unindexed: -
    std::printf("%-32s %5s %4u %7u %7.2f %11llu %9llu %7llu %6.2f%%  %s\n",
                r["name"].get<std::string>().c_str(), group.c_str(), r["skeleton"].get<unsigned>(),
                r["frames"].get<unsigned>(), r["fps"].get<double>(),
                static_cast<unsigned long long>(r["original_bytes"].get<uint64_t>()),
                static_cast<unsigned long long>(r["data_bytes"].get<uint64_t>()),
                static_cast<unsigned long long>(r["record_bytes"].get<uint64_t>()),
                r["percent"].get<double>(), JoinLabels(db.clips()[i].labels).c_str());
  }
}

int RunInfo(const std::string& path, bool json, bool clips) {
  std::unique_ptr<runtime::Database> db;
  if (runtime::Status s = runtime::Database::Open(path, {}, &db); !s.ok()) return Fail(s);
  uint64_t frames = 0, original = 0;
  for (const runtime::DatabaseClip& c : db->clips())
    frames += c.frame_count, original += c.original_bytes;
  namespace f = runtime::dbformat;
  const uint64_t index_bytes = SectionBytes(*db, f::kLowIndex) + SectionBytes(*db, f::kHighIndex);
  const auto& p = db->parameters();
  nlohmann::json j = {
      {"clips", db->clips().size()},
      {"groups", db->groups().size()},
      {"skeletons", db->skeletons().size()},
      {"frames", frames},
      {"original_bytes", original},
      {"file_bytes", db->file_size()},
      {"index_bytes", index_bytes},
      {"bound_bytes", SectionBytes(*db, f::kFeatureBounds)},
      {"bound_segment", db->bound_segment()},
      {"compressed_bytes", SectionBytes(*db, f::kData)},
      {"parameters",
       {{"acc_threshold", p.acc_threshold},
        {"clst_threshold", p.join_threshold},
        {"simplify_ratio", p.simplify_ratio},
        {"codec_mode", p.codec.mode == runtime::CodecMode::kPaper ? "paper" : "best"},
        {"cluster_frames", p.codec.cluster_frames},
        {"restart_clusters", p.codec.restart_clusters}}}};
  nlohmann::json sections = nlohmann::json::object();
  for (const runtime::DatabaseSection& s : db->sections()) sections[TagName(s.tag)] = s.size;
  j["section_bytes"] = sections;
  // The joints each skeleton's features are measured on: what the name heuristic, the
  // structural fallback or the overrides chose at bake time.
  static const char* kEffectorKeys[runtime::kEndEffectorCount] = {
      "left_hand", "right_hand", "left_foot", "right_foot", "head"};
  nlohmann::json skeletons = nlohmann::json::array();
  for (size_t k = 0; k < db->skeletons().size(); ++k) {
    const runtime::Skeleton& sk = db->skeletons()[k];
    nlohmann::json row = {{"joints", sk.joint_count()}};
    const runtime::FeatureJoints& joints = db->feature_joints()[k];
    row["indexed"] = joints.indexed();  // false: its clips are stored but not searched
    for (int e = 0; e < runtime::kEndEffectorCount; ++e) {
      row[kEffectorKeys[e]] = joints.indexed() ? nlohmann::json(sk.joint_names[joints.effectors[e]])
                                               : nlohmann::json(nullptr);
    }
    row["up"] = runtime::UpAxisName(db->feature_joints()[k].up);
    row["leg_length"] = db->feature_joints()[k].leg_length;
    skeletons.push_back(row);
  }
  j["feature_joints"] = skeletons;
  if (clips) j["clip_table"] = ClipTable(*db);
  if (json) {
    std::cout << JsonText(j) << "\n";
    return 0;
  }
  std::printf("%s: %zu clips in %zu groups, %zu skeletons, %llu frames\n", path.c_str(),
              db->clips().size(), db->groups().size(), db->skeletons().size(),
              static_cast<unsigned long long>(frames));
  std::printf("original %llu bytes, database %llu bytes (%.2f%%)\n",
              static_cast<unsigned long long>(original),
              static_cast<unsigned long long>(db->file_size()),
              original ? 100.0 * double(db->file_size()) / double(original) : 0.0);
  const std::string boxes = db->bound_segment() > 0
                                ? " (boxes of " + std::to_string(db->bound_segment()) + " samples)"
                                : "";
  std::printf("index %llu bytes, feature bounds %llu bytes%s, compressed data %llu bytes\n",
              static_cast<unsigned long long>(index_bytes),
              static_cast<unsigned long long>(SectionBytes(*db, f::kFeatureBounds)), boxes.c_str(),
              static_cast<unsigned long long>(SectionBytes(*db, f::kData)));
  for (const nlohmann::json& sk : skeletons) {
    if (!sk["indexed"].get<bool>()) {
      std::printf("skeleton of %d joints, no features (its clips are not indexed)\n",
                  sk["joints"].get<int>());
      continue;
    }
    std::printf("skeleton of %d joints, features on", sk["joints"].get<int>());
    for (const char* key : kEffectorKeys) {
      std::printf(" %s '%s'", key, sk[key].get<std::string>().c_str());
    }
    std::printf(", up %s, legs %g\n", sk["up"].get<std::string>().c_str(),
                sk["leg_length"].get<double>());
  }
  for (const runtime::DatabaseSection& s : db->sections()) {
    std::printf("  section %s %12llu bytes\n", TagName(s.tag).c_str(),
                static_cast<unsigned long long>(s.size));
  }
  std::printf(
      "parameters: AccThr %.2f, ClstThr %.2f, simplification %.2f, codec %s, t = %d, "
      "restart every %d clusters\n",
      p.acc_threshold, p.join_threshold, p.simplify_ratio,
      p.codec.mode == runtime::CodecMode::kPaper ? "paper" : "best", p.codec.cluster_frames,
      p.codec.restart_clusters);
  if (clips) PrintClipTable(*db, j["clip_table"]);
  return 0;
}

runtime::Clip ClipFromDatabase(const runtime::Database& db, uint32_t i, std::vector<float> values) {
  const runtime::DatabaseClip& c = db.clips()[i];
  runtime::Clip clip;
  clip.name = c.name;
  clip.source_path = c.source_path;
  clip.skeleton = db.skeletons()[c.skeleton];
  clip.frame_time = c.frame_time;
  clip.frame_count = static_cast<int32_t>(c.frame_count);
  clip.values = std::move(values);
  clip.labels = c.labels;
  return clip;
}

// The clips of each glTF file as baked, in database order (what its record is compressed
// against): a file's clips are consecutive, and its first carries the record, so a file given
// to the bake twice is two files here.
std::vector<std::pair<std::string, std::vector<uint32_t>>> GltfSources(
    const runtime::Database& db) {
  std::vector<std::pair<std::string, std::vector<uint32_t>>> sources;
  for (uint32_t i = 0; i < db.clips().size(); ++i) {
    const runtime::DatabaseClip& c = db.clips()[i];
    if (c.source_format == 0) continue;
    const bool same_file = !sources.empty() && sources.back().second.back() == i - 1 &&
                           sources.back().first == c.source_path && c.record_size == 0;
    if (!same_file) sources.push_back({c.source_path, {}});
    sources.back().second.push_back(i);
  }
  return sources;
}

// One glTF source: its clips decoded, and the files its record keeps (none: baked without them).
runtime::Status ReadGltfSource(const runtime::Database& db, const std::vector<uint32_t>& ids,
                               std::vector<runtime::Clip>* clips,
                               std::vector<baker::SourceFile>* files) {
  clips->clear();
  files->clear();
  for (const uint32_t i : ids) {
    std::vector<float> values;
    if (runtime::Status s = db.DecodeUncached(i, &values); !s.ok()) return s;
    clips->push_back(ClipFromDatabase(db, i, std::move(values)));
  }
  std::vector<uint8_t> record;  // on the file's first clip
  if (runtime::Status s = db.ReadClipRecord(ids.front(), &record); !s.ok() || record.empty()) {
    return s;
  }
  std::vector<const runtime::Clip*> motion;
  for (const runtime::Clip& c : *clips) motion.push_back(&c);
  return baker::ReadSourceRecord(record, motion, files)
      .Prefixed(db.name() + ": clip '" + db.clips()[ids.front()].name + "'");
}

int RunVerify(const std::string& path) {
  std::unique_ptr<runtime::Database> db;
  if (runtime::Status s = runtime::Database::Open(path, {0}, &db); !s.ok()) return Fail(s);
  if (runtime::Status s = db->VerifySections(); !s.ok()) return Fail(s);
  size_t bad = 0;
  for (uint32_t i = 0; i < db->clips().size(); ++i) {
    if (db->clips()[i].source_format != 0) continue;  // glTF: decoded with its source below
    // A BVH clip's format may need its decimals decoded: one decode checks both.
    std::vector<float> values;
    importers::BvhFormat format;
    const runtime::Status s = db->clips()[i].format_template != UINT32_MAX
                                  ? baker::ReadBvhFormat(*db, i, &format, &values)
                                  : db->DecodeUncached(i, &values);
    if (!s.ok()) {
      std::cerr << "error: " << s.message() << "\n";
      ++bad;
    }
  }
  // Each glTF file's clips, and its own bytes if kept (compressed against those clips): a
  // damaged one counts once, as the clip that carries the record.
  for (const auto& [source, ids] : GltfSources(*db)) {
    std::vector<runtime::Clip> clips;
    std::vector<baker::SourceFile> files;
    if (const runtime::Status s = ReadGltfSource(*db, ids, &clips, &files); !s.ok()) {
      std::cerr << "error: " << s.message() << "\n";
      ++bad;
    }
  }
  if (bad > 0) {
    std::cerr << path << ": " << bad << " of " << db->clips().size() << " clips are damaged\n";
    return 1;
  }
  std::printf("%s: ok (%zu clips, every checksum and every clip checked)\n", path.c_str(),
              db->clips().size());
  return 0;
}

// Adds a file below out_dir to the extract's set, refusing to write one path twice (two
// sources of the same name, or a buffer another source also names).
runtime::Status WriteBelow(const std::string& out_dir, const std::string& name,
                           std::string_view bytes, const std::string& source,
                           std::map<std::string, std::string>* written,
                           importers::FileSetWriter* files) {
  // Names come from the database (clip names, a record's): none may lead out of out_dir.
  const std::filesystem::path relative = std::filesystem::path(name).lexically_normal();
  if (name.empty() || relative.is_absolute() || relative.empty() || *relative.begin() == "..") {
    return runtime::Status::Error("extract: '" + name + "' (from '" + source +
                                  "') would be written outside " + out_dir);
  }
  const std::filesystem::path file = std::filesystem::path(out_dir) / relative;
  if (const auto [it, added] = written->emplace(file.string(), source); !added) {
    if (it->second == source) return runtime::Status::Ok();  // a file baked twice: written once
    return runtime::Status::Error(file.string() + ": written for '" + it->second +
                                  "' already, and named again by '" + source + "'");
  }
  std::error_code ec;
  std::filesystem::create_directories(file.parent_path(), ec);
  if (ec)
    return runtime::Status::Error(file.parent_path().string() + ": cannot create: " + ec.message());
  return files->Add(file.string(), bytes);
}

int RunExtract(const std::string& path, const std::string& out_dir, const std::string& only) {
  std::unique_ptr<runtime::Database> db;
  if (runtime::Status s = runtime::Database::Open(path, {0}, &db); !s.ok()) return Fail(s);
  if (!only.empty() && db->FindClip(only) < 0) {
    return Fail(runtime::Status::Error(path + ": no clip named '" + only + "'"));
  }
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) return Fail(runtime::Status::Error(out_dir + ": cannot create: " + ec.message()));
  std::map<std::string, std::string> paths;  // written: for which source
  // All files or none: an error midway (a damaged clip, a name clash) leaves out_dir as it was.
  importers::FileSetWriter writer;
  for (uint32_t i = 0; i < db->clips().size(); ++i) {
    const runtime::DatabaseClip& c = db->clips()[i];
    if (c.source_format != 0 || (!only.empty() && c.name != only)) continue;  // glTF: below
    std::vector<float> values;
    importers::BvhFormat format;  // one decode gives the values and the carried decimals
    if (runtime::Status s = baker::ReadBvhFormat(*db, i, &format, &values); !s.ok()) {
      return Fail(s);
    }
    const runtime::Clip clip = ClipFromDatabase(*db, i, std::move(values));
    std::string text;
    if (runtime::Status s = importers::WriteBvh(clip, format, &text); !s.ok()) return Fail(s);
    if (runtime::Status s =
            WriteBelow(out_dir, c.name + ".bvh", text, c.source_path, &paths, &writer);
        !s.ok()) {
      return Fail(s);
    }
  }
  // A glTF file holds all its clips (one of them named: the whole file).
  for (const auto& [source, ids] : GltfSources(*db)) {
    if (!only.empty() && std::none_of(ids.begin(), ids.end(),
                                      [&](uint32_t i) { return db->clips()[i].name == only; })) {
      continue;
    }
    std::vector<runtime::Clip> clips;
    std::vector<baker::SourceFile> files;
    if (runtime::Status s = ReadGltfSource(*db, ids, &clips, &files); !s.ok()) return Fail(s);
    for (const baker::SourceFile& f : files) {  // the file and its buffers, byte for byte
      if (runtime::Status s = WriteBelow(out_dir, f.name, f.bytes, source, &paths, &writer);
          !s.ok()) {
        return Fail(s);
      }
    }
    if (!files.empty()) continue;
    // Baked without its bytes: the clips as a new glTF file.
    const std::string stem = std::filesystem::path(source).stem().string();
    std::string text;
    if (runtime::Status s = importers::WriteGltf(clips, stem + ".gltf", &text); !s.ok()) {
      return Fail(s);
    }
    if (runtime::Status s = WriteBelow(out_dir, stem + ".gltf", text, source, &paths, &writer);
        !s.ok()) {
      return Fail(s);
    }
  }
  if (runtime::Status s = writer.Commit(); !s.ok()) return Fail(s);
  std::printf("%s: wrote %zu files to %s\n", path.c_str(), paths.size(), out_dir.c_str());
  return 0;
}

}  // namespace

int Fail(const runtime::Status& s) {
  std::cerr << "error: " << s.message() << "\n";
  return 1;
}

std::string JoinLabels(const std::vector<runtime::Label>& labels) {
  std::string out;
  for (const runtime::Label& l : labels) {
    if (!out.empty()) out += ' ';
    out += l.key + "=" + l.value;
  }
  return out;
}

runtime::Status ParseEndEffectors(const std::string& text,
                                  std::array<std::string, runtime::kEndEffectorCount>* names) {
  if (text.empty()) return runtime::Status::Ok();
  std::vector<std::string> parts(1);
  for (char ch : text) {
    if (ch == ',') {
      parts.emplace_back();
    } else {
      parts.back() += ch;
    }
  }
  if (parts.size() != names->size()) {
    return runtime::Status::Error(
        "--end-effectors takes 5 comma-separated names (left hand, right hand, left foot, right "
        "foot, head), got " +
        std::to_string(parts.size()));
  }
  std::copy(parts.begin(), parts.end(), names->begin());
  return runtime::Status::Ok();
}

runtime::Status ParseUpAxisOption(const std::string& text, std::optional<runtime::UpAxis>* up) {
  up->reset();
  if (text.empty() || text == "auto") return runtime::Status::Ok();
  runtime::UpAxis axis;
  if (!runtime::ParseUpAxis(text, &axis)) {
    return runtime::Status::Error("--up-axis '" + text +
                                  "': expected auto, +x, +y, +z, -x, -y or -z");
  }
  *up = axis;
  return runtime::Status::Ok();
}

void AddDatabaseCommands(CLI::App& app, int* exit_code) {
  struct BakeArgs {
    std::string out;
    std::vector<std::string> inputs;
    std::string end_effectors, up_axis;
    bool json = false;
    BakeOptions options;
  };
  auto bake = std::make_shared<BakeArgs>();
  CLI::App* b = app.add_subcommand("bake", "Bake motion files and folders into a database");
  b->add_option("out", bake->out, "Database file to write")->required();
  b->add_option("inputs", bake->inputs, "Motion files (.bvh, .gltf, .glb) or folders")->required();
  b->add_option("--labels", bake->options.labels_csv, "Labels CSV (file,<key>,...)");
  b->add_flag("!--no-feature-bounds", bake->options.feature_bounds,
              "Leave out the feature boxes that let searches skip decoding (a smaller database)");
  b->add_option("--bound-segment", bake->options.bound_segment,
                "Samples per feature box (default " + std::to_string(runtime::kBoundSegment) +
                    "; longer boxes make a smaller section, and searches decode more candidates)")
      ->check(CLI::Range(1u, runtime::kMaxBoundSegment));
  b->add_flag("!--no-gltf-sources", bake->options.gltf_sources,
              "Leave out the glTF files' own bytes: extract then writes their clips as new glTF "
              "files (a smaller database)");
  b->add_flag("--skip-failed", bake->options.skip_failed,
              "Leave out files that fail to import or index (each reported) instead of failing");
  b->add_option("--threads", bake->options.threads, "Worker threads (default: one per core)")
      ->check(CLI::Range(0, 256));
  b->add_option("--end-effectors", bake->end_effectors,
                "Joint names for left hand, right hand, left foot, right foot, head, comma "
                "separated; an empty name keeps the name heuristic (\"LHand,RHand,,,\")");
  b->add_option("--up-axis", bake->up_axis,
                "The world's up axis of the motion: auto (default: from the motion, per skeleton), "
                "+y, +z, -z, ...");
  b->add_flag("--json", bake->json,
              "Print the bake's statistics as JSON (sizes by section, times, skipped files)");
  b->callback([bake, exit_code] {
    BakeStats stats;
    BakeOptions options = bake->options;
    if (runtime::Status s = ParseEndEffectors(bake->end_effectors, &options.end_effectors);
        !s.ok()) {
      *exit_code = Fail(s);
      return;
    }
    if (runtime::Status s = ParseUpAxisOption(bake->up_axis, &options.up_axis); !s.ok()) {
      *exit_code = Fail(s);
      return;
    }
    if (::isatty(STDERR_FILENO)) {  // a progress bar on a terminal, nothing otherwise
      options.progress = [](size_t done, size_t total) {
        const int width = 40;
        const int filled = static_cast<int>(width * done / std::max<size_t>(total, 1));
        std::fprintf(stderr, "\r[%s%s] %zu/%zu files", std::string(filled, '#').c_str(),
                     std::string(width - filled, ' ').c_str(), done, total);
        if (done == total) std::fprintf(stderr, "\n");
      };
    }
    if (runtime::Status s = Bake(bake->inputs, bake->out, options, &stats); !s.ok()) {
      *exit_code = Fail(s);
      return;
    }
    for (const std::string& why : stats.skipped) std::fprintf(stderr, "skipped: %s\n", why.c_str());
    for (const std::string& why : stats.unindexed) {
      std::fprintf(stderr, "not indexed (stored, never searched): %s\n", why.c_str());
    }
    if (!stats.skipped.empty()) {
      std::fprintf(stderr, "skipped %zu of %zu files\n", stats.skipped.size(), stats.files);
    }
    if (bake->json) {
      std::printf("%s\n", baker::BakeStatsJson(bake->out, stats).c_str());
      *exit_code = 0;
      return;
    }
    std::printf(
        "%s: %zu clips from %zu files in %zu groups, %llu -> %llu bytes (%.2f%%) in %.2f s\n",
        bake->out.c_str(), stats.clips, stats.files - stats.skipped.size(), stats.groups,
        static_cast<unsigned long long>(stats.original_bytes),
        static_cast<unsigned long long>(stats.file_bytes),
        stats.original_bytes ? 100.0 * double(stats.file_bytes) / double(stats.original_bytes)
                             : 0.0,
        stats.total_seconds);
    *exit_code = 0;
  });

  struct InfoArgs {
    std::string db;
    bool json = false, clips = false;
  };
  auto info = std::make_shared<InfoArgs>();
  CLI::App* i = app.add_subcommand("info", "Describe a database");
  i->add_option("db", info->db, "Database file")->required();
  i->add_flag("--json", info->json, "Print JSON");
  i->add_flag("--clips", info->clips,
              "Also one row per clip: group, frames, source and stored bytes, labels");
  i->callback([info, exit_code] { *exit_code = RunInfo(info->db, info->json, info->clips); });

  auto verify = std::make_shared<std::string>();
  CLI::App* v = app.add_subcommand("verify", "Check every checksum and decode every clip");
  v->add_option("db", *verify, "Database file")->required();
  v->callback([verify, exit_code] { *exit_code = RunVerify(*verify); });

  struct ExtractArgs {
    std::string db, out, clip;
  };
  auto extract = std::make_shared<ExtractArgs>();
  CLI::App* e = app.add_subcommand("extract", "Write the source files back (BVH byte for byte)");
  e->add_option("db", extract->db, "Database file")->required();
  e->add_option("--out", extract->out, "Output folder")->required();
  e->add_option("--clip", extract->clip, "Only this clip");
  e->callback(
      [extract, exit_code] { *exit_code = RunExtract(extract->db, extract->out, extract->clip); });
}

}  // namespace mocapdb::baker
