// `mocapdb list PATH...`: imports every motion file and prints one row per clip.

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.h"
#include "mocapdb/baker/json_text.h"
#include "mocapdb/importers/import.h"
#include "mocapdb/importers/labels.h"

namespace mocapdb::baker {

namespace {

struct ListOptions {
  std::vector<std::string> paths;
  std::string labels_csv;
  bool json = false;
  double resample_fps = 30.0;
};

int RunList(const ListOptions& o) {
  importers::ImportOptions import_options;
  import_options.gltf.resample_fps = o.resample_fps;
  nlohmann::json rows = nlohmann::json::array();
  int failures = 0;
  if (!o.json) {
    // joints: without BVH end sites, which carry no channels.
    std::printf("%-40s %6s %8s %7s %7s %9s  %-6s %s\n", "name", "joints", "channels", "frames",
                "fps", "duration", "format", "labels");
  }
  for (const std::string& path : o.paths) {
    importers::LabelTable labels;
    if (const std::string csv = importers::LabelsCsvFor(path, o.labels_csv); !csv.empty()) {
      if (runtime::Status s = labels.Load(csv); !s.ok()) {
        std::cerr << "error: " << s.message() << "\n";
        ++failures;
      }
    }
    std::vector<std::string> files;
    if (runtime::Status s = importers::FindMotionFiles(path, &files); !s.ok()) {
      std::cerr << "error: " << s.message() << "\n";
      ++failures;
      continue;
    }
    for (const std::string& file : files) {
      std::vector<importers::ImportedClip> clips;
      if (runtime::Status s = importers::ImportFile(file, import_options, &clips); !s.ok()) {
        std::cerr << "error: " << s.message() << "\n";
        ++failures;
        continue;
      }
      for (importers::ImportedClip& c : clips) {
        if (const auto* l = labels.Find(file)) {
          for (const runtime::Label& label : *l) c.clip.SetLabel(label.key, label.value);
        }
        const runtime::Clip& clip = c.clip;
        const char* format = importers::SourceFormatName(c.format);
        if (o.json) {
          nlohmann::json labels_json = nlohmann::json::object();
          for (const runtime::Label& l : clip.labels) labels_json[l.key] = l.value;
          rows.push_back({{"name", clip.name},
                          {"file", file},
                          {"joints", clip.skeleton.joint_count_excluding_end_sites()},
                          {"end_sites", clip.skeleton.joint_count() -
                                            clip.skeleton.joint_count_excluding_end_sites()},
                          {"channels", clip.channel_count()},
                          {"frames", clip.frame_count},
                          {"fps", clip.fps()},
                          {"duration", clip.duration()},
                          {"format", format},
                          {"labels", labels_json}});
          if (c.format == importers::SourceFormat::kBvh) {
            rows.back()["bvh_motion_verbatim"] = c.bvh.motion_verbatim;
            rows.back()["bvh_exceptions"] = c.bvh.exceptions.size();
          }
        } else {
          std::printf("%-40s %6d %8d %7d %7.2f %8.3fs  %-6s %s\n", clip.name.c_str(),
                      clip.skeleton.joint_count_excluding_end_sites(), clip.channel_count(),
                      clip.frame_count, clip.fps(), clip.duration(), format,
                      JoinLabels(clip.labels).c_str());
        }
      }
    }
  }
  if (o.json) std::cout << JsonText(rows) << "\n";
  return failures == 0 ? 0 : 1;
}

}  // namespace

void AddListCommand(CLI::App& app, int* exit_code) {
  auto options = std::make_shared<ListOptions>();
  CLI::App* cmd = app.add_subcommand(
      "list", "Import every motion file (BVH, glTF) under the paths and print one row per clip");
  cmd->add_option("paths", options->paths, "Motion files or folders")->required();
  cmd->add_option("--labels", options->labels_csv,
                  "Labels CSV (default: labels.csv inside each folder given)");
  cmd->add_flag("--json", options->json, "Print JSON instead of a table");
  cmd->add_option("--resample-fps", options->resample_fps,
                  "Rate for glTF animations without one uniform keyframe grid")
      ->check(CLI::Range(0.001, 10000.0));
  cmd->callback([options, exit_code] { *exit_code = RunList(*options); });
}

}  // namespace mocapdb::baker
