// codec_bench: mocapdb's codec side by side with general-purpose and float compressors, on the
// same BVH files in one run. Prints a table per data set and writes JSON (--json).
//
// Every method is checked, not assumed: text compressors must return the original bytes; float
// compressors the original float32 bits; mocapdb must return both the bits and, through its BVH
// format records, the original file byte for byte. Sizes count everything needed for that:
// mocapdb and the float peers are charged the format records and one header template per
// skeleton (what a database stores; mocapdb's records leave out the exceptions its blobs carry,
// the digits of text written from doubles, and a record that keeps text is packed as the baker
// packs it); text compressors compress each file on its own.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>
#include <random>
#include <set>

#include <CLI/CLI.hpp>

#include "mocapdb/baker/bvh_record.h"
#include "mocapdb/baker/json_text.h"
#include "mocapdb/importers/bvh.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/import.h"
#include "mocapdb/runtime/clip_codec.h"
#include "mocapdb/runtime/motion_index.h"
#include "peers.h"

namespace mocapdb::bench {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct File {
  std::string path, text;
  runtime::Clip clip;
  importers::BvhFormat format;
  importers::SerializedBvhFormat record;
};

struct Dataset {
  std::string name;
  std::vector<File> files;
  size_t bvh_bytes = 0, values = 0, varying_values = 0;
  size_t format_bytes = 0;    // records + unique header templates
  size_t template_bytes = 0;  // the templates alone
};

struct Result {
  std::string method;
  size_t bytes = 0;
  double encode_s = 0, decode_s = 0;
  double feature_decode_s = 0;  // mocapdb: only the channels the features read (lead_only)
  bool exact = true;
};

// How --double-printed and --reprint re-print each file's motion; the hierarchy stays as it is.
struct Reprint {
  // As Blender's BVH exporter writes it (an example of text written from doubles): rotations kept
  // as float32 radians and printed as degrees computed in double, positions as float32.
  bool from_doubles = false;
  std::string spec;  // printf conversion for one value ("%.6f"); empty: the files as they are
};

// "%", '+' or ' ', a width of up to two digits, a precision of one or two, one of f e E g G:
// the specs --reprint takes (they go to snprintf with a double).
bool IsDoubleConversion(const std::string& spec) {
  size_t i = 0;
  const auto digits = [&](size_t most) {
    size_t n = 0;
    while (i < spec.size() && n < most && spec[i] >= '0' && spec[i] <= '9') ++i, ++n;
    return n;
  };
  if (spec.empty() || spec[i++] != '%') return false;
  if (i < spec.size() && (spec[i] == '+' || spec[i] == ' ')) ++i;
  digits(2);
  if (i < spec.size() && spec[i] == '.') {
    ++i;
    if (digits(2) == 0) return false;
  }
  return i + 1 == spec.size() && std::string_view("feEgG").find(spec[i]) != std::string_view::npos;
}

runtime::Status Reprinted(std::string* text, const std::string& path, const Reprint& how) {
  runtime::Clip clip;
  importers::BvhFormat format;
  if (runtime::Status s = importers::ReadBvh(*text, path, &clip, &format); !s.ok()) return s;
  constexpr double kPi = 3.14159265358979323846;
  std::string out = format.header;
  const int C = clip.channel_count();
  for (int f = 0; f < clip.frame_count; ++f) {
    for (int c = 0; c < C; ++c) {
      double v = clip.values[size_t(f) * C + c];
      if (how.from_doubles && runtime::IsEulerRotation(clip.skeleton.channels[c])) {
        v = double(static_cast<float>(v * (kPi / 180.0))) * (180.0 / kPi);
      }
      char token[96];
      // The spec was checked to be one conversion of a double (main).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
      std::snprintf(token, sizeof(token), how.spec.c_str(), v);
#pragma GCC diagnostic pop
      if (c > 0) out += ' ';
      out += token;
    }
    out += '\n';
  }
  *text = std::move(out);
  return runtime::Status::Ok();
}

runtime::Status Load(const std::string& folder, const Reprint& reprint, Dataset* d) {
  std::vector<std::string> paths;
  if (runtime::Status s = importers::FindMotionFiles(folder, &paths); !s.ok()) return s;
  std::set<std::string> templates;
  for (const std::string& p : paths) {
    if (p.size() < 4 || p.substr(p.size() - 4) != ".bvh") continue;
    File f;
    f.path = p;
    if (runtime::Status s = importers::ReadFile(p, importers::BvhLimits::kMaxFileBytes, &f.text);
        !s.ok()) {
      return s;
    }
    if (!reprint.spec.empty()) {
      if (runtime::Status s = Reprinted(&f.text, p, reprint); !s.ok()) return s;
    }
    if (runtime::Status s = importers::ReadBvh(f.text, p, &f.clip, &f.format); !s.ok()) return s;
    f.record = importers::SerializeBvhFormat(f.format);
    templates.insert(f.record.header_template);
    d->bvh_bytes += f.text.size();
    d->values += f.clip.values.size();
    d->format_bytes += f.record.record.size();
    const int C = f.clip.channel_count();
    for (int c = 0; c < C; ++c) {
      bool varying = false;
      for (int t = 1; t < f.clip.frame_count && !varying; ++t) {
        varying = std::memcmp(&f.clip.values[size_t(t) * C + c], &f.clip.values[c], 4) != 0;
      }
      if (varying) d->varying_values += static_cast<size_t>(f.clip.frame_count);
    }
    d->files.push_back(std::move(f));
  }
  for (const std::string& t : templates) d->template_bytes += t.size();
  d->format_bytes += d->template_bytes;
  if (d->files.empty()) return runtime::Status::Error(folder + ": no BVH files");
  return runtime::Status::Ok();
}

// Each timed pass runs this many times and keeps the fastest (the first pass of a process pays
// page faults and cold caches that a steady state does not).
int g_repeats = 2;

template <typename Fn>
double BestTime(Fn&& fn) {
  double best = 1e300;
  for (int i = 0; i < g_repeats; ++i) {
    const auto t0 = Clock::now();
    fn();
    best = std::min(best, Seconds(t0));
  }
  return best;
}

// mocapdb: parse + format record + encode as the baker does (the input is BVH text; the
// channels the features read first, unless split is false); decode the way an engine does (hash
// check, then the allocation-free job into a reused buffer); re-export and compare.
Result RunMocapdb(const Dataset& d, const std::string& name, const runtime::CodecOptions& options,
                  std::vector<std::vector<uint8_t>>* blobs_out = nullptr,
                  runtime::CodecStats* stats = nullptr, bool split = true) {
  Result r{name};
  std::vector<std::vector<uint8_t>> blobs(d.files.size());
  std::vector<runtime::CodecStats> clip_stats(d.files.size());
  std::vector<importers::SerializedBvhFormat> records(d.files.size());
  std::vector<std::vector<uint8_t>> stored(d.files.size());  // as a database stores the records
  r.encode_s = BestTime([&] {
    for (size_t i = 0; i < d.files.size(); ++i) {
      runtime::Clip clip;
      importers::BvhFormat format;
      runtime::FeatureJoints joints;
      std::vector<uint8_t> lead;  // no split for a skeleton without the five end effectors
      if (!importers::ReadBvh(d.files[i].text, d.files[i].path, &clip, &format).ok()) {
        r.exact = false;
        continue;
      }
      if (split && runtime::FindFeatureJoints(clip.skeleton, {}, &joints).ok()) {
        lead = runtime::FeatureChannels(clip.skeleton, joints);
      }
      // The digits of text written from doubles travel in the blob, as the baker has it.
      const std::vector<runtime::ValueDecimal> decimals =
          importers::BvhExceptionDecimals(format, clip);
      std::vector<uint64_t> carried;
      if (!runtime::EncodeClip(clip, options, &blobs[i], &clip_stats[i], lead, decimals, &carried)
               .ok()) {
        r.exact = false;
      }
      importers::DropCarriedExceptions(carried, &format);
      records[i] = importers::SerializeBvhFormat(format);
      if (!baker::PackBvhRecord(format, clip.values, static_cast<uint32_t>(clip.channel_count()),
                                &stored[i])
               .ok()) {
        r.exact = false;
      }
    }
  });
  if (stats != nullptr) {
    *stats = {};
    for (const runtime::CodecStats& s : clip_stats) stats->Add(s);
  }
  std::vector<std::vector<float>> decoded(d.files.size());
  for (size_t i = 0; i < d.files.size(); ++i) decoded[i].resize(d.files[i].clip.values.size());
  std::vector<uint8_t> scratch;
  const auto decode_all = [&](bool lead_only) {
    for (size_t i = 0; i < d.files.size(); ++i) {
      runtime::CodecInfo info;
      if (!runtime::ReadCodecInfo(blobs[i], &info).ok() ||
          decoded[i].size() != size_t{info.frame_count} * info.channel_count) {
        r.exact = false;
        continue;
      }
      if (scratch.size() < info.scratch_bytes) scratch.resize(info.scratch_bytes);
      const runtime::DecodeFramesJob job{blobs[i],   0,       info.frame_count,
                                         decoded[i], scratch, lead_only};
      if (!job.Run().ok()) r.exact = false;
    }
  };
  // The lead-only pass first: the whole decode after it overwrites every value, and those are
  // the ones checked below.
  r.feature_decode_s = BestTime([&] { decode_all(true); });
  r.decode_s = BestTime([&] { decode_all(false); });
  // Its own records (without what the blobs carry) and the header templates.
  r.bytes = d.template_bytes;
  for (size_t i = 0; i < d.files.size(); ++i) {
    const File& f = d.files[i];
    r.bytes += blobs[i].size() + stored[i].size();
    runtime::Clip clip = f.clip;
    clip.values = decoded[i];
    importers::BvhFormat format;
    std::vector<float> values;
    std::vector<runtime::ValueDecimal> decimals;
    const std::string& header_template = records[i].header_template;
    std::string text;
    r.exact = r.exact && runtime::SameBits(decoded[i], f.clip.values) &&
              (baker::IsPackedBvhRecord(stored[i])
                   ? baker::UnpackBvhRecord(stored[i], header_template, decoded[i],
                                            static_cast<uint32_t>(clip.channel_count()), &format)
                   : importers::DeserializeBvhFormat(header_template, stored[i], &format))
                  .ok() &&
              runtime::DecodeClipDecimals(blobs[i], &values, &decimals).ok() &&
              importers::RestoreCarriedExceptions(decimals, &format).ok() &&
              importers::WriteBvh(clip, format, &text).ok() && text == f.text;
  }
  if (blobs_out != nullptr) *blobs_out = std::move(blobs);
  return r;
}

Result RunText(const Dataset& d, TextCodec codec, const std::string& name) {
  Result r{name};
  std::vector<std::vector<uint8_t>> packed(d.files.size());
  const auto t0 = Clock::now();
  for (size_t i = 0; i < d.files.size(); ++i) packed[i] = CompressText(codec, d.files[i].text);
  r.encode_s = Seconds(t0);
  const auto t1 = Clock::now();
  for (size_t i = 0; i < d.files.size(); ++i) {
    const std::string text = DecompressText(codec, packed[i], d.files[i].text.size());
    runtime::Clip clip;  // the floats, as a user gets them from a compressed BVH
    r.exact =
        r.exact && importers::ReadBvh(text, d.files[i].path, &clip).ok() && text == d.files[i].text;
  }
  r.decode_s = Seconds(t1);
  for (const auto& p : packed) r.bytes += p.size();
  return r;
}

// rows x cols -> cols x rows.
void Transpose(std::span<const float> in, uint32_t rows, uint32_t cols, std::span<float> out) {
  for (uint32_t r = 0; r < rows; ++r) {
    for (uint32_t c = 0; c < cols; ++c) out[size_t{c} * rows + r] = in[size_t{r} * cols + c];
  }
}

// Float peers get the channel-major series they do best on; the transposition is timed with
// them, since it is part of getting frame-major floats in and out.
Result RunFloats(const Dataset& d, FloatCodec codec, const std::string& name) {
  Result r{name};
  const size_t n = d.files.size();
  std::vector<std::vector<uint8_t>> packed(n);
  std::vector<std::vector<float>> decoded(n);
  std::vector<float> cm;
  r.encode_s = BestTime([&] {
    for (size_t i = 0; i < n; ++i) {
      const runtime::Clip& clip = d.files[i].clip;
      const uint32_t F = static_cast<uint32_t>(clip.frame_count);
      const uint32_t C = static_cast<uint32_t>(clip.channel_count());
      cm.resize(clip.values.size());
      Transpose(clip.values, F, C, cm);
      packed[i] = CompressFloats(codec, cm, F, C);
    }
  });
  r.decode_s = BestTime([&] {
    for (size_t i = 0; i < n; ++i) {
      const runtime::Clip& clip = d.files[i].clip;
      const uint32_t F = static_cast<uint32_t>(clip.frame_count);
      const uint32_t C = static_cast<uint32_t>(clip.channel_count());
      cm.resize(clip.values.size());
      decoded[i].resize(clip.values.size());
      r.exact = DecompressFloats(codec, packed[i], F, C, cm) && r.exact;
      Transpose(cm, C, F, decoded[i]);
    }
  });
  for (size_t i = 0; i < n; ++i) {
    const std::vector<float>& original = d.files[i].clip.values;
    r.exact = r.exact && runtime::SameBits(decoded[i], original);
    r.bytes += packed[i].size();
  }
  r.bytes += d.format_bytes;
  return r;
}

nlohmann::json Report(const Dataset& d, const std::vector<Result>& results, const char* title) {
  std::printf("\n%s: %s (%zu files, %zu bytes of BVH, %zu values, %zu varying)\n", title,
              d.name.c_str(), d.files.size(), d.bvh_bytes, d.values, d.varying_values);
  std::printf("%-34s %12s %7s %9s %11s %12s %10s\n", "method", "bytes", "% BVH", "bits/var",
              "enc MB/s", "dec Mval/s", "bit-exact");
  nlohmann::json rows = nlohmann::json::array();
  for (const Result& r : results) {
    const double pct = 100.0 * double(r.bytes) / double(d.bvh_bytes);
    const double bits = 8.0 * double(r.bytes) / double(d.varying_values);
    const double enc = r.encode_s > 0 ? double(d.bvh_bytes) / r.encode_s / 1e6 : 0;
    const double dec = r.decode_s > 0 ? double(d.values) / r.decode_s / 1e6 : 0;
    std::printf("%-34s %12zu %6.2f%% %9.2f %11.1f %12.1f %10s\n", r.method.c_str(), r.bytes, pct,
                bits, enc, dec, r.exact ? "yes" : "NO");
    rows.push_back({{"method", r.method},
                    {"bytes", r.bytes},
                    {"percent_of_bvh", pct},
                    {"bits_per_varying_value", bits},
                    {"encode_mb_per_s", enc},
                    {"decode_mvalues_per_s", dec},
                    {"bit_exact", r.exact}});
  }
  return rows;
}

struct Percentiles {
  double mean = 0, p50 = 0, p99 = 0, max = 0;
};
Percentiles Summarize(std::vector<double> us) {
  Percentiles r;
  if (us.empty()) return r;
  std::sort(us.begin(), us.end());
  for (double u : us) r.mean += u;
  r.mean /= double(us.size());
  r.p50 = us[us.size() / 2], r.p99 = us[us.size() * 99 / 100], r.max = us.back();
  return r;
}

// Decode time of a 1-second window at random places, through the allocation-free job, two ways
// taking turns: one scratch for all clips (each window parses its clip's channel table again),
// and one scratch per clip (the table is parsed by the clip's first window only, as when a
// player streams or seeks in the clip it plays). Each way has its own random windows, so
// neither finds the other's data in the caches. The same windows are timed in g_repeats passes
// and the pass with the lowest mean is reported, as for the throughputs: on this machine one
// pass's mean varies by 50% from run to run.
nlohmann::json WindowLatency(const Dataset& d, const std::vector<std::vector<uint8_t>>& blobs) {
  std::vector<double> best_shared, best_kept;
  const auto mean = [](const std::vector<double>& v) {
    double m = 0;
    for (double u : v) m += u;
    return v.empty() ? 0.0 : m / double(v.size());
  };
  for (int pass = 0; pass < g_repeats; ++pass) {
    std::mt19937 rng_shared(1), rng_kept(2);
    std::vector<double> us_shared, us_kept;
    std::vector<float> out;
    std::vector<uint8_t> shared;
    std::vector<std::vector<uint8_t>> kept(blobs.size());
    for (int rep = 0; rep < 8000; ++rep) {
      const bool per_clip = rep % 2 == 1;
      std::mt19937& rng = per_clip ? rng_kept : rng_shared;
      const size_t i = rng() % blobs.size();
      runtime::CodecInfo info;
      if (!runtime::ReadCodecInfo(blobs[i], &info).ok()) continue;
      const uint32_t window = static_cast<uint32_t>(std::lround(1.0 / d.files[i].clip.frame_time));
      if (info.frame_count < window) continue;
      const uint32_t first = static_cast<uint32_t>(rng() % (info.frame_count - window + 1));
      out.resize(size_t{window} * info.channel_count);
      std::vector<uint8_t>& scratch = per_clip ? kept[i] : shared;
      scratch.resize(std::max(scratch.size(), info.scratch_bytes));
      const auto t0 = Clock::now();
      const runtime::DecodeFramesJob job{blobs[i], first, window, out, scratch};
      if (!job.Run().ok()) continue;
      (per_clip ? us_kept : us_shared).push_back(Seconds(t0) * 1e6);
    }
    if (pass == 0 || mean(us_shared) < mean(best_shared)) best_shared = us_shared;
    if (pass == 0 || mean(us_kept) < mean(best_kept)) best_kept = us_kept;
  }
  nlohmann::json j;
  for (const bool per_clip : {false, true}) {
    const std::vector<double>& us = per_clip ? best_kept : best_shared;
    const char* way = per_clip ? "scratch kept per clip" : "one scratch for all clips";
    if (us.empty()) {  // no clip lasts a second: nothing to time, and no made-up zeros
      std::printf("1-second window decode, %s: no clip lasts a second, nothing timed\n", way);
      (per_clip ? j["scratch_per_clip"] : j) = {{"windows", 0}, {"passes", g_repeats}};
      continue;
    }
    const Percentiles r = Summarize(us);
    std::printf(
        "1-second window decode, %s (%zu random windows, best of %d passes): mean %.1f us, "
        "median %.1f us, p99 %.1f us, max %.1f us\n",
        way, us.size(), g_repeats, r.mean, r.p50, r.p99, r.max);
    const nlohmann::json row = {{"windows", us.size()}, {"passes", g_repeats}, {"mean_us", r.mean},
                                {"p50_us", r.p50},      {"p99_us", r.p99},     {"max_us", r.max}};
    if (per_clip) {
      j["scratch_per_clip"] = row;
    } else {
      j = row;  // the plain figures, as earlier runs wrote them
    }
  }
  return j;
}

}  // namespace
}  // namespace mocapdb::bench

int main(int argc, char** argv) {
  using namespace mocapdb;
  using namespace mocapdb::bench;
  CLI::App app{"codec_bench: mocapdb's codec against xz, zstd, bzip2, fpzip, zfp and blosc"};
  std::vector<std::string> folders;
  std::string json_path;
  bool ablation = true;
  app.add_option("folders", folders, "Folders of BVH files")->required();
  app.add_option("--json", json_path, "Write the results as JSON here");
  app.add_flag("!--no-ablation", ablation, "Skip the table of the codec's ideas one by one");
  Reprint reprint;
  app.add_flag("--double-printed", reprint.from_doubles,
               "Re-print every file first as Blender's exporter writes BVH (\"%.6f\" of doubles: "
               "more digits than float32 keeps), in memory");
  app.add_option("--reprint", reprint.spec,
                 "Re-print every file's values first with this printf conversion (\"%10.4f\", "
                 "\"%+.4E\", \"%.18e\"; of the doubles with --double-printed), in memory")
      ->check([](const std::string& spec) {
        return IsDoubleConversion(spec) ? std::string() : "one printf conversion of a double";
      });
  app.add_option("--repeats", g_repeats, "Timed passes per method; the fastest is reported")
      ->check(CLI::Range(1, 100));
  CLI11_PARSE(app, argc, argv);

  nlohmann::json all = nlohmann::json::object();
  for (const std::string& folder : folders) {
    Dataset d;
    if (reprint.from_doubles && reprint.spec.empty()) reprint.spec = "%.6f";
    d.name = reprint.spec.empty()
                 ? folder
                 : folder + " re-printed" + (reprint.from_doubles ? " from doubles" : "") +
                       " with " + reprint.spec;
    if (runtime::Status s = Load(folder, reprint, &d); !s.ok()) {
      std::fprintf(stderr, "error: %s\n", s.message().c_str());
      return 1;
    }
    std::vector<std::vector<uint8_t>> blobs;
    runtime::CodecStats stats;
    runtime::CodecOptions paper;
    paper.mode = runtime::CodecMode::kPaper;
    std::vector<Result> results = {
        RunMocapdb(d, "mocapdb (best)", {}, &blobs, &stats),
        RunMocapdb(d, "mocapdb (paper APP mode)", paper),
        RunText(d, TextCodec::kXz9, "xz -9 (text)"),
        RunText(d, TextCodec::kZstd19, "zstd -19 (text)"),
        RunText(d, TextCodec::kBzip2_9, "bzip2 -9 (text)"),
        RunFloats(d, FloatCodec::kFpzip1D, "fpzip lossless, 1D per channel"),
        RunFloats(d, FloatCodec::kZfpReversible1D, "zfp reversible, 1D per channel"),
        RunFloats(d, FloatCodec::kBloscZstd, "blosc shuffle + zstd 9"),
        RunFloats(d, FloatCodec::kBloscLz4, "blosc shuffle + lz4 9"),
    };
    nlohmann::json j = {{"bvh_bytes", d.bvh_bytes},
                        {"files", d.files.size()},
                        {"values", d.values},
                        {"varying_values", d.varying_values},
                        {"format_record_bytes", d.format_bytes},
                        {"methods", Report(d, results, "Compression")}};
    j["best_mode_stats"] = {{"mantissa_bits", stats.mantissa_bits},
                            {"entropy_coded_bytes", stats.entropy_coded_bytes},
                            {"restart_bits", stats.restart_bits},
                            {"choice_bits", stats.choice_bits},
                            {"table_bytes", stats.header_bytes},
                            {"constant_channels", stats.constant_channels},
                            {"general_channels", stats.general_channels},
                            {"fixed_channels", stats.fixed_channels},
                            {"float_channels", stats.float_channels},
                            {"normalized_channels", stats.normalized_channels},
                            {"shared_length_channels", stats.shared_length_channels}};
    std::printf("(reference: the paper's Table 1 reports 10.24 MB for a 39 MB database, 26%%)\n");
    // Where the best mode's bytes go.
    const double varying = double(d.varying_values);
    std::printf(
        "best mode, bits per varying value: residual low bits %.2f, rANS-coded lengths and "
        "flags %.2f, restart frames (raw bits) %.2f, raw predictor ids %.2f, tables %.2f\n",
        double(stats.mantissa_bits) / varying, 8.0 * double(stats.entropy_coded_bytes) / varying,
        double(stats.restart_bits) / varying, double(stats.choice_bits) / varying,
        8.0 * double(stats.header_bytes) / varying);
    std::printf(
        "best mode, channels: %u constant, %u general decimal, %u fixed decimal, %u float bits, "
        "%u normalized; %u of the varying ones code lengths with their clip's shared model\n",
        stats.constant_channels, stats.general_channels, stats.fixed_channels, stats.float_channels,
        stats.normalized_channels, stats.shared_length_channels);
    const Result& best = results[0];
    std::printf(
        "best mode, decoding only the channels the features read (what a search does): %.3f s "
        "for all clips against %.3f s whole (%.0f%%)\n",
        best.feature_decode_s, best.decode_s, 100.0 * best.feature_decode_s / best.decode_s);
    j["feature_channel_decode"] = {{"seconds", best.feature_decode_s},
                                   {"whole_seconds", best.decode_s},
                                   {"share", best.feature_decode_s / best.decode_s}};
    j["window_1s"] = WindowLatency(d, blobs);
    if (ablation) {
      auto with = [](auto change) {
        runtime::CodecOptions o;
        change(o);
        return o;
      };
      std::vector<Result> steps = {
          RunMocapdb(d, "paper APP only (alpha per cluster)", paper),
          RunMocapdb(d, "time predictors only",
                     with([](auto& o) { o.parent_predictors = o.sibling_predictors = false; })),
          RunMocapdb(d, "time + parent (APP) predictors",
                     with([](auto& o) { o.sibling_predictors = false; })),
          RunMocapdb(d, "time + parent + sibling (best)", {}),
          RunMocapdb(d, "best, float32 bits (no decimal)",
                     with([](auto& o) { o.decimal_values = false; })),
          RunMocapdb(d, "best, restart every cluster",
                     with([](auto& o) { o.restart_clusters = 1; })),
          RunMocapdb(d, "best, restart every 4 clusters",
                     with([](auto& o) { o.restart_clusters = 4; })),
          RunMocapdb(d, "best, feature channels not first", {}, nullptr, nullptr, false),
      };
      j["ablation"] = Report(d, steps, "Ablation");
    }
    all[folder] = j;
  }
  if (!json_path.empty()) {
    if (runtime::Status s = importers::WriteFileAtomic(json_path, baker::JsonText(all) + "\n");
        !s.ok()) {
      std::fprintf(stderr, "error: %s\n", s.message().c_str());
      return 1;
    }
  }
  return 0;
}
