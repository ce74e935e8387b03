// bake_bench: the paper's Table 1 on our data. For each data set (and all of them together):
// original size and file count, index, alpha and compressed sizes, total size, and indexing,
// clustering, compression and total time, beside the paper's row for the nearest database, with
// xz -9 on the same files in the same run.

#include <chrono>
#include <cstdio>

#include <CLI/CLI.hpp>

#include "mocapdb/baker/bake.h"
#include "mocapdb/baker/json_text.h"
#include "mocapdb/importers/file_io.h"
#include "peers.h"

namespace {

struct PaperRow {
  const char* name;
  double mb, files, index, alpha, comp, total, t_index, t_cluster, t_comp, t_total;
};
// Wang et al. 2011, Table 1 (MB and seconds; a 2.26 GHz Core Duo).
constexpr PaperRow kPaper[] = {
    {"paper DB1", 39, 134, 0.23, 0.25, 9.76, 10.24, 2.23, 0.23, 14.79, 17.25},
    {"paper DB2", 172, 121, 0.21, 0.23, 45.25, 45.69, 9.98, 0.17, 63.67, 73.82},
    {"paper DB3", 290, 233, 0.40, 0.52, 72.78, 73.70, 15.90, 0.45, 107.49, 123.84},
};

const PaperRow& Nearest(double mb) {
  const PaperRow* best = &kPaper[0];
  for (const PaperRow& p : kPaper) {
    if (std::abs(p.mb - mb) < std::abs(best->mb - mb)) best = &p;
  }
  return *best;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mocapdb;
  CLI::App app{"bake_bench: the paper's Table 1 with mocapdb's baker, and xz -9 beside it"};
  std::vector<std::string> folders;
  std::string labels, json_path, out = "/tmp/bake_bench.mocapdb";
  int threads = 0;
  app.add_option("folders", folders, "Folders of motion files (each alone, then all together)")
      ->required();
  app.add_option("--labels", labels, "Labels CSV");
  app.add_option("--threads", threads, "Baker threads (default: one per core)");
  app.add_option("--out", out, "Where to write the database (overwritten)");
  app.add_option("--json", json_path, "Write the results as JSON here");
  CLI11_PARSE(app, argc, argv);

  std::vector<std::vector<std::string>> sets;
  for (const std::string& f : folders) sets.push_back({f});
  if (folders.size() > 1) sets.push_back(folders);
  std::printf("%-40s %6s %10s %9s %9s %9s %10s %10s %8s %8s %8s %8s %9s %9s\n", "database", "files",
              "orig MB", "index MB", "bounds MB", "alpha MB", "comp MB", "total MB", "index s",
              "clust s", "comp s", "total s", "xz-9 MB", "xz-9 s");
  nlohmann::json rows = nlohmann::json::array();
  for (const std::vector<std::string>& inputs : sets) {
    baker::BakeOptions options;
    options.labels_csv = labels;
    options.threads = threads;
    baker::BakeStats st;
    if (runtime::Status s = baker::Bake(inputs, out, options, &st); !s.ok()) {
      std::fprintf(stderr, "error: %s\n", s.message().c_str());
      return 1;
    }
    // xz -9 on the same files, one after another, as `xz -9` would.
    std::vector<std::string> files;
    for (const std::string& in : inputs) {
      std::vector<std::string> found;
      (void)importers::FindMotionFiles(in, &found);
      files.insert(files.end(), found.begin(), found.end());
    }
    size_t xz_bytes = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (const std::string& f : files) {
      std::string text;
      (void)importers::ReadFile(f, uint64_t{1} << 32, &text);
      xz_bytes += bench::CompressText(bench::TextCodec::kXz9, text).size();
    }
    const double xz_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::string name;
    for (const std::string& in : inputs)
      name += (name.empty() ? "" : " + ") + in.substr(in.find_last_of('/') + 1);
    const double mb = 1e6;
    // The paper stores alpha values beside the data; a clip of codec version 5 stores no alpha
    // table (it is the paper's, fixed), and its per-cluster choices are in the compressed data.
    const double alpha = 0.0;
    std::printf(
        "%-40s %6zu %10.2f %9.3f %9.3f %9.3f %10.2f %10.2f %8.2f %8.2f %8.2f %8.2f %9.2f %9.2f\n",
        name.c_str(), st.files, double(st.original_bytes) / mb, double(st.index_bytes) / mb,
        double(st.bound_bytes) / mb, alpha / mb, double(st.compressed_bytes) / mb,
        double(st.file_bytes) / mb, st.index_seconds, st.cluster_seconds, st.compress_seconds,
        st.total_seconds, double(xz_bytes) / mb, xz_s);
    const PaperRow& p = Nearest(double(st.original_bytes) / mb);
    std::printf("%-40s %6.0f %10.2f %9.3f %9s %9.3f %10.2f %10.2f %8.2f %8.2f %8.2f %8.2f\n",
                p.name, p.files, p.mb, p.index, "", p.alpha, p.comp, p.total, p.t_index,
                p.t_cluster, p.t_comp, p.t_total);
    // The bake's own statistics (what `mocapdb bake --json` prints), and the comparison.
    rows.push_back({{"set", name},
                    {"bake", nlohmann::json::parse(baker::BakeStatsJson(out, st))},
                    {"alpha_bytes", alpha},
                    {"xz9_bytes", xz_bytes},
                    {"xz9_seconds", xz_s},
                    {"paper_row", p.name}});
  }
  std::printf(
      "(index and compression times are summed over the baker's threads; total is wall time)\n");
  if (!json_path.empty()) {
    if (runtime::Status s = importers::WriteFileAtomic(json_path, baker::JsonText(rows) + "\n");
        !s.ok()) {
      std::fprintf(stderr, "error: %s\n", s.message().c_str());
      return 1;
    }
  }
  return 0;
}
