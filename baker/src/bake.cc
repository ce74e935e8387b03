#include "mocapdb/baker/bake.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "mocapdb/baker/bvh_record.h"
#include "mocapdb/baker/clustering.h"
#include "mocapdb/baker/json_text.h"
#include "mocapdb/baker/source_record.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/importers/labels.h"
#include "mocapdb/runtime/database_format.h"
#include "mocapdb/runtime/feature_bounds.h"
#include "mocapdb/runtime/search.h"

namespace mocapdb::baker {

using runtime::Status;
namespace fmt = runtime::dbformat;

namespace {

using Clock = std::chrono::steady_clock;

// A bake replaces its output only where that loses nothing: no file yet, an empty one or an earlier
// database. `mocapdb bake walk.bvh more/`, the output left out, used to replace walk.bvh.
Status CheckOutput(const std::string& out_path) {
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(out_path, ec);  // links followed
  if (!std::filesystem::exists(st)) return Status::Ok();
  if (!std::filesystem::is_regular_file(st)) {
    return Status::Error(out_path + ": the output is not a regular file");
  }
  if (std::filesystem::file_size(out_path, ec) == 0 && !ec) return Status::Ok();
  uint8_t head[4] = {};
  std::ifstream in(out_path, std::ios::binary);
  in.read(reinterpret_cast<char*>(head), sizeof head);
  uint32_t magic = 0;
  for (int i = 3; i >= 0; --i) magic = (magic << 8) | head[i];  // the format is little-endian
  if (!in || magic != fmt::kMagic) {
    return Status::Error(out_path +
                         ": the output exists and is not a mocapdb database; not replaced (remove "
                         "it, or give another output path)");
  }
  return Status::Ok();
}

double Seconds(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct BakedClip {
  runtime::DatabaseClip info;
  runtime::Skeleton skeleton;
  runtime::FeatureJoints joints;
  runtime::UpEvidence up_evidence;
  runtime::MotionIndex index;
  ClusterInput cluster;
  std::vector<uint8_t> blob;
  std::vector<float> features;  // every frame's, for the feature bounds
  // A BVH clip's format record (with its header template), or for the first clip of a glTF
  // file the record of its source files (header_template empty).
  bool has_record = false;
  importers::SerializedBvhFormat record;
  bool indexed() const { return joints.indexed(); }
};

struct FileResult {
  Status status;
  std::vector<BakedClip> clips;
  std::string unindexed;  // why the file's clips have no index, or empty
  double index_seconds = 0, compress_seconds = 0;
};

// The up axes decided for skeletons whose clips were first baked with another one.
using UpDecisions = std::vector<std::pair<runtime::Skeleton, runtime::UpAxis>>;

// The up axis a clip is baked with: the option's; else the one decided for its skeleton; else +Y,
// the first pass's guess (the convention of BVH and glTF), which the evidence usually confirms.
runtime::UpAxis BakeUpAxis(const BakeOptions& options, const UpDecisions& decided,
                           const runtime::Skeleton& skeleton) {
  if (options.up_axis) return *options.up_axis;
  for (const auto& [sk, up] : decided) {
    if (sk == skeleton) return up;
  }
  return runtime::UpAxis::kPosY;
}

// The record of a glTF file's source (the bytes its import read: the file, then its external
// buffers), for a byte-exact extract; none (empty) where a buffer's uri leaves the file's
// folder: extract then writes the clips as a new glTF file.
Status GltfSourceRecord(const std::string& path, importers::GltfSourceFiles source,
                        const std::vector<importers::ImportedClip>& imported,
                        std::vector<uint8_t>* record) {
  record->clear();
  std::vector<SourceFile> files(1);
  files[0].name = std::filesystem::path(path).filename().string();
  files[0].bytes = std::move(source.file);
  for (importers::GltfBufferFile& b : source.buffers) {
    if (!IsSafeRelativeName(b.uri)) return Status::Ok();
    files.push_back({std::move(b.uri), std::move(b.bytes)});
  }
  if (!IsSafeRelativeName(files[0].name)) return Status::Ok();
  std::vector<const runtime::Clip*> motion;  // the database's clips of the file, in its order
  for (const importers::ImportedClip& ic : imported) motion.push_back(&ic.clip);
  return MakeSourceRecord(files, motion, record).Prefixed(path);
}

// Everything that depends on one file only; runs on the worker threads.
FileResult BakeFile(const std::string& path, const std::vector<runtime::Label>* labels,
                    const BakeOptions& options, const UpDecisions& decided) {
  FileResult out;
  std::vector<importers::ImportedClip> imported;
  importers::GltfSourceFiles source;
  if (Status s = importers::ImportFile(path, options.import, &imported, &source); !s.ok()) {
    out.status = s;
    return out;
  }
  const std::string stem = std::filesystem::path(path).stem().string();
  std::error_code ec;
  uint64_t file_bytes = std::filesystem::file_size(path, ec);
  for (const importers::GltfBufferFile& b : source.buffers) file_bytes += b.bytes.size();  // .bin
  for (size_t k = 0; k < imported.size(); ++k) {
    importers::ImportedClip& ic = imported[k];
    runtime::Clip& clip = ic.clip;
    BakedClip b;
    b.info.name = imported.size() > 1 ? stem + ":" + clip.name : stem;
    b.info.source_path = path;
    if (labels != nullptr) {
      for (const runtime::Label& l : *labels) clip.SetLabel(l.key, l.value);
    }
    b.info.labels = clip.labels;
    b.info.frame_count = static_cast<uint32_t>(clip.frame_count);
    b.info.frame_time = clip.frame_time;
    b.info.source_format = ic.format == importers::SourceFormat::kBvh ? 0 : 1;
    b.info.original_bytes = k == 0 ? file_bytes : 0;  // a file's bytes count once

    auto t0 = Clock::now();
    runtime::FeatureJoints joints;
    // A skeleton without hands, feet and head is stored unindexed rather than refused: a
    // library holds props and cameras too, and they stream and extract as any clip.
    if (Status s = runtime::FindFeatureJoints(clip.skeleton, options.end_effectors, &joints);
        !s.ok()) {
      joints = runtime::FeatureJoints::None();
      out.unindexed = s.Prefixed(path).message();
    }
    joints.up = BakeUpAxis(options, decided, clip.skeleton);
    b.joints = joints;
    if (joints.indexed()) {
      if (Status s = options.up_axis ? Status::Ok()  // given: nothing to decide
                                     : runtime::MeasureUpEvidence(clip.skeleton, joints,
                                                                  clip.values, &b.up_evidence);
          !s.ok()) {
        out.status = s.Prefixed(path);
        return out;
      }
      std::vector<float> features(size_t(clip.frame_count) * runtime::kFeatureDims);
      std::vector<runtime::FeatureLanes> scratch(clip.skeleton.joint_count());
      if (Status s =
              runtime::FeatureJob{&clip.skeleton, &joints, clip.values, features, scratch, {}}
                  .Run();
          !s.ok()) {
        out.status = s.Prefixed(path);
        return out;
      }
      // A clip the search could not compare (its windows through the frame would cost NaN, and
      // its index would spoil its group's) is refused, or left out with skip_failed.
      if (const int64_t f = runtime::FirstNonFiniteFrame(features); f >= 0) {
        out.status = Status::Error(path + ": clip '" + b.info.name +
                                   "': its features are not finite at frame " + std::to_string(f) +
                                   " (a NaN or an infinity in the motion of a joint they read, or "
                                   "positions too large): it cannot be searched");
        return out;
      }
      b.index = runtime::IndexFeatureCurve(features, options.parameters.simplify_ratio,
                                           options.parameters.acc_threshold, &b.cluster.covariance,
                                           &b.cluster.frames);
      if (options.feature_bounds) b.features = std::move(features);
    }
    out.index_seconds += Seconds(t0);

    t0 = Clock::now();
    // The channels the features read go first in each block: a search decodes only them. The
    // digits of BVH text beyond its floats go into the blob where the codec can take them.
    const bool bvh = ic.format == importers::SourceFormat::kBvh;
    const std::vector<runtime::ValueDecimal> decimals =
        bvh ? importers::BvhExceptionDecimals(ic.bvh, clip) : std::vector<runtime::ValueDecimal>{};
    std::vector<uint64_t> carried;
    if (Status s = runtime::EncodeClip(clip, options.parameters.codec, &b.blob, nullptr,
                                       runtime::FeatureChannels(clip.skeleton, joints), decimals,
                                       &carried);
        !s.ok()) {
      out.status = s.Prefixed(path);
      return out;
    }
    out.compress_seconds += Seconds(t0);
    if (bvh) {
      importers::DropCarriedExceptions(carried, &ic.bvh);
      b.has_record = true;
      b.record = importers::SerializeBvhFormat(ic.bvh);
      std::vector<uint8_t> stored;
      if (Status s = PackBvhRecord(ic.bvh, clip.values, static_cast<uint32_t>(clip.channel_count()),
                                   &stored);
          !s.ok()) {
        out.status = s.Prefixed(path);
        return out;
      }
      b.record.record = std::move(stored);
    } else if (k == 0 && options.gltf_sources) {
      if (Status s = GltfSourceRecord(path, std::move(source), imported, &b.record.record);
          !s.ok()) {
        out.status = s;
        return out;
      }
      b.has_record = !b.record.record.empty();
    }
    b.skeleton = std::move(clip.skeleton);
    out.clips.push_back(std::move(b));
  }
  return out;
}

}  // namespace

Status Bake(const std::vector<std::string>& inputs, const std::string& out_path,
            const BakeOptions& options, BakeStats* stats) {
  const auto t_start = Clock::now();
  *stats = BakeStats();
  // What an earlier bake to this path left when it was killed goes first, even if this one fails.
  importers::RemoveStaleTemporaries(out_path);
  if (Status s = CheckOutput(out_path); !s.ok()) return s;
  const runtime::DatabaseParameters& p = options.parameters;
  const auto fraction = [](double v) { return v >= 0.0 && v <= 1.0; };
  if (!fraction(p.acc_threshold) || !fraction(p.join_threshold) || !fraction(p.simplify_ratio)) {
    return Status::Error("bake: AccThr, ClstThr and the simplification ratio must be in [0, 1]");
  }
  if (options.bound_segment < 1 || options.bound_segment > runtime::kMaxBoundSegment) {
    return Status::Error("bake: the feature boxes' length must be 1 to " +
                         std::to_string(runtime::kMaxBoundSegment) + " samples, not " +
                         std::to_string(options.bound_segment));
  }
  if (!p.codec.sizes_valid()) {
    return Status::Error(
        "bake: the codec's cluster and restart sizes must be at least 1, their "
        "product (a restart block) under 65536 frames");
  }
  // Files, in input order (each folder sorted), and their labels.
  std::vector<std::string> files;
  std::vector<importers::LabelTable> tables(inputs.size());
  std::vector<size_t> table_of;
  for (size_t i = 0; i < inputs.size(); ++i) {
    std::vector<std::string> found;
    if (Status s = importers::FindMotionFiles(inputs[i], &found); !s.ok()) return s;
    if (const std::string csv = importers::LabelsCsvFor(inputs[i], options.labels_csv);
        !csv.empty()) {
      if (Status s = tables[i].Load(csv); !s.ok()) return s;
    }
    for (std::string& f : found) {
      files.push_back(std::move(f));
      table_of.push_back(i);
    }
  }
  if (files.empty()) return Status::Error("bake: no .bvh, .gltf or .glb files in the inputs");

  // Per-file work on the worker threads; results land in input order.
  std::vector<FileResult> results(files.size());
  const auto bake_files = [&](const std::vector<size_t>& which, const UpDecisions& decided) {
    std::atomic<size_t> next{0};
    std::mutex progress_mutex;
    size_t done = 0;
    const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
    const size_t threads =
        std::min<size_t>(options.threads > 0 ? size_t(options.threads) : hw, which.size());
    auto worker = [&] {
      for (size_t k = next++; k < which.size(); k = next++) {
        const size_t i = which[k];
        results[i] = BakeFile(files[i], tables[table_of[i]].Find(files[i]), options, decided);
        if (options.progress) {
          std::lock_guard<std::mutex> lock(progress_mutex);
          options.progress(++done, which.size());
        }
      }
    };
    std::vector<std::thread> pool;
    for (size_t t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();
  };
  std::vector<size_t> all(files.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  bake_files(all, {});
  // Each skeleton's up axis from the evidence of all its clips (summed in input order: the same
  // decision whatever the threads); the files of a skeleton whose axis is not the +Y that the
  // first pass assumed are baked again with it.
  if (!options.up_axis) {
    std::vector<runtime::Skeleton> seen;
    std::vector<runtime::UpEvidence> evidence;
    for (const FileResult& r : results) {
      for (const BakedClip& c : r.clips) {
        const size_t k = size_t(std::find(seen.begin(), seen.end(), c.skeleton) - seen.begin());
        if (k == seen.size()) seen.push_back(c.skeleton), evidence.emplace_back();
        evidence[k].Add(c.up_evidence);
      }
    }
    UpDecisions decided;
    for (size_t k = 0; k < seen.size(); ++k) {
      const runtime::UpAxis up =
          runtime::DecideUpAxis(evidence[k]).value_or(runtime::UpAxis::kPosY);
      if (up != runtime::UpAxis::kPosY) decided.emplace_back(seen[k], up);
    }
    std::vector<size_t> again;
    for (size_t i = 0; i < results.size(); ++i) {
      for (const BakedClip& c : results[i].clips) {
        if (c.joints.up != BakeUpAxis(options, decided, c.skeleton)) {
          again.push_back(i);
          break;
        }
      }
    }
    if (!again.empty()) bake_files(again, decided);
    stats->files_rebaked = again.size();
  }

  // Sequential, deterministic assembly.
  std::vector<BakedClip> clips;
  for (FileResult& r : results) {
    if (!r.status.ok()) {
      if (!options.skip_failed) return r.status;
      stats->skipped.push_back(r.status.message());
      continue;
    }
    if (!r.unindexed.empty()) stats->unindexed.push_back(r.unindexed);
    stats->index_seconds += r.index_seconds;
    stats->compress_seconds += r.compress_seconds;
    for (BakedClip& c : r.clips) clips.push_back(std::move(c));
  }
  // The searches' reference rate, from the clips they compare. A clip whose frames are too far
  // apart for it could never be searched (runtime::CheckSampling): refused naming its file, or
  // left out with skip_failed, not baked into a database on which every search that reaches it
  // fails. Leaving such clips out keeps the reference: none has the commonest frame time.
  std::vector<double> frame_times;
  for (const BakedClip& c : clips) {
    if (c.indexed()) frame_times.push_back(c.info.frame_time);
  }
  const double period = runtime::ReferenceFrameTime(frame_times);
  {
    std::vector<BakedClip> kept;
    for (BakedClip& c : clips) {
      const Status s = c.indexed()
                           ? runtime::CheckSampling(c.info.frame_count, c.info.frame_time, period)
                           : Status::Ok();
      if (s.ok()) {
        kept.push_back(std::move(c));
        continue;
      }
      const Status named = s.Prefixed(c.info.source_path + ": clip '" + c.info.name + "'");
      if (!options.skip_failed) return named;
      stats->skipped.push_back(named.message());
    }
    clips = std::move(kept);
  }
  if (clips.empty() && !stats->skipped.empty()) {
    return Status::Error("bake: every file failed (" + std::to_string(stats->skipped.size()) +
                         "), the first: " + stats->skipped.front());
  }
  // A skeleton without a named joint is stored unindexed (a prop beside the humanoids), but a
  // name that no skeleton of the bake has is a typo, not a prop: it would leave every clip
  // unsearchable.
  for (const std::string& name : options.end_effectors) {
    if (name.empty()) continue;
    const bool found = std::any_of(clips.begin(), clips.end(), [&](const BakedClip& c) {
      return c.skeleton.FindJoint(name) >= 0;
    });
    if (!found && !clips.empty()) {
      return Status::Error("bake: the end effector '" + name + "' names no joint of any skeleton");
    }
  }
  std::set<std::string> names;
  std::vector<runtime::Skeleton> skeletons;
  std::vector<runtime::FeatureJoints> skeleton_joints;
  std::vector<std::string> templates;
  std::map<std::string, uint32_t> template_ids;
  for (BakedClip& c : clips) {
    std::string name = c.info.name;
    for (int n = 2; names.count(name) != 0; ++n) name = c.info.name + "#" + std::to_string(n);
    c.info.name = name;
    names.insert(name);
    const auto sk = std::find(skeletons.begin(), skeletons.end(), c.skeleton);
    c.info.skeleton = static_cast<uint32_t>(sk - skeletons.begin());
    if (sk == skeletons.end()) {
      skeletons.push_back(c.skeleton);
      skeleton_joints.push_back(c.joints);  // a function of the skeleton and the options
    }
    if (c.has_record && c.info.source_format == 0) {
      const auto [it, added] =
          template_ids.emplace(c.record.header_template, uint32_t(templates.size()));
      if (added) templates.push_back(c.record.header_template);
      c.info.format_template = it->second;
    }
  }
  // The reader refuses longer strings: refuse them here, naming the file, not write a database
  // that cannot be opened.
  for (const BakedClip& c : clips) {
    const auto check = [&c](const std::string& text, const char* what) {
      if (text.size() <= fmt::kMaxStringBytes) return Status::Ok();
      return Status::Error(c.info.source_path + ": " + what + " is " + std::to_string(text.size()) +
                           " bytes, over the database's limit of " +
                           std::to_string(fmt::kMaxStringBytes));
    };
    Status s = check(c.info.name, "the clip name");
    for (const runtime::Label& l : c.info.labels) {
      if (s.ok()) s = check(l.key, "a label key");
      if (s.ok()) s = check(l.value, "a label value");
    }
    for (const std::string& j : c.skeleton.joint_names) {
      if (s.ok()) s = check(j, "a joint name");
    }
    if (s.ok() && c.has_record)
      s = check(c.record.header_template, "the BVH header");  // "" for glTF
    if (!s.ok()) return s;
  }
  const auto t_cluster = Clock::now();
  std::vector<ClusterInput> cluster_inputs;
  std::vector<uint32_t> indexed;  // the clips clustered, by their number among the clips
  for (uint32_t i = 0; i < clips.size(); ++i) {
    if (!clips[i].indexed()) continue;
    cluster_inputs.push_back(clips[i].cluster);
    indexed.push_back(i);
  }
  ClusterOptions cluster_options;
  cluster_options.join_threshold = options.parameters.join_threshold;
  cluster_options.acc_threshold = options.parameters.acc_threshold;
  Clustering clustering = ClusterClips(cluster_inputs, cluster_options);
  std::vector<uint32_t> group_of(clips.size(), runtime::kNoGroup);
  for (size_t k = 0; k < indexed.size(); ++k) group_of[indexed[k]] = clustering.group_of[k];
  for (ClusterGroup& g : clustering.groups) {
    for (uint32_t& m : g.members) m = indexed[m];
  }
  stats->cluster_seconds = Seconds(t_cluster);

  // Sections.
  // The clips' data is not copied into a section: each blob is written where it lies, and the
  // section's hash taken as they are laid out (a library's database is not held twice).
  fmt::ByteWriter params, skel, clip_table, low, high, tpl, records;
  fmt::Hash64Stream data_hash;
  uint64_t data_size = 0;
  fmt::WriteParameters(params, options.parameters);
  skel.Put<uint32_t>(static_cast<uint32_t>(skeletons.size()));
  for (size_t i = 0; i < skeletons.size(); ++i) {
    fmt::WriteSkeleton(skel, skeletons[i]);
    fmt::WriteFeatureJoints(skel, skeleton_joints[i]);
  }
  tpl.Put<uint32_t>(static_cast<uint32_t>(templates.size()));
  for (const std::string& t : templates) tpl.PutString(t);
  clip_table.Put<uint32_t>(static_cast<uint32_t>(clips.size()));
  for (size_t i = 0; i < clips.size(); ++i) {
    BakedClip& c = clips[i];
    c.info.group = group_of[i];
    c.info.data_offset = data_size;
    c.info.data_size = c.blob.size();
    c.info.data_hash = fmt::Hash64(c.blob);
    data_hash.Update(c.blob);
    data_size += c.blob.size();
    if (c.has_record) {
      c.info.record_offset = records.bytes().size();
      c.info.record_size = c.record.record.size();
      c.info.record_hash = fmt::Hash64(c.record.record);
      records.PutBytes(c.record.record);
      if (c.info.source_format != 0) stats->source_bytes += c.record.record.size();
    }
    fmt::WriteClip(clip_table, c.info);
    fmt::WriteIndex(low, c.index);
    stats->frames += c.info.frame_count;
    stats->original_bytes += c.info.original_bytes;
  }
  // Feature boxes of each clip's curve at the search's reference rate (the frames it compares).
  fmt::ByteWriter bounds;
  if (options.feature_bounds) {
    bounds.Put<uint32_t>(options.bound_segment);
    bounds.Put<double>(period);
    bounds.Put<uint32_t>(static_cast<uint32_t>(clips.size()));
    std::vector<float> curve;
    std::vector<uint8_t> boxes;
    for (BakedClip& c : clips) {
      // A clip too far from the reference rate gets no boxes: searches decode it. An unindexed
      // one gets none either: no search compares it.
      if (!c.indexed() ||
          !runtime::ResampleCurve(c.features, c.info.frame_time, period, &curve).ok())
        curve.clear();
      c.features = {};  // needed no more
      boxes.clear();
      runtime::EncodeFeatureBoxes(curve, options.bound_segment, &boxes);
      bounds.Put<uint32_t>(static_cast<uint32_t>(curve.size() / runtime::kFeatureDims));
      bounds.PutBytes(boxes);
    }
  }
  high.Put<uint32_t>(static_cast<uint32_t>(clustering.groups.size()));
  for (const ClusterGroup& g : clustering.groups) {
    fmt::WriteGroup(high, runtime::DatabaseGroup{g.center, g.members});
  }
  // Each section as the pieces it is written from.
  struct Section {
    uint32_t tag;
    std::vector<std::string_view> pieces;
    uint64_t size = 0, hash = 0;
    uint64_t offset = 0;  // in the file: laid out below
  };
  const auto view = [](std::span<const uint8_t> b) {
    return std::string_view(reinterpret_cast<const char*>(b.data()), b.size());
  };
  const auto from_writer = [&view](uint32_t tag, const fmt::ByteWriter& w) {
    return Section{tag, {view(w.bytes())}, w.bytes().size(), fmt::Hash64(w.bytes())};
  };
  Section data{fmt::kData, {}, data_size, data_hash.Digest()};
  for (const BakedClip& c : clips) data.pieces.push_back(view(c.blob));
  std::vector<Section> sections = {
      from_writer(fmt::kParameters, params),     from_writer(fmt::kSkeletons, skel),
      from_writer(fmt::kClips, clip_table),      from_writer(fmt::kHighIndex, high),
      from_writer(fmt::kLowIndex, low),          from_writer(fmt::kTemplates, tpl),
      from_writer(fmt::kFormatRecords, records), std::move(data)};
  if (options.feature_bounds) {
    sections.insert(sections.begin() + 5, from_writer(fmt::kFeatureBounds, bounds));
  }
  const uint32_t count = static_cast<uint32_t>(sections.size());
  fmt::ByteWriter table;
  uint64_t offset = fmt::kHeaderBytes + uint64_t{count} * fmt::kSectionEntryBytes;
  for (Section& sec : sections) {
    offset = (offset + 7) & ~uint64_t{7};
    sec.offset = offset;
    table.Put<uint32_t>(sec.tag);
    table.Put<uint32_t>(0);
    table.Put<uint64_t>(offset);
    table.Put<uint64_t>(sec.size);
    table.Put<uint64_t>(sec.hash);
    offset += sec.size;
  }
  fmt::ByteWriter header;
  header.Put<uint32_t>(fmt::kMagic);
  header.Put<uint16_t>(fmt::kVersion);
  header.Put<uint16_t>(0);  // feature flags: none defined
  header.Put<uint32_t>(count);
  header.Put<uint32_t>(0);
  header.Put<uint64_t>(offset);
  std::vector<uint8_t> covered = header.bytes();  // the header so far, then the section table
  covered.insert(covered.end(), table.bytes().begin(), table.bytes().end());
  header.Put<uint64_t>(fmt::Hash64(covered));
  header.PutBytes(table.bytes());
  static constexpr char kZeros[8] = {};
  std::vector<std::string_view> pieces = {view(header.bytes())};
  uint64_t at = header.bytes().size();
  for (const Section& sec : sections) {
    pieces.emplace_back(kZeros, sec.offset - at);  // the padding up to it
    pieces.insert(pieces.end(), sec.pieces.begin(), sec.pieces.end());
    at = sec.offset + sec.size;
  }
  if (Status s = importers::WriteFileAtomic(out_path, pieces); !s.ok()) return s;
  stats->files = files.size();
  stats->clips = clips.size();
  stats->groups = clustering.groups.size();
  stats->file_bytes = offset;
  stats->bound_bytes = bounds.bytes().size();
  stats->index_bytes = low.bytes().size() + high.bytes().size();
  stats->compressed_bytes = data_size;
  stats->format_bytes = tpl.bytes().size() + records.bytes().size() - stats->source_bytes;
  stats->total_seconds = Seconds(t_start);
  return Status::Ok();
}

Status ReadBvhFormat(const runtime::Database& db, uint32_t clip, importers::BvhFormat* format,
                     std::vector<float>* values) {
  std::string tpl;
  std::vector<uint8_t> record;
  if (Status s = db.ReadFormatRecord(clip, &tpl, &record); !s.ok()) return s;
  const runtime::DatabaseClip& c = db.clips()[clip];
  const std::string context = "clip '" + c.name + "'";
  std::vector<float> own;
  std::vector<float>* decoded = values != nullptr ? values : &own;
  bool have_values = false;
  if (IsPackedBvhRecord(record)) {  // packed against the clip's values: decode them first
    if (Status s = db.DecodeUncached(clip, decoded); !s.ok()) return s;
    have_values = true;
    const uint32_t channels = uint32_t(db.skeletons()[c.skeleton].channel_count());
    if (Status s = UnpackBvhRecord(record, tpl, *decoded, channels, format); !s.ok()) {
      return s.Prefixed(context);
    }
  } else if (Status s = importers::DeserializeBvhFormat(tpl, record, format); !s.ok()) {
    return s.Prefixed(context);
  }
  if (!format->exceptions_in_clip) {
    return values == nullptr || have_values ? Status::Ok() : db.DecodeUncached(clip, values);
  }
  std::vector<runtime::ValueDecimal> decimals;
  if (Status s = db.DecodeUncached(clip, decoded, false, &decimals); !s.ok()) return s;
  if (Status s = importers::RestoreCarriedExceptions(decimals, format); !s.ok()) {
    return s.Prefixed(context);
  }
  return Status::Ok();
}

std::string BakeStatsJson(const std::string& database, const BakeStats& stats) {
  const nlohmann::json j = {
      {"database", database},
      {"files", stats.files},
      {"files_skipped", stats.skipped.size()},
      {"skipped", stats.skipped},  // "file: why"
      {"files_rebaked", stats.files_rebaked},
      {"files_unindexed", stats.unindexed.size()},
      {"unindexed", stats.unindexed},  // "file: why"
      {"clips", stats.clips},
      {"groups", stats.groups},
      {"frames", stats.frames},
      {"original_bytes", stats.original_bytes},
      {"file_bytes", stats.file_bytes},
      {"ratio",
       stats.original_bytes ? double(stats.file_bytes) / double(stats.original_bytes) : 0.0},
      {"section_bytes",
       {{"compressed", stats.compressed_bytes},
        {"format_records", stats.format_bytes},
        {"gltf_sources", stats.source_bytes},
        {"index", stats.index_bytes},
        {"feature_bounds", stats.bound_bytes}}},
      // index and compress summed over the worker threads; total is wall time
      {"seconds",
       {{"index", stats.index_seconds},
        {"cluster", stats.cluster_seconds},
        {"compress", stats.compress_seconds},
        {"total", stats.total_seconds}}}};
  return JsonText(j);
}

}  // namespace mocapdb::baker
