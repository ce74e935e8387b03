// `mocapdb bench query`'s results and how they are reported: the console table, JSON, the
// precision/recall picture (the paper's Figure 4) and the latency table (its Table 2).
#pragma once

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace mocapdb::baker::bench_query {

constexpr int kRankDepth = 10;  // precision/recall curves and AP over the top 10
constexpr int kReportedK[] = {1, 3, 5, 10};

struct ConfigResult {
  std::string name;
  int top_k = 0;
  // Fewer than kRankDepth results (what fewer results cost): latency only, no precision.
  bool ranked() const { return top_k >= kRankDepth; }
  std::vector<double> precision, recall;  // at K = 1..kRankDepth, mean over queries
  double map = 0;                         // mean AP@10
  double top5_overlap = 0;                // share of nofilter's top 5 found in this top 5
  std::vector<double> latency_ms;         // per query
  double candidates = 0, matched = 0, bounded = 0, partial = 0, decode_ms = 0, features_ms = 0,
         dtw_ms = 0, filter_ms = 0, bounds_ms = 0;
  size_t queries = 0;
};

struct SetResult {
  std::string name;
  size_t clips = 0, queries = 0;
  uint64_t original_bytes = 0, file_bytes = 0;
  bool evaluated = true;     // false: latency only (synthetic set)
  double prepare_ms = 0;     // mean query preparation (features and index of the query)
  double query_seconds = 0;  // queries of this length from the middle of their clip (0: whole)
  std::vector<ConfigResult> configs;
};

// The p-th percentile (0..1) of `v`, a value of it (the nearest rank).
double Percentile(std::vector<double> v, double p);

// A set's rows on stdout; its JSON; an SVG of every evaluated set's precision against recall;
// a markdown table of p50 / p99 per set and configuration.
void PrintSet(const SetResult& s);
nlohmann::json SetJson(const SetResult& s);
std::string Svg(const std::vector<SetResult>& sets);
std::string LatencyTable(const std::vector<SetResult>& sets);

}  // namespace mocapdb::baker::bench_query
