// The sample app's state and actions, apart from the UI that shows them and the window that
// hosts it: open or bake a database, play clips, run searches, play the results.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "matching.h"
#include "mocapdb/importers/import.h"
#include "mocapdb/runtime/search.h"
#include "scene.h"

namespace mocapdb::sample {

enum class QuerySource {
  kPlayingClip,  // the whole clip playing
  kClipRange,    // frames [range_begin, range_end) of the clip playing
  kFile,         // a BVH or glTF file from disk
};

class App {
 public:
  App() = default;
  ~App();
  App(const App&) = delete;
  App& operator=(const App&) = delete;

  // Opens a database (closing the one open); errors are reported and leave no database open.
  bool OpenDatabase(const std::string& path);
  // Bakes `assets` into `path` unless the file exists, then opens it.
  bool OpenOrBakeSample(const std::string& path, const std::string& assets);
  // Bakes a folder on a worker thread; PollBake opens the result when it is done.
  void StartBake(const std::string& folder, const std::string& out_path);
  void PollBake();
  bool baking() const { return bake_thread_.joinable(); }
  float bake_progress() const;

  // Plays one clip alone (and starts the motion matching's history again).
  void PlayClip(int clip);
  // Motion matching on the clip playing alone: at its end, playback goes on with the best
  // continuation among the other clips (matching.h). Stopped by a search's results.
  bool StartMatching();
  void StopMatching() { matching_.Stop(); }
  bool matching() const { return matching_.active(); }
  MotionMatching& motion_matching() { return matching_; }
  bool LoadQueryFile(const std::string& path);
  bool RunSearch();
  // Plays result `rank` alone, from the start of its matched frames.
  void PlayResult(size_t rank);
  // Back to the query and every result side by side.
  void PlayResults();
  void Update(double dt);

  // Reported to stderr and kept for the UI until the next action succeeds or it is dismissed.
  void Report(const std::string& message);

  // State the UI reads and edits.
  const runtime::Database* db() const { return db_.get(); }
  const std::string& db_path() const { return db_path_; }
  Scene& scene() { return scene_; }
  size_t scene_track_count() const { return scene_.tracks().size(); }
  std::string error;
  bool playing = true, loop = true;
  double speed = 1.0;
  int playing_clip = -1;  // the clip playing alone, or -1
  bool showing_results = false;
  uint32_t range_begin = 0, range_end = 0;  // frames of playing_clip, for kClipRange
  QuerySource source = QuerySource::kPlayingClip;
  std::string query_path;
  bool exclude_query_clip = true;
  runtime::SearchOptions options;
  SyncMode sync = SyncMode::kMatchedRange;
  const std::vector<std::string>& label_values() const { return label_values_; }
  const std::vector<runtime::SearchHit>& hits() const { return hits_; }
  const runtime::SearchStats& stats() const { return stats_; }
  bool searched() const { return searched_; }
  const std::string& query_name() const { return query_name_; }
  const runtime::Clip* query_file_clip() const {
    return query_file_.empty() ? nullptr : &query_file_.front().clip;
  }
  void set_cache_budget(size_t bytes) { cache_budget_ = bytes; }

 private:
  Track ClipTrack(int clip, uint32_t begin, uint32_t end, Color color) const;
  // `aligned`: the clip's poses moved from one character frame onto another (a transition).
  void ShowClip(int clip, const std::optional<Alignment>& aligned = std::nullopt);
  void SetScene(std::vector<Track> tracks);

  std::unique_ptr<runtime::Database> db_;
  std::unique_ptr<runtime::Searcher> searcher_;
  std::string db_path_;
  size_t cache_budget_ = size_t{64} << 20;
  std::vector<std::string> label_values_;  // every "key=value" of the database, sorted
  Scene scene_;
  MotionMatching matching_;

  std::vector<importers::ImportedClip> query_file_;
  std::vector<runtime::SearchHit> hits_;
  runtime::SearchStats stats_;
  bool searched_ = false;
  std::string query_name_;
  Track query_track_;

  std::thread bake_thread_;
  std::atomic<size_t> bake_done_{0}, bake_total_{0};
  std::atomic<bool> bake_finished_{false};
  runtime::Status bake_status_;
  std::string bake_out_;
};

}  // namespace mocapdb::sample
