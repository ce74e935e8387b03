#include "app.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <set>

#include "mocapdb/baker/bake.h"

namespace mocapdb::sample {

using runtime::Status;

App::~App() {
  if (bake_thread_.joinable()) bake_thread_.join();
}

void App::Report(const std::string& message) {
  error = message;
  std::fprintf(stderr, "sample_app: %s\n", message.c_str());
}

bool App::OpenDatabase(const std::string& path) {
  scene_.Clear();
  hits_.clear();
  searched_ = false;
  showing_results = false;
  playing_clip = -1;
  const double lead = matching_.lead;
  matching_ = MotionMatching();  // its feature store was the old database's
  matching_.lead = lead;
  searcher_.reset();
  db_.reset();
  db_path_ = path;
  runtime::Database::Options o;
  o.cache_bytes = cache_budget_;
  if (Status s = runtime::Database::Open(path, o, &db_); !s.ok()) {
    Report("cannot open database " + path + ": " + s.message());
    return false;
  }
  searcher_ = std::make_unique<runtime::Searcher>(*db_);
  std::set<std::string> labels;
  for (const runtime::DatabaseClip& c : db_->clips()) {
    for (const runtime::Label& l : c.labels) labels.insert(l.key + "=" + l.value);
  }
  label_values_.assign(labels.begin(), labels.end());
  error.clear();
  if (!db_->clips().empty()) PlayClip(0);
  return true;
}

bool App::OpenOrBakeSample(const std::string& path, const std::string& assets) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    std::fprintf(stderr, "sample_app: baking the sample database %s from %s\n", path.c_str(),
                 assets.c_str());
    baker::BakeStats stats;
    if (Status s = baker::Bake({assets}, path, {}, &stats); !s.ok()) {
      Report("cannot bake the sample database: " + s.message());
      return false;
    }
  }
  return OpenDatabase(path);
}

void App::StartBake(const std::string& folder, const std::string& out_path) {
  if (baking()) return;
  bake_done_ = 0;
  bake_total_ = 0;
  bake_finished_ = false;
  bake_out_ = out_path;
  bake_thread_ = std::thread([this, folder, out_path] {
    baker::BakeOptions o;
    o.progress = [this](size_t done, size_t total) {
      bake_done_ = done;
      bake_total_ = total;
    };
    baker::BakeStats stats;
    bake_status_ = baker::Bake({folder}, out_path, o, &stats);
    bake_finished_ = true;  // publishes bake_status_ to PollBake
  });
}

void App::PollBake() {
  if (!baking() || !bake_finished_) return;
  bake_thread_.join();
  if (!bake_status_.ok()) {
    Report("bake failed: " + bake_status_.message());
    return;
  }
  OpenDatabase(bake_out_);
}

float App::bake_progress() const {
  const size_t total = bake_total_;
  return total == 0 ? 0.0f : float(bake_done_) / float(total);
}

Track App::ClipTrack(int clip, uint32_t begin, uint32_t end, Color color) const {
  const runtime::DatabaseClip& c = db_->clips()[size_t(clip)];
  Track t;
  t.name = c.name;
  t.skeleton = &db_->skeletons()[c.skeleton];
  t.clip = clip;
  t.frame_time = c.frame_time;
  t.start = begin * c.frame_time;
  t.end = (std::max(end, begin + 1) - 1) * c.frame_time;  // time of the last frame played
  t.color = color;
  t.up = db_->feature_joints()[c.skeleton].up;
  return t;
}

void App::SetScene(std::vector<Track> tracks) {
  if (Status s = scene_.Set(db_.get(), std::move(tracks), sync); !s.ok()) {
    scene_.Clear();
    Report("cannot play: " + s.message());
  }
}

void App::PlayClip(int clip) {
  if (db_ == nullptr || clip < 0 || size_t(clip) >= db_->clips().size()) return;
  ShowClip(clip);
  matching_.Restart();
}

bool App::StartMatching() {
  if (db_ == nullptr) {
    Report("motion matching: no database open");
    return false;
  }
  if (playing_clip < 0 || showing_results) PlayClip(std::max(playing_clip, 0));
  if (playing_clip < 0 || !db_->indexed(uint32_t(playing_clip))) {
    Report("motion matching: the clip playing has no hands, feet and head to match");
    return false;
  }
  if (Status s = matching_.Start(*db_); !s.ok()) {
    Report("motion matching: " + s.message());
    return false;
  }
  error.clear();
  return true;
}

void App::ShowClip(int clip, const std::optional<Alignment>& aligned) {
  playing_clip = clip;
  showing_results = false;
  const uint32_t frames = db_->clips()[size_t(clip)].frame_count;
  range_begin = 0;
  range_end = frames;
  Track track = ClipTrack(clip, 0, frames, kClipColor);
  track.aligned = aligned;
  SetScene({track});
}

bool App::LoadQueryFile(const std::string& path) {
  std::vector<importers::ImportedClip> clips;
  if (Status s = importers::ImportFile(path, {.gltf = {}, .bvh_format = false}, &clips); !s.ok()) {
    Report("cannot import " + path + ": " + s.message());
    return false;
  }
  if (clips.empty() || clips.front().clip.frame_count < 2) {
    Report(path + ": no motion of at least 2 frames in the file");
    return false;
  }
  if (showing_results && query_track_.clip < 0) {  // the scene plays the old file's values
    scene_.Clear();
    showing_results = false;
    searched_ = false;
  }
  query_file_ = std::move(clips);
  query_path = path;
  source = QuerySource::kFile;
  error.clear();
  return true;
}

bool App::RunSearch() {
  if (db_ == nullptr) {
    Report("search: no database open");
    return false;
  }
  runtime::Query query;
  Status s;
  runtime::SearchOptions o = options;
  o.exclude_clip = -1;
  if (source == QuerySource::kFile) {
    if (query_file_.empty()) {
      Report("search: load a query file first");
      return false;
    }
    const runtime::Clip& clip = query_file_.front().clip;
    runtime::FeatureJoints joints;
    s = runtime::PrepareQuery(*db_, clip, {}, {}, &query, std::nullopt, &joints);
    query_name_ = clip.name + " (file)";
    query_track_ = Track{};
    query_track_.name = clip.name;
    query_track_.skeleton = &clip.skeleton;
    query_track_.values = clip.values;
    query_track_.frame_time = clip.frame_time;
    query_track_.end = (clip.frame_count - 1) * clip.frame_time;
    query_track_.color = kQueryColor;
    query_track_.up = joints.up;
  } else {
    if (playing_clip < 0) {
      Report("search: play a clip first (it is the query)");
      return false;
    }
    runtime::FrameRange range;
    if (source == QuerySource::kClipRange) range = {range_begin, range_end};
    s = runtime::PrepareQuery(*db_, uint32_t(playing_clip), range, &query);
    const runtime::DatabaseClip& c = db_->clips()[size_t(playing_clip)];
    const uint32_t end = std::min(range.end, c.frame_count);
    query_name_ = c.name + (source == QuerySource::kClipRange ? " [" + std::to_string(range.begin) +
                                                                    ", " + std::to_string(end) + ")"
                                                              : "");
    query_track_ = ClipTrack(playing_clip, range.begin, end, kQueryColor);
    if (exclude_query_clip) o.exclude_clip = playing_clip;
  }
  if (!s.ok()) {
    Report("search: " + s.message());
    return false;
  }
  if (s = searcher_->Search(query, o, &hits_, &stats_); !s.ok()) {
    Report("search: " + s.message());
    return false;
  }
  searched_ = true;
  error.clear();
  PlayResults();
  return true;
}

void App::PlayResults() {
  if (!searched_) return;
  std::vector<Track> tracks{query_track_};
  for (size_t i = 0; i < hits_.size(); ++i) {
    const runtime::SearchHit& h = hits_[i];
    tracks.push_back(
        ClipTrack(int(h.clip), h.start_frame, h.end_frame, i < 3 ? kBestColor : kOtherColor));
  }
  showing_results = true;
  matching_.Stop();  // it plays one clip; the results are several
  playing_clip = query_track_.clip;
  SetScene(std::move(tracks));
}

void App::PlayResult(size_t rank) {
  if (rank >= hits_.size()) return;
  const runtime::SearchHit& h = hits_[rank];
  PlayClip(int(h.clip));
  scene_.set_time(h.start_frame * db_->clips()[h.clip].frame_time);
}

void App::Update(double dt) {
  PollBake();
  if (!playing) return;
  if (!matching_.active() || playing_clip < 0 || showing_results || !(speed > 0)) {
    scene_.Advance(dt, speed, loop);
    return;
  }
  const double before = scene_.time();
  scene_.Advance(dt, speed, /*loop=*/false);  // the matching decides what comes after the end
  std::optional<Transition> next;
  if (Status s =
          matching_.Step(uint32_t(playing_clip), scene_.time(), scene_.time() - before, &next);
      !s.ok()) {
    Report("motion matching: " + s.message());
    matching_.Stop();
    return;
  }
  if (next) {
    // The next clip goes on in the heading the figure has now: its frame where it starts is
    // moved onto the frame of the pose it leaves (root motion, mocapdb/runtime/root_motion.h).
    const runtime::DatabaseClip& to = db_->clips()[next->to_clip];
    const double at = next->to_frame * to.frame_time;
    Alignment align;
    std::vector<runtime::JointTransform> locals(
        size_t(db_->skeletons()[to.skeleton].joint_count()));
    std::vector<Eigen::Affine3f> globals(locals.size());
    const runtime::FeatureJoints& leaving =
        db_->feature_joints()[db_->clips()[next->from_clip].skeleton];
    // The frame shown is the viewer's; the next clip's poses are moved in its own model space
    // (the two skeletons' up axes may differ).
    runtime::CharacterFrame shown;
    const runtime::Status s1 = scene_.CharacterFrameOf(0, leaving, &shown);
    const runtime::Status s2 =
        runtime::SampleCharacterFrameJob{db_.get(), next->to_clip, at, locals, globals, &align.from}
            .Run();
    align.to = Rotated(shown, ViewRotation(db_->feature_joints()[to.skeleton].up).transpose());
    ShowClip(int(next->to_clip),
             s1.ok() && s2.ok() ? std::optional<Alignment>(align) : std::nullopt);
    scene_.set_time(at);
  }
}

}  // namespace mocapdb::sample
