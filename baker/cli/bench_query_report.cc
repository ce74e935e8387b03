// `mocapdb bench query`'s reports (bench_query_report.h).

#include "bench_query_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>

namespace mocapdb::baker::bench_query {

namespace {

std::string XmlEscaped(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '<') {
      out += "&lt;";
    } else if (c == '>') {
      out += "&gt;";
    } else if (c == '&') {
      out += "&amp;";
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, size_t(std::ceil(p * double(v.size()))) - (p > 0));
  return v[i];
}

// The precision/recall picture: one panel per evaluated set, a curve per configuration through
// K = 1..10 (recall grows with K, precision mostly falls).
std::string Svg(const std::vector<SetResult>& sets) {
  std::vector<const SetResult*> shown;
  for (const SetResult& s : sets) {
    if (s.evaluated) shown.push_back(&s);
  }
  const int w = 360, h = 320, pad = 50;
  const char* colors[] = {"#d62728", "#1f77b4", "#2ca02c", "#9467bd",
                          "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};
  constexpr size_t kColors = sizeof colors / sizeof colors[0];
  std::string svg;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" "
                "font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%%\" "
                "height=\"100%%\" fill=\"white\"/>\n",
                int(w * shown.size()), h + 90);
  svg += buf;
  for (size_t p = 0; p < shown.size(); ++p) {
    const SetResult& s = *shown[p];
    const int x0 = int(p) * w + pad, y0 = h - pad, pw = w - pad - 15, ph = h - 2 * pad;
    const auto X = [&](double r) { return x0 + r * pw; };
    const auto Y = [&](double v) { return y0 - v * ph; };
    std::snprintf(buf, sizeof buf,
                  "<text x=\"%d\" y=\"25\" font-size=\"13\">%s (%zu queries)</text>\n"
                  "<rect x=\"%d\" y=\"%d\" width=\"%d\" height=\"%d\" fill=\"none\" "
                  "stroke=\"black\"/>\n",
                  x0, XmlEscaped(s.name).c_str(), s.queries, x0, y0 - ph, pw, ph);
    svg += buf;
    for (int t = 0; t <= 5; ++t) {
      const double v = t / 5.0;
      std::snprintf(buf, sizeof buf,
                    "<text x=\"%.1f\" y=\"%d\" text-anchor=\"middle\">%.1f</text>"
                    "<text x=\"%d\" y=\"%.1f\" text-anchor=\"end\">%.1f</text>"
                    "<line x1=\"%d\" x2=\"%d\" y1=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>\n",
                    X(v), y0 + 15, v, x0 - 5, Y(v) + 4, v, x0, x0 + pw, Y(v), Y(v));
      svg += buf;
    }
    std::snprintf(buf, sizeof buf,
                  "<text x=\"%.1f\" y=\"%d\" text-anchor=\"middle\">recall</text>"
                  "<text x=\"%d\" y=\"%.1f\" transform=\"rotate(-90 %d %.1f)\" "
                  "text-anchor=\"middle\">precision</text>\n",
                  X(0.5), y0 + 32, x0 - 35, Y(0.5), x0 - 35, Y(0.5));
    svg += buf;
    for (size_t c = 0, slot = 0; c < s.configs.size(); ++c) {
      const ConfigResult& r = s.configs[c];
      if (!r.ranked()) continue;
      const char* color = colors[slot++ % kColors];  // as the legend's
      std::string points;
      for (int k = 0; k < kRankDepth; ++k) {
        std::snprintf(buf, sizeof buf, "%.1f,%.1f ", X(r.recall[k]), Y(r.precision[k]));
        points += buf;
      }
      std::snprintf(buf, sizeof buf,
                    "<polyline points=\"%s\" fill=\"none\" stroke=\"%s\" stroke-width=\"1.5\"/>\n",
                    points.c_str(), color);
      svg += buf;
      for (int k = 0; k < kRankDepth; ++k) {
        std::snprintf(buf, sizeof buf, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"2.5\" fill=\"%s\"/>\n",
                      X(r.recall[k]), Y(r.precision[k]), color);
        svg += buf;
      }
    }
  }
  // Legend under the panels.
  if (!shown.empty()) {
    for (size_t c = 0, slot = 0; c < shown[0]->configs.size(); ++c) {
      if (!shown[0]->configs[c].ranked()) continue;
      const char* color = colors[slot % kColors];
      const int col = int(slot % 3), row = int(slot++ / 3);
      std::snprintf(buf, sizeof buf,
                    "<rect x=\"%d\" y=\"%d\" width=\"12\" height=\"4\" fill=\"%s\"/>"
                    "<text x=\"%d\" y=\"%d\">%s</text>\n",
                    pad + col * 260, h + 20 + row * 18, color, pad + col * 260 + 18,
                    h + 26 + row * 18, XmlEscaped(shown[0]->configs[c].name).c_str());
      svg += buf;
    }
    std::snprintf(buf, sizeof buf,
                  "<text x=\"%d\" y=\"%d\" fill=\"#555\">points: top K = 1..10, leave-one-out, "
                  "relevant = same content label</text>\n",
                  pad, h + 80);
    svg += buf;
  }
  svg += "</svg>\n";
  return svg;
}

void PrintSet(const SetResult& s) {
  char length[32] = "";  // of the queries, when they are parts of their clips
  if (s.query_seconds > 0) std::snprintf(length, sizeof length, " of %g s", s.query_seconds);
  std::printf(
      "\n%s: %zu clips, %.2f MB of BVH in a %.2f MB database, %zu queries%s%s; query "
      "preparation %.3f ms mean\n",
      s.name.c_str(), s.clips, double(s.original_bytes) / 1e6, double(s.file_bytes) / 1e6,
      s.queries, length, s.evaluated ? "" : " (latency only)", s.prepare_ms);
  std::printf("%-26s", "method");
  if (s.evaluated) {
    for (int k : kReportedK) std::printf("  P@%-2d  R@%-2d", k, k);
    std::printf("   MAP  top5/nf");
  }
  std::printf("  p50 ms  p99 ms  cand  dtw'd  part  filt ms  bnd ms  dec ms  feat ms  dtw ms\n");
  for (const ConfigResult& r : s.configs) {
    std::printf("%-26s", r.name.c_str());
    if (s.evaluated && r.ranked()) {
      for (int k : kReportedK) std::printf(" %5.3f %5.3f", r.precision[k - 1], r.recall[k - 1]);
      std::printf(" %5.3f %7.3f", r.map, r.top5_overlap);
    } else if (s.evaluated) {
      std::printf("%*s", int(std::size(kReportedK)) * 12 + 14, "");  // the columns above, blank
    }
    std::printf(" %7.3f %7.3f %5.1f %6.1f %5.1f %8.3f %7.3f %7.3f %8.3f %7.3f\n",
                Percentile(r.latency_ms, 0.5), Percentile(r.latency_ms, 0.99), r.candidates,
                r.matched, r.partial, r.filter_ms, r.bounds_ms, r.decode_ms, r.features_ms,
                r.dtw_ms);
  }
}

nlohmann::json SetJson(const SetResult& s) {
  nlohmann::json methods = nlohmann::json::array();
  for (const ConfigResult& r : s.configs) {
    nlohmann::json m = {{"name", r.name},
                        {"top_k", r.top_k},
                        {"latency_ms",
                         {{"p50", Percentile(r.latency_ms, 0.5)},
                          {"p99", Percentile(r.latency_ms, 0.99)},
                          {"mean_filters", r.filter_ms},
                          {"mean_bounds", r.bounds_ms},
                          {"mean_decode", r.decode_ms},
                          {"mean_features", r.features_ms},
                          {"mean_dtw", r.dtw_ms}}},
                        {"mean_candidates", r.candidates},
                        {"mean_matched", r.matched},
                        {"mean_bounded", r.bounded},
                        {"mean_partial", r.partial}};
    if (s.evaluated && r.ranked()) {
      m["precision_at"] = r.precision;
      m["recall_at"] = r.recall;
      m["map"] = r.map;
      m["top5_overlap_with_nofilter"] = r.top5_overlap;
    }
    methods.push_back(m);
  }
  return {{"set", s.name},
          {"clips", s.clips},
          {"queries", s.queries},
          {"query_seconds", s.query_seconds},
          {"original_bytes", s.original_bytes},
          {"file_bytes", s.file_bytes},
          {"evaluated", s.evaluated},
          {"prepare_ms", s.prepare_ms},
          {"methods", methods}};
}

// Table 2 of the paper: response time per query against database size.
std::string LatencyTable(const std::vector<SetResult>& sets) {
  std::string md = "| database | clips | BVH MB | database MB |";
  for (const ConfigResult& r : sets.front().configs) md += " " + r.name + " p50 / p99 ms |";
  md += "\n|---|---:|---:|---:|";
  for (size_t i = 0; i < sets.front().configs.size(); ++i) md += "---:|";
  md += "\n";
  char buf[128];
  for (const SetResult& s : sets) {
    std::snprintf(buf, sizeof buf, "| %s | %zu | %.2f | %.2f |", s.name.c_str(), s.clips,
                  double(s.original_bytes) / 1e6, double(s.file_bytes) / 1e6);
    md += buf;
    for (const ConfigResult& r : s.configs) {
      std::snprintf(buf, sizeof buf, " %.3f / %.3f |", Percentile(r.latency_ms, 0.5),
                    Percentile(r.latency_ms, 0.99));
      md += buf;
    }
    md += "\n";
  }
  return md;
}

}  // namespace mocapdb::baker::bench_query
