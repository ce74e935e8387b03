// `mocapdb query`: the runtime's three-step search from the command line.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.h"
#include "mocapdb/baker/json_text.h"
#include "mocapdb/importers/import.h"
#include "mocapdb/runtime/search.h"

namespace mocapdb::baker {

namespace {

runtime::Status ParseFrameRange(const std::string& text, runtime::FrameRange* range) {
  *range = runtime::FrameRange();
  if (text.empty()) return runtime::Status::Ok();
  const size_t colon = text.find(':');
  const auto number = [](const std::string& s, uint32_t* v) {
    if (s.empty() || s.size() > 9 || s.find_first_not_of("0123456789") != std::string::npos)
      return false;
    *v = static_cast<uint32_t>(std::stoul(s));
    return true;
  };
  if (colon == std::string::npos || !number(text.substr(0, colon), &range->begin) ||
      (colon + 1 < text.size() && !number(text.substr(colon + 1), &range->end))) {
    return runtime::Status::Error("--frames '" + text +
                                  "': expected A:B (frames [A, B), B may be "
                                  "left out for the clip's end)");
  }
  return runtime::Status::Ok();
}

runtime::Status PrepareQueryArgument(
    const runtime::Database& db, const std::string& query, runtime::FrameRange range,
    const std::array<std::string, runtime::kEndEffectorCount>& end_effectors,
    std::optional<runtime::UpAxis> up, std::string* described, runtime::Query* out) {
  std::error_code ec;
  if (!std::filesystem::exists(query, ec)) {
    const int clip = db.FindClip(query);
    if (clip < 0) {
      return runtime::Status::Error(query + ": neither a file nor a clip of the database");
    }
    *described = "clip " + query + " of the database";
    return runtime::PrepareQuery(db, uint32_t(clip), range, out);
  }
  std::vector<importers::ImportedClip> clips;
  if (runtime::Status s = importers::ImportFile(query, {.gltf = {}, .bvh_format = false}, &clips);
      !s.ok())
    return s;
  if (clips.empty()) return runtime::Status::Error(query + ": no motion in the file");
  const runtime::Clip& clip = clips.front().clip;
  *described = query + (clips.size() > 1 ? " (first of " + std::to_string(clips.size()) +
                                               " animations: " + clip.name + ")"
                                         : "");
  // The up axis and unit are said: when the file's skeleton is not the database's, they are the
  // file's own (the axis a guess from its motion).
  runtime::FeatureJoints joints;
  if (runtime::Status s = runtime::PrepareQuery(db, clip, end_effectors, range, out, up, &joints);
      !s.ok()) {
    return s.Prefixed(query);
  }
  char legs[32];
  std::snprintf(legs, sizeof legs, ", legs %g", joints.leg_length);
  *described += std::string(", up ") + runtime::UpAxisName(joints.up) + legs;
  return runtime::Status::Ok();
}

// The clips that have every KEY=VALUE label asked for (none asked: `mask` stays empty, every
// clip). A label no clip has is an error rather than an empty result: it is most often a typo.
runtime::Status EligibleClips(const runtime::Database& db, const std::vector<std::string>& labels,
                              std::vector<uint8_t>* mask, uint32_t* count) {
  mask->clear();
  *count = uint32_t(db.clips().size());
  std::vector<uint8_t> with;
  for (const std::string& label : labels) {
    const size_t eq = label.find('=');
    if (eq == std::string::npos || eq == 0) {
      return runtime::Status::Error("--label '" + label + "': expected KEY=VALUE");
    }
    if (db.ClipsWithLabel(std::string_view(label).substr(0, eq),
                          std::string_view(label).substr(eq + 1), &with) == 0) {
      return runtime::Status::Error("--label '" + label + "': no clip of the database has it");
    }
    if (mask->empty()) *mask = with;
    *count = 0;
    for (size_t c = 0; c < mask->size(); ++c) {
      (*mask)[c] = (*mask)[c] != 0 && with[c] != 0;
      *count += (*mask)[c];
    }
  }
  if (*count == 0) {
    return runtime::Status::Error("--label: no clip of the database has all of the labels");
  }
  return runtime::Status::Ok();
}

nlohmann::json SearchJson(const runtime::Database& db, const std::vector<runtime::SearchHit>& hits,
                          const runtime::SearchStats& st) {
  nlohmann::json results = nlohmann::json::array();
  for (const runtime::SearchHit& h : hits) {
    const runtime::DatabaseClip& c = db.clips()[h.clip];
    nlohmann::json labels = nlohmann::json::object();
    for (const runtime::Label& l : c.labels) labels[l.key] = l.value;
    results.push_back({{"clip", c.name},
                       {"clip_id", h.clip},
                       {"labels", labels},
                       {"score", h.score},
                       {"dtw", std::isnan(h.dtw) ? nlohmann::json(nullptr) : nlohmann::json(h.dtw)},
                       {"start_frame", h.start_frame},
                       {"end_frame", h.end_frame}});
  }
  return {{"results", results},
          {"timings_ms",
           {{"group_filter", st.group_filter_ms},
            {"clip_filter", st.clip_filter_ms},
            {"bounds", st.bounds_ms},
            {"decode", st.decode_ms},
            {"features", st.features_ms},
            {"dtw", st.dtw_ms},
            {"total", st.total_ms}}},
          {"candidates",
           {{"groups", st.groups_passed},
            {"groups_total", st.groups},
            {"clips", st.clips_passed},
            {"clips_scored", st.clips_scored},
            {"clips_matched", st.clips_matched},
            {"clips_bounded", st.clips_bounded},
            {"clips_partial", st.clips_partial}}},
          {"dtw_windows",
           {{"total", st.dtw.windows},
            {"pruned_lb_kim", st.dtw.pruned_kim},
            {"pruned_lb_keogh", st.dtw.pruned_keogh},
            {"abandoned", st.dtw.abandoned},
            {"completed", st.dtw.completed},
            {"clips_pruned_by_box", st.dtw.pruned_clips}}}};
}

}  // namespace

void AddSearchOptions(CLI::App* cmd, runtime::SearchOptions* o, std::string* method) {
  if (method != nullptr) {
    cmd->add_option("--method", *method, "proposed | nofilter | nodtw | nocompress")
        ->check(CLI::IsMember({"proposed", "nofilter", "nodtw", "nocompress"}));
  }
  cmd->add_option("--group-threshold", o->group_threshold, "FilterThrLel1 (group filter)");
  cmd->add_option("--clip-threshold", o->clip_threshold, "FilterThrLel2 (clip filter)");
  cmd->add_option("--max-candidates", o->max_candidates,
                  "At most this many candidates reach DTW (0: all that pass)")
      ->check(CLI::Range(0, 1 << 30));
  cmd->add_option("--band", o->band, "Sakoe-Chiba radius, fraction of the matched length")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--dtw-step", o->dtw_step, "DTW on every N-th frame")->check(CLI::Range(1, 64));
  cmd->add_flag("--lb-keogh", o->lb_keogh, "LB_Keogh before each DTW window (same results)");
  cmd->add_flag("--whole-candidates{false}", o->decode_parts,
                "Decode every candidate whole, not only the part its bound leaves (same results)");
}

void AddQueryCommand(CLI::App& app, int* exit_code) {
  struct Args {
    std::string db, query, frames, method = "proposed", end_effectors, up_axis;
    std::vector<std::string> labels;
    bool json = false;
    runtime::SearchOptions options;
  };
  auto a = std::make_shared<Args>();
  CLI::App* q = app.add_subcommand("query", "Search a database for motions like a query");
  q->add_option("db", a->db, "Database file")->required();
  q->add_option("query", a->query,
                "Motion file (.bvh, .gltf, .glb), or a clip name of the database")
      ->required();
  q->add_option("--frames", a->frames, "Frames A:B of the query (B left out: to its end)");
  q->add_option("--top", a->options.top_k, "Number of results")->check(CLI::Range(1, 100000));
  AddSearchOptions(q, &a->options, &a->method);
  q->add_option("--end-effectors", a->end_effectors,
                "The query file's left hand, right hand, left foot, right foot and head joints "
                "(as for bake)");
  q->add_option("--up-axis", a->up_axis,
                "The query file's up axis: auto (default: the database's for its skeleton, else "
                "from its motion), +y, +z, ...");
  q->add_option("--label", a->labels,
                "Only clips with this label, KEY=VALUE (content=walk); repeated: all of them")
      ->expected(1)
      ->take_all();
  q->add_flag("--json", a->json, "Print JSON");
  q->callback([a, exit_code] {
    runtime::SearchOptions options = a->options;
    runtime::ParseSearchMethod(a->method, &options.method);
    runtime::FrameRange range;
    std::array<std::string, runtime::kEndEffectorCount> end_effectors;
    if (runtime::Status s = ParseFrameRange(a->frames, &range); !s.ok()) {
      *exit_code = Fail(s);
      return;
    }
    if (runtime::Status s = ParseEndEffectors(a->end_effectors, &end_effectors); !s.ok()) {
      *exit_code = Fail(s);
      return;
    }
    std::optional<runtime::UpAxis> up;
    if (runtime::Status s = ParseUpAxisOption(a->up_axis, &up); !s.ok()) {
      *exit_code = Fail(s);
      return;
    }
    std::unique_ptr<runtime::Database> db;
    if (runtime::Status s = runtime::Database::Open(a->db, {}, &db); !s.ok()) {
      *exit_code = Fail(s);
      return;
    }
    std::vector<uint8_t> eligible;
    uint32_t eligible_count = 0;
    if (runtime::Status s = EligibleClips(*db, a->labels, &eligible, &eligible_count); !s.ok()) {
      *exit_code = Fail(s.Prefixed(a->db));
      return;
    }
    options.eligible = eligible;
    runtime::Query query;
    std::string described;
    if (runtime::Status s =
            PrepareQueryArgument(*db, a->query, range, end_effectors, up, &described, &query);
        !s.ok()) {
      *exit_code = Fail(s);
      return;
    }
    runtime::DecodedStore store;
    if (options.method == runtime::SearchMethod::kNoCompress) {
      if (runtime::Status s = runtime::DecodedStore::Load(*db, &store); !s.ok()) {
        *exit_code = Fail(s);
        return;
      }
    }
    runtime::Searcher searcher(*db, &store);
    std::vector<runtime::SearchHit> hits;
    runtime::SearchStats stats;
    if (runtime::Status s = searcher.Search(query, options, &hits, &stats); !s.ok()) {
      *exit_code = Fail(s.Prefixed(a->db + ", query " + described));  // either may be at fault
      return;
    }
    if (a->json) {
      nlohmann::json j = SearchJson(*db, hits, stats);
      j["query"] = {{"source", described}, {"frames", query.frame_count()}};
      j["method"] = runtime::SearchMethodName(options.method);
      j["eligible_clips"] = eligible_count;
      std::cout << JsonText(j) << "\n";
      return;
    }
    std::printf("query: %s, %u frames; method %s", described.c_str(), query.frame_count(),
                runtime::SearchMethodName(options.method));
    if (!eligible.empty())
      std::printf("; %u of %zu clips have the labels", eligible_count, db->clips().size());
    std::printf("\n");
    std::printf("%4s  %-40s %-22s %7s %10s %13s\n", "rank", "clip", "content", "score", "dtw",
                "frames");
    for (size_t i = 0; i < hits.size(); ++i) {
      const runtime::SearchHit& h = hits[i];
      const runtime::DatabaseClip& c = db->clips()[h.clip];
      const std::string* content = runtime::FindLabel(c.labels, "content");
      std::printf("%4zu  %-40s %-22s %7.3f %10.4g %6u:%-6u\n", i + 1, c.name.c_str(),
                  content != nullptr ? content->c_str() : "", h.score, h.dtw, h.start_frame,
                  h.end_frame);
    }
    std::printf(
        "groups %u/%u, clips %u/%u scored, %u matched by DTW, %u skipped by their bounds; %.3f ms "
        "(filters %.3f, bounds %.3f, decode %.3f, features %.3f, DTW %.3f)\n",
        stats.groups_passed, stats.groups, stats.clips_passed, stats.clips_scored,
        stats.clips_matched, stats.clips_bounded, stats.total_ms,
        stats.group_filter_ms + stats.clip_filter_ms, stats.bounds_ms, stats.decode_ms,
        stats.features_ms, stats.dtw_ms);
  });
}

}  // namespace mocapdb::baker
