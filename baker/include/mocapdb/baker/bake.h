#pragma once

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "mocapdb/importers/import.h"
#include "mocapdb/runtime/database.h"
#include "mocapdb/runtime/feature_bounds.h"

namespace mocapdb::baker {

struct BakeOptions {
  std::string labels_csv;  // empty: labels.csv inside each folder given, if any
  int threads = 0;         // 0: one per core
  runtime::DatabaseParameters parameters;
  importers::ImportOptions import;
  // Joint names for left hand, right hand, left foot, right foot and head; an empty name leaves
  // that one to FindFeatureJoints' heuristic. A skeleton that lacks a named joint is stored
  // unindexed (BakeStats::unindexed); a name that no skeleton of the bake has fails it (a typo).
  std::array<std::string, runtime::kEndEffectorCount> end_effectors;
  // The world's up axis of every skeleton; unset: decided per skeleton from its clips' motion
  // (runtime::DecideUpAxis on the evidence of all of them; +Y, the BVH and glTF convention, when
  // it is not decisive).
  std::optional<runtime::UpAxis> up_axis;
  // Store each clip's feature boxes (section FBND), so that searches skip candidates without
  // decoding them; off: a smaller database whose searches decode every candidate.
  bool feature_bounds = true;
  // Samples per feature box (1 to 64): shorter boxes bound closer, so searches decode fewer
  // candidates, for a larger section (docs/search.md, "Box length").
  uint32_t bound_segment = runtime::kBoundSegment;
  // Keep each glTF file's bytes (and its external buffers'), compressed, so that extract gives
  // them back byte for byte; off: extract writes the clips as a new glTF file, and the database
  // holds only their motion (baker/source_record.h).
  bool gltf_sources = true;
  // Leave out the files that fail to import or to index (each reported in BakeStats::skipped)
  // instead of failing the bake: one odd file in a library of thousands does not stop it.
  bool skip_failed = false;
  // Called from the worker threads (serialized) as files finish: (files done, files in all).
  std::function<void(size_t, size_t)> progress;
};

struct BakeStats {
  size_t files = 0, clips = 0, groups = 0;
  uint64_t frames = 0, original_bytes = 0, file_bytes = 0;
  uint64_t index_bytes = 0, compressed_bytes = 0;
  uint64_t format_bytes = 0;  // BVH format records and header templates (section FREC, FTPL)
  uint64_t source_bytes = 0;  // glTF source records (in FREC too; source_record.h)
  uint64_t bound_bytes = 0;   // the feature bounds (FBND), beside the two-level index
  double index_seconds = 0, cluster_seconds = 0, compress_seconds = 0,
         total_seconds = 0;          // index and compress are summed over threads
  std::vector<std::string> skipped;  // with skip_failed: why each file left out was (file: ...)
  size_t files_rebaked = 0;  // baked twice: their skeleton's up axis turned out not to be +Y
  // Files whose clips are stored without a motion index, and why (file: ...): no hands, feet and
  // head were found on their skeleton (a prop, a camera, a creature the heuristic does not read;
  // end_effectors can name them). Their clips stream and extract as any other, but no search
  // finds them.
  std::vector<std::string> unindexed;
};

// Bakes the motion files under `inputs` (files or folders, recursively) into one database file,
// written atomically (temporary file, fsync, rename). It replaces an earlier database or an empty
// file at out_path, and refuses any other file before it imports anything. Deterministic: the same
// inputs give the same bytes whatever the thread count. Clip names are the file stem (glTF files
// with several animations: stem, ':', animation name), made unique with "#2", "#3"... in input
// order.
runtime::Status Bake(const std::vector<std::string>& inputs, const std::string& out_path,
                     const BakeOptions& options, BakeStats* stats);

// The statistics of a bake of `database` as JSON (ACL-style, what a build pipeline logs or
// checks): counts, sizes by section, times. `mocapdb bake --json` prints it; bake_bench's rows
// hold it.
std::string BakeStatsJson(const std::string& database, const BakeStats& stats);

// What writing clip `clip` of `db` back as its BVH source, byte for byte, needs: the clip's
// format record (unpacked where the bake packed it against the clip's values, bvh_record.h),
// with the exceptions its compressed clip carries (the digits of text written from doubles) put
// back, and with `values` given, the clip's decoded values (frame-major; one decode serves
// both). Damage in either is an error naming the clip.
runtime::Status ReadBvhFormat(const runtime::Database& db, uint32_t clip,
                              importers::BvhFormat* format, std::vector<float>* values = nullptr);

}  // namespace mocapdb::baker
