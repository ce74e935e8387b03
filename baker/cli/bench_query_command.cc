// `mocapdb bench query`: the paper's retrieval evaluation (Figure 4, Table 2), leave-one-out.
//
// Each input folder is baked into a database of its own, all of them together into another, all
// of them repeated into a synthetic larger one (latency only: its clips repeat), and their clips
// joined into long takes (latency only, queried by a second of each: a take holds many contents).
// Every clip of a database is a query against the others; the relevant clips are those with its
// content label.

#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>

#include "bench_query_report.h"
#include "commands.h"
#include "mocapdb/baker/bake.h"
#include "mocapdb/baker/json_text.h"
#include "mocapdb/baker/takes.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/labels.h"
#include "mocapdb/runtime/search.h"

namespace mocapdb::baker {

namespace {

using bench_query::ConfigResult;
using bench_query::kRankDepth;
using bench_query::SetResult;

struct Config {
  std::string name;
  runtime::SearchOptions options;
  bool cold = true;  // clear the decoded-clip cache before every query
};

std::string Content(const runtime::DatabaseClip& c) {
  const std::string* content = runtime::FindLabel(c.labels, "content");
  return content != nullptr ? *content : "";
}

// The frames a query takes of its clip: all of it, or `seconds` from the middle (a short query
// against clips longer than it: subsequence matching).
runtime::FrameRange QueryFrames(const runtime::DatabaseClip& clip, double seconds) {
  if (!(seconds > 0) || !(clip.frame_time > 0)) return {};
  const double wanted = std::max(2.0, std::round(seconds / clip.frame_time));
  if (wanted >= double(clip.frame_count)) return {};
  const uint32_t count = uint32_t(wanted), begin = (clip.frame_count - count) / 2;
  return {begin, begin + count};
}

runtime::Status RunSet(const std::string& db_path, const std::vector<Config>& configs,
                       size_t max_queries, double query_seconds, bool evaluate, SetResult* out) {
  std::unique_ptr<runtime::Database> db;
  if (runtime::Status s = runtime::Database::Open(db_path, {}, &db); !s.ok()) return s;
  out->clips = db->clips().size();
  out->file_bytes = db->file_size();
  for (const auto& c : db->clips()) out->original_bytes += c.original_bytes;
  out->evaluated = evaluate;
  out->query_seconds = query_seconds;
  runtime::DecodedStore store;
  if (runtime::Status s = runtime::DecodedStore::Load(*db, &store); !s.ok()) return s;
  runtime::Searcher searcher(*db, &store);

  // Queries: clips with at least one other clip of their content, evenly spread if capped.
  // Unindexed clips (no hands, feet and head) are neither queries nor relevant: no search sees
  // them.
  std::map<std::string, size_t> per_content;
  for (uint32_t i = 0; i < db->clips().size(); ++i) {
    if (db->indexed(i)) ++per_content[Content(db->clips()[i])];
  }
  std::vector<uint32_t> queries;
  for (uint32_t i = 0; i < db->clips().size(); ++i) {
    const std::string content = Content(db->clips()[i]);
    if (db->indexed(i) && (!evaluate || (!content.empty() && per_content[content] > 1))) {
      queries.push_back(i);
    }
  }
  if (max_queries > 0 && queries.size() > max_queries) {
    std::vector<uint32_t> picked;
    for (size_t k = 0; k < max_queries; ++k)
      picked.push_back(queries[k * queries.size() / max_queries]);
    queries = picked;
  }
  out->queries = queries.size();
  out->configs.assign(configs.size(), ConfigResult());
  for (size_t c = 0; c < configs.size(); ++c) {
    out->configs[c].name = configs[c].name;
    out->configs[c].top_k = configs[c].options.top_k;
    out->configs[c].precision.assign(kRankDepth, 0);
    out->configs[c].recall.assign(kRankDepth, 0);
  }
  const size_t nofilter =
      size_t(std::find_if(configs.begin(), configs.end(),
                          [](const Config& c) {
                            return c.options.method == runtime::SearchMethod::kNoFilter;
                          }) -
             configs.begin());

  runtime::Query query;
  std::vector<runtime::SearchHit> hits;
  std::vector<std::vector<uint32_t>> top(configs.size());
  for (uint32_t q : queries) {
    const auto t0 = std::chrono::steady_clock::now();
    const runtime::FrameRange range = QueryFrames(db->clips()[q], query_seconds);
    if (runtime::Status s = runtime::PrepareQuery(*db, q, range, &query); !s.ok()) return s;
    out->prepare_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const std::string content = Content(db->clips()[q]);
    const double relevant = std::max(1.0, double(per_content[content]) - 1);
    for (size_t c = 0; c < configs.size(); ++c) {
      runtime::SearchOptions options = configs[c].options;
      options.exclude_clip = int(q);
      if (configs[c].cold) db->ClearCache();
      runtime::SearchStats st;
      if (runtime::Status s = searcher.Search(query, options, &hits, &st); !s.ok()) return s;
      ConfigResult& r = out->configs[c];
      ++r.queries;
      r.latency_ms.push_back(st.total_ms);
      r.candidates += st.clips_passed;
      r.matched += st.clips_matched;
      r.bounded += st.clips_bounded;
      r.partial += st.clips_partial;
      r.bounds_ms += st.bounds_ms;
      r.decode_ms += st.decode_ms;
      r.features_ms += st.features_ms;
      r.dtw_ms += st.dtw_ms;
      r.filter_ms += st.group_filter_ms + st.clip_filter_ms;
      top[c].clear();
      int found = 0;
      double ap = 0;
      for (int k = 0; k < kRankDepth; ++k) {
        if (size_t(k) < hits.size()) {
          top[c].push_back(hits[k].clip);
          if (Content(db->clips()[hits[k].clip]) == content) {
            ++found;
            ap += double(found) / double(k + 1);
          }
        }
        r.precision[k] += double(found) / double(k + 1);
        r.recall[k] += double(found) / relevant;
      }
      r.map += ap / std::min(relevant, double(kRankDepth));
    }
    if (nofilter < configs.size()) {
      const size_t n = std::min<size_t>(5, top[nofilter].size());
      const std::set<uint32_t> reference(top[nofilter].begin(), top[nofilter].begin() + long(n));
      for (size_t c = 0; c < configs.size(); ++c) {
        size_t shared = 0;
        for (size_t k = 0; k < std::min<size_t>(5, top[c].size()); ++k)
          shared += reference.count(top[c][k]);
        out->configs[c].top5_overlap += n ? double(shared) / double(n) : 1.0;
      }
    }
  }
  const double nq = std::max<double>(1, double(queries.size()));
  out->prepare_ms /= nq;
  for (ConfigResult& r : out->configs) {
    for (int k = 0; k < kRankDepth; ++k) r.precision[k] /= nq, r.recall[k] /= nq;
    r.map /= nq;
    r.top5_overlap /= nq;
    r.candidates /= nq, r.matched /= nq, r.decode_ms /= nq, r.features_ms /= nq;
    r.dtw_ms /= nq, r.filter_ms /= nq, r.bounded /= nq, r.partial /= nq;
    r.bounds_ms /= nq;
  }
  return runtime::Status::Ok();
}

}  // namespace

void AddBenchQueryCommand(CLI::App& app, int* exit_code) {
  struct Args {
    std::vector<std::string> inputs;
    std::string labels, out_dir = "bench";
    size_t max_queries = 0, repeat_queries = 40;
    double query_seconds = 0;
    int takes = 20, rate_multiple = 0;
    int repeat = 4, threads = 0;
    runtime::SearchOptions options;
  };
  auto a = std::make_shared<Args>();
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks");
  bench->require_subcommand(1);
  CLI::App* q =
      bench->add_subcommand("query", "Leave-one-out retrieval: precision, recall, latency");
  q->add_option("inputs", a->inputs, "Motion folders, one database each (and one of all)")
      ->required();
  q->add_option("--labels", a->labels, "Labels CSV with a content column");
  q->add_option("--out", a->out_dir,
                "Folder for query_results.json, query_pr.svg, query_latency.md");
  q->add_option("--queries", a->max_queries, "At most this many queries per set (0: every clip)");
  q->add_option("--repeat", a->repeat, "Copies of all inputs in the synthetic set (0: none)")
      ->check(CLI::Range(0, 64));
  q->add_option("--repeat-queries", a->repeat_queries, "Queries on the synthetic set");
  q->add_option("--threads", a->threads, "Baking threads (queries run on one)");
  q->add_option("--top", a->options.top_k, "Results per query")->check(CLI::Range(1, 1000));
  q->add_option("--query-seconds", a->query_seconds,
                "Each query is this many seconds from the middle of its clip (0: the whole clip)")
      ->check(CLI::Range(0.0, 3600.0));
  q->add_option("--rate-multiple", a->rate_multiple,
                "A synthetic set of the first input's BVH clips at this many times their frame "
                "rate, rotations by slerp in between, evaluated with the input's labels (0: no "
                "such set)")
      ->check(CLI::Range(0, 16));
  q->add_option("--takes", a->takes,
                "Clips per take in a synthetic set of long takes, queried by 1-second excerpts, "
                "and another of the faster clips with --rate-multiple (0: no such set)")
      ->check(CLI::Range(0, 100000));
  AddSearchOptions(q, &a->options, nullptr);
  q->callback([a, exit_code] {
    // The results are written after every set has run: a folder that cannot be made fails now.
    std::error_code out_ec;
    std::filesystem::create_directories(a->out_dir, out_ec);
    if (out_ec || !std::filesystem::is_directory(a->out_dir, out_ec)) {
      *exit_code = Fail(runtime::Status::Error(
          a->out_dir + ": cannot create the output folder" +
          (out_ec ? " (" + out_ec.message() + ")" : std::string(" (not a folder)"))));
      return;
    }
    // glibc moves its mmap and trim thresholds as large blocks come and go, so whether a decoded
    // clip's buffer is fresh pages (faults, zeroing) depended on the configurations measured
    // before: non-filtering's decoding took twice as long on the larger sets after one more
    // configuration ran ahead of it. Fixed thresholds give every configuration the same
    // allocator (an engine hands the library its own allocator anyway).
    mallopt(M_MMAP_THRESHOLD, 64 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
    const auto tmp =
        std::filesystem::temp_directory_path() / ("mocapdb-bench-" + std::to_string(::getpid()));
    if (std::error_code ec; !std::filesystem::create_directories(tmp, ec) && ec) {
      *exit_code = Fail(runtime::Status::Error(tmp.string() + ": " + ec.message()));
      return;
    }
    struct Cleanup {
      std::filesystem::path p;
      ~Cleanup() {
        std::error_code ec;
        std::filesystem::remove_all(p, ec);
      }
    } cleanup{tmp};
    // The configurations: ours (options as given), the paper's thresholds when they differ, and
    // the paper's three comparison methods with the same settings.
    std::vector<Config> configs;
    runtime::SearchOptions ours = a->options;
    ours.top_k = std::max(ours.top_k, kRankDepth);
    configs.push_back({"proposed", ours});
    // What fewer results cost (a motion-matching lookup wants one): latency only.
    for (const int k : {1, 5}) {
      runtime::SearchOptions fewer = ours;
      fewer.top_k = k;
      configs.push_back({"proposed, top " + std::to_string(k), fewer});
    }
    // Candidates decoded whole: what matching long clips in parts buys (short queries).
    if (ours.decode_parts) {
      runtime::SearchOptions whole = ours;
      whole.decode_parts = false;
      configs.push_back({"proposed, whole candidates", whole});
    }
    runtime::SearchOptions paper = ours;
    paper.group_threshold = 0.2, paper.clip_threshold = 0.45, paper.max_candidates = 0;
    if (paper.group_threshold != ours.group_threshold ||
        paper.clip_threshold != ours.clip_threshold ||
        paper.max_candidates != ours.max_candidates) {
      configs.push_back({"proposed, paper thresholds", paper});
    }
    // A speed-first setting: a stricter clip filter and a cap on what reaches DTW.
    runtime::SearchOptions fast = ours;
    fast.clip_threshold = std::max(ours.clip_threshold, 0.75), fast.max_candidates = 20;
    configs.push_back({"proposed, fast (0.75, max 20)", fast});
    // The paper times its method (Table 2) "with number of candidate clips = 5": the filters'
    // five best scored clips decoded and matched.
    if (ours.max_candidates == 0 || ours.max_candidates > 5) {
      runtime::SearchOptions five = ours;
      five.max_candidates = 5;
      configs.push_back({"proposed, 5 candidates (Table 2)", five});
    }
    // Thresholds 0 pass every clip with a finite score: the stored bounds alone, so the hits of
    // non-filtering (a bound never changes one) and what the bounds buy by themselves.
    runtime::SearchOptions exact = ours;
    exact.group_threshold = 0, exact.clip_threshold = 0, exact.max_candidates = 0;
    configs.push_back({"proposed, bounds only", exact});
    for (runtime::SearchMethod m : {runtime::SearchMethod::kNoFilter, runtime::SearchMethod::kNoDtw,
                                    runtime::SearchMethod::kNoCompress}) {
      runtime::SearchOptions o = ours;
      o.method = m;
      configs.push_back({runtime::SearchMethodName(m), o, m != runtime::SearchMethod::kNoCompress});
    }
    struct Set {
      std::string name;
      std::vector<std::string> inputs;
      bool evaluate;
      double query_seconds;
      std::string labels = {};  // the labels CSV, if not the one given
    };
    std::vector<Set> sets;
    for (const std::string& in : a->inputs) {
      sets.push_back({std::filesystem::path(in).filename().string(), {in}, true, a->query_seconds});
    }
    if (a->inputs.size() > 1) {
      std::string name;
      for (const Set& s : sets) name += (name.empty() ? "" : " + ") + s.name;
      sets.push_back({name, a->inputs, true, a->query_seconds});
    }
    if (a->repeat > 1) {
      Set synthetic{
          sets.back().name + " x" + std::to_string(a->repeat), {}, false, a->query_seconds};
      for (int r = 0; r < a->repeat; ++r)
        synthetic.inputs.insert(synthetic.inputs.end(), a->inputs.begin(), a->inputs.end());
      sets.push_back(synthetic);
    }
    std::optional<std::string> faster_set;  // the faster clips' folder
    if (a->rate_multiple > 1) {
      // Written where the input lies relative to its labels' folder, with a copy of the labels
      // beside it: the clips keep their labels and the set is evaluated as its source is (an
      // input outside that folder, or no labels: latency only).
      const std::string csv = importers::LabelsCsvFor(a->inputs[0], a->labels);
      std::error_code ec;
      const std::filesystem::path from =
          std::filesystem::absolute(csv, ec).lexically_normal().parent_path();
      std::filesystem::path rel =
          std::filesystem::absolute(a->inputs[0], ec).lexically_normal().lexically_relative(from);
      if (!std::filesystem::is_directory(a->inputs[0], ec)) rel = rel.parent_path();  // a file
      const bool labelled = !csv.empty() && !rel.empty() && *rel.begin() != "..";
      const std::filesystem::path root = tmp / "faster";
      const std::filesystem::path dir = labelled ? root / rel : root;
      size_t written = 0;
      if (runtime::Status s =
              WriteFasterClips({a->inputs[0]}, a->rate_multiple, dir.string(), &written);
          !s.ok()) {
        *exit_code = Fail(s);
        return;
      }
      const std::string labels = (root / "labels.csv").string();
      if (labelled && !std::filesystem::copy_file(csv, labels, ec)) {
        *exit_code =
            Fail(runtime::Status::Error(labels + ": cannot copy the labels: " + ec.message()));
        return;
      }
      if (written > 0) faster_set = dir.string();
      if (written > 1) {
        sets.push_back(
            {sets[0].name + " at " + std::to_string(a->rate_multiple) + "x its frame rate",
             {dir.string()},
             labelled,
             a->query_seconds,
             labelled ? labels : ""});
      }
    }
    // Long takes of the inputs, and of the faster clips where there are some (a studio's takes
    // at 120 Hz: the longest candidates a search meets).
    std::vector<std::pair<std::string, std::vector<std::string>>> takes_of;
    if (a->takes > 0) takes_of.push_back({"", a->inputs});
    if (a->takes > 0 && faster_set.has_value()) {
      takes_of.push_back({" at " + std::to_string(a->rate_multiple) + "x", {*faster_set}});
    }
    for (size_t t = 0; t < takes_of.size(); ++t) {
      const std::filesystem::path dir = tmp / ("takes" + std::to_string(t));
      size_t written = 0;
      if (runtime::Status s =
              WriteJoinedTakes(takes_of[t].second, a->takes, dir.string(), &written);
          !s.ok()) {
        *exit_code = Fail(s);
        return;
      }
      if (written > 1) {
        sets.push_back(
            {"long takes" + takes_of[t].first + " (" + std::to_string(a->takes) + " clips each)",
             {dir.string()},
             false,
             a->query_seconds > 0 ? a->query_seconds : 1.0});
      }
    }
    std::vector<SetResult> results;
    for (size_t i = 0; i < sets.size(); ++i) {
      BakeOptions bake;
      bake.labels_csv = sets[i].labels.empty() ? a->labels : sets[i].labels;
      bake.threads = a->threads;
      BakeStats stats;
      const std::string path = (tmp / ("set" + std::to_string(i) + ".mocapdb")).string();
      if (runtime::Status s = Bake(sets[i].inputs, path, bake, &stats); !s.ok()) {
        *exit_code = Fail(s);
        return;
      }
      SetResult r;
      r.name = sets[i].name;
      const size_t max_queries = sets[i].evaluate ? a->max_queries : a->repeat_queries;
      if (runtime::Status s =
              RunSet(path, configs, max_queries, sets[i].query_seconds, sets[i].evaluate, &r);
          !s.ok()) {
        *exit_code = Fail(s);
        return;
      }
      bench_query::PrintSet(r);
      results.push_back(std::move(r));
      std::error_code ec;
      std::filesystem::remove(path, ec);  // in the temporary folder, removed at the end anyway
    }
    nlohmann::json j = nlohmann::json::array();
    for (const SetResult& r : results) j.push_back(bench_query::SetJson(r));
    nlohmann::json doc = {{"sets", j},
                          {"options",
                           {{"group_threshold", ours.group_threshold},
                            {"clip_threshold", ours.clip_threshold},
                            {"max_candidates", ours.max_candidates},
                            {"band", ours.band},
                            {"dtw_step", ours.dtw_step},
                            {"lb_keogh", ours.lb_keogh},
                            {"top_k", ours.top_k},
                            {"query_seconds", a->query_seconds}}}};
    const std::filesystem::path dir(a->out_dir);
    for (const auto& [file, text] :
         {std::pair{"query_results.json", JsonText(doc) + "\n"},
          std::pair{"query_pr.svg", bench_query::Svg(results)},
          std::pair{"query_latency.md", bench_query::LatencyTable(results)}}) {
      if (runtime::Status s = importers::WriteFileAtomic((dir / file).string(), text); !s.ok()) {
        *exit_code = Fail(s);
        return;
      }
    }
    std::printf("\nwrote %s, %s and %s\n", (dir / "query_results.json").c_str(),
                (dir / "query_pr.svg").c_str(), (dir / "query_latency.md").c_str());
  });
}

}  // namespace mocapdb::baker
