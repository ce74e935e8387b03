// Gameplay lookup through the engine plugin's C interface: every clip (or every n-th) is played
// at 60 Hz, its poses fed to a matcher, and a lookup made every 10 frames once a window of
// motion is in. Prints the lookup time distribution (the budget is a game frame) with the time of
// the per-frame calls, and how often the lookup finds the clip being played. With --points the
// poses go in as a rig of its own would give them: eight feature points, in metres.

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>

#include "mocapdb/baker/bake.h"
#include "mocapdb/baker/json_text.h"
#include "mocapdb/baker/takes.h"
#include "mocapdb/importers/file_io.h"
#include "mocapdb/mocapdb.h"

namespace {

using Clock = std::chrono::steady_clock;
double Us(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}
double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(p * double(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Motion-matching lookup latency through the C plugin"};
  std::vector<std::string> inputs;
  std::string labels, json_path;
  int every = 1;
  double window = 1.0;
  app.add_option("inputs", inputs, "Motion folders to bake into the database")->required();
  app.add_option("--labels", labels, "Labels CSV");
  app.add_option("--every", every, "Play every n-th clip")->check(CLI::Range(1, 100000));
  app.add_option("--window", window, "Matcher window in seconds");
  app.add_option("--json", json_path, "Write the results as JSON");
  bool no_frame_hint = false;
  app.add_flag("--no-frame-hint", no_frame_hint,
               "Tell the matcher the clip playing but not its frame");
  bool leave_out = false;
  app.add_flag("--leave-out-playing", leave_out,
               "Leave the clip playing out of each lookup (matcher_set_eligible), as a game does "
               "near a clip's end to find where to go on");
  bool points = false;
  app.add_flag("--points", points,
               "Push each pose as its eight feature points in metres (matcher_push_points), "
               "as a character on a rig of its own would");
  uint32_t candidates = 1;
  app.add_option("--candidates", candidates,
                 "Ask each lookup for this many best continuations (matcher_lookup_candidates, "
                 "as a game that steers among them does; 1: matcher_lookup)")
      ->check(CLI::Range(1, 64));
  double cost_factor = 0;
  app.add_option("--cost-factor", cost_factor,
                 "With --candidates: only those costing at most this many times the best one "
                 "(at least 1; 0: no cap)")
      ->check([](const std::string& text) {
        const double f = std::strtod(text.c_str(), nullptr);
        return f == 0 || (f >= 1 && f <= 1000) ? std::string() : "0, or 1 to 1000";
      });
  bool worker = false;
  app.add_flag("--worker", worker,
               "Look up on the matchers' worker threads (matcher_request / "
               "matcher_request_candidates, then polled): the request's time on the calling "
               "thread and the time until the result is ready are reported");
  int rate_multiple = 0;
  app.add_option("--rate-multiple", rate_multiple,
                 "Bake the inputs' BVH clips at this many times their frame rate, rotations by "
                 "slerp in between (baker::WriteFasterClips; 0: as they are)")
      ->check(CLI::Range(0, 16));
  CLI11_PARSE(app, argc, argv);

  const std::filesystem::path tmp = std::filesystem::temp_directory_path();
  const std::string pid = std::to_string(::getpid());
  const std::string db_path = (tmp / ("mocapdb-lookup-" + pid + ".mocapdb")).string();
  struct RemoveAtExit {
    std::filesystem::path dir;
    ~RemoveAtExit() {
      std::error_code ec;
      if (!dir.empty()) std::filesystem::remove_all(dir, ec);
    }
  } faster;
  if (rate_multiple > 1) {
    faster.dir = tmp / ("mocapdb-lookup-" + pid + "-faster");
    size_t written = 0;
    if (auto s =
            mocapdb::baker::WriteFasterClips(inputs, rate_multiple, faster.dir.string(), &written);
        !s.ok()) {
      std::fprintf(stderr, "error: %s\n", s.message().c_str());
      return 1;
    }
    inputs = {faster.dir.string()};
  }
  mocapdb::baker::BakeOptions bake;
  bake.labels_csv = labels;
  mocapdb::baker::BakeStats stats;
  if (auto s = mocapdb::baker::Bake(inputs, db_path, bake, &stats); !s.ok()) {
    std::fprintf(stderr, "error: %s\n", s.message().c_str());
    return 1;
  }
  mocapdb_database* db = nullptr;
  if (mocapdb_open(db_path.c_str(), nullptr, &db) != MOCAPDB_OK) {
    std::fprintf(stderr, "error: %s\n", mocapdb_last_error());
    return 1;
  }
  std::filesystem::remove(db_path);  // open: the file stays readable until closed
  mocapdb_matcher_options options;
  mocapdb_default_matcher_options(&options);
  options.window_seconds = window;
  options.use_worker = worker ? 1 : 0;
  // One matcher per skeleton (poses are on one skeleton; the features compare across them).
  uint32_t clips = 0, skeletons = 0;
  mocapdb_clip_count(db, &clips);
  mocapdb_skeleton_count(db, &skeletons);
  std::vector<mocapdb_matcher*> matchers(skeletons, nullptr);
  const auto t_create = Clock::now();
  for (uint32_t s = 0; s < skeletons; ++s) {
    mocapdb_feature_joints feature{};
    mocapdb_get_feature_joints(db, s, &feature);
    if (feature.joints[0] < 0) continue;  // no hands, feet and head: its clips are not searched
    options.skeleton = s;
    if (mocapdb_matcher_create(db, &options, &matchers[s]) != MOCAPDB_OK) {
      std::fprintf(stderr, "error: %s\n", mocapdb_last_error());
      return 1;
    }
  }
  const double create_ms = Us(t_create, Clock::now()) / 1000;
  std::vector<mocapdb_transform> pose, placed;
  std::vector<mocapdb_match> best(candidates);
  std::vector<double> lookup_us, request_us, sample_us, push_us, root_us, frame_error;
  size_t lookups = 0, same_clip = 0, other_clip = 0, played = 0;
  std::vector<uint8_t> eligible(clips, 1);  // --leave-out-playing: all but the clip playing
  const double dt = 1.0 / 60;
  for (uint32_t c = 0; c < clips; c += uint32_t(every)) {
    mocapdb_clip_info info;
    mocapdb_get_clip_info(db, c, &info);
    mocapdb_matcher* matcher = matchers[info.skeleton];
    if (info.duration < window + 0.5 || matcher == nullptr) continue;
    ++played;
    uint32_t joints = 0;
    mocapdb_joint_count(db, info.skeleton, &joints);
    pose.resize(joints);
    placed.resize(joints);
    // For --points: the skeleton's parents and feature joints, the poses' model-space positions.
    std::vector<int32_t> parents(joints);
    for (uint32_t j = 0; j < joints; ++j) {
      mocapdb_joint_info ji;
      mocapdb_get_joint_info(db, info.skeleton, j, &ji);
      parents[j] = ji.parent;
    }
    mocapdb_feature_joints feature;
    mocapdb_get_feature_joints(db, info.skeleton, &feature);
    std::vector<Eigen::Vector3f> at(joints);
    std::vector<Eigen::Quaternionf> turn(joints);
    float xyz[24];
    const int steps = int(std::floor(info.duration / dt));
    for (int i = 0; i <= steps; ++i) {
      const double t = i * dt;
      auto t0 = Clock::now();
      if (mocapdb_sample_clip(db, c, t, pose.data(), joints) != MOCAPDB_OK) {
        std::fprintf(stderr, "error: %s\n", mocapdb_last_error());
        return 1;
      }
      if (points) {  // the host's own kinematics, in metres, not timed
        for (uint32_t j = 0; j < joints; ++j) {
          const float* r = pose[j].rotation;
          const Eigen::Quaternionf q(r[3], r[0], r[1], r[2]);
          const Eigen::Vector3f local = Eigen::Vector3f::Map(pose[j].translation);
          const int32_t p = parents[j];
          turn[j] = p < 0 ? q : turn[size_t(p)] * q;
          at[j] = p < 0 ? local : at[size_t(p)] + turn[size_t(p)] * local;
        }
        for (int k = 0; k < 8; ++k) {
          Eigen::Vector3f::Map(xyz + 3 * k) = at[size_t(feature.joints[k])] * 0.01f;
        }
      }
      // What a game moving its character by the motion adds (API 0.8), not in sample_us.
      const auto sampled = Clock::now();
      mocapdb_root_motion step{};
      if (mocapdb_sample_clip_in_place(db, c, t, placed.data(), joints) != MOCAPDB_OK ||
          mocapdb_sample_root_motion(db, c, t - dt, t, &step) != MOCAPDB_OK) {
        std::fprintf(stderr, "error: %s\n", mocapdb_last_error());
        return 1;
      }
      root_us.push_back(Us(sampled, Clock::now()));
      auto t1 = Clock::now();
      const mocapdb_status pushed =
          points ? mocapdb_matcher_push_points(matcher, xyz, 0.01f * feature.leg_length,
                                               feature.up_axis, i == 0 ? 0.0 : dt)
                 : mocapdb_matcher_push_pose(matcher, pose.data(), joints, i == 0 ? 0.0 : dt);
      auto t2 = Clock::now();
      if (pushed != MOCAPDB_OK) {
        std::fprintf(stderr, "error: %s\n", mocapdb_last_error());
        return 1;
      }
      sample_us.push_back(Us(t0, sampled));
      push_us.push_back(Us(t1, t2));
      if (t < window || i % 10 != 0) continue;
      mocapdb_match m;
      t0 = Clock::now();
      if (leave_out) {  // where to go on: any clip but this one, with no bias
        eligible[c] = 0;
        mocapdb_matcher_set_eligible(matcher, eligible.data(), clips);
        mocapdb_matcher_set_current(matcher, -1, -1);
        eligible[c] = 1;
      } else {  // as a game does: the clip playing and its frame (the lookup must still find them)
        mocapdb_matcher_set_current(matcher, int32_t(c),
                                    no_frame_hint ? -1 : int32_t(std::lround(t / info.frame_time)));
      }
      uint32_t found_count = 0;
      mocapdb_status looked = MOCAPDB_OK;
      if (worker) {  // asked for, then polled until a newer result is in
        mocapdb_match before{};
        mocapdb_matcher_result(matcher, &before);
        looked = candidates > 1
                     ? mocapdb_matcher_request_candidates(matcher, cost_factor, candidates)
                     : mocapdb_matcher_request(matcher);
        request_us.push_back(Us(t0, Clock::now()));
        do {  // a lookup that found nothing has a new sequence too
          std::this_thread::yield();
          looked = mocapdb_matcher_result(matcher, &m);
        } while (looked == MOCAPDB_OK && m.sequence <= before.sequence);
        if (looked == MOCAPDB_OK) {
          looked = mocapdb_matcher_candidates(matcher, best.data(), candidates, &found_count);
        }
      } else if (candidates > 1) {
        looked = mocapdb_matcher_lookup_candidates(matcher, cost_factor, best.data(), candidates,
                                                   &found_count);
        m = found_count > 0 ? best[0] : mocapdb_match{};
      } else {
        looked = mocapdb_matcher_lookup(matcher, &m);
      }
      if (looked != MOCAPDB_OK) {
        std::fprintf(stderr, "error: %s\n", mocapdb_last_error());
        return 1;
      }
      lookup_us.push_back(Us(t0, Clock::now()));
      ++lookups;
      other_clip += m.found && m.clip != c;
      if (m.found && m.clip == c) {
        ++same_clip;
        frame_error.push_back(std::fabs(double(m.frame) - t / info.frame_time));
      }
    }
  }
  const double found = lookups ? double(same_clip) / double(lookups) : 0;
  const double other = lookups ? double(other_clip) / double(lookups) : 0;
  std::printf(
      "%u clips on %u skeletons (%.2f MB of BVH), %zu played at 60 Hz (at least %.1f s "
      "long); matchers and feature store made in %.1f ms\n",
      clips, skeletons, double(stats.original_bytes) / 1e6, played, window + 0.5, create_ms);
  // What each lookup asked for, when more than the best one.
  std::string asked;
  if (candidates > 1) {
    char text[96];
    if (cost_factor > 0) {
      std::snprintf(text, sizeof(text), "%u candidates within %gx the best, ", candidates,
                    cost_factor);
    } else {
      std::snprintf(text, sizeof(text), "%u candidates, ", candidates);
    }
    asked = text;
  }
  if (worker) asked += "on the worker, ";
  std::printf(
      "lookup (%.1f s window, every 10 frames, %s%s): %zu lookups, p50 %.3f ms, p99 %.3f ms, "
      "max %.3f ms\n",
      window, asked.c_str(),
      leave_out       ? "clip playing left out"
      : no_frame_hint ? "clip playing given"
                      : "clip and frame playing given",
      lookups, Percentile(lookup_us, 0.5) / 1000, Percentile(lookup_us, 0.99) / 1000,
      Percentile(lookup_us, 1.0) / 1000);
  if (worker) {
    std::printf(
        "the request on the calling thread: p50 %.2f us, p99 %.2f us (the lookup above: "
        "until its result was ready)\n",
        Percentile(request_us, 0.5), Percentile(request_us, 0.99));
  }
  if (leave_out) {
    std::printf("found another clip to go on with in %.1f%% of lookups\n", 100 * other);
  } else {
    std::printf(
        "found the clip being played in %.1f%% of lookups; frame error p50 %.1f, p90 %.1f "
        "frames\n",
        100 * found, Percentile(frame_error, 0.5), Percentile(frame_error, 0.9));
  }
  std::printf("per frame: sample_clip p50 %.2f us, p99 %.2f us; %s p50 %.2f us, p99 %.2f us\n",
              Percentile(sample_us, 0.5), Percentile(sample_us, 0.99),
              points ? "push_points (metres)" : "push_pose", Percentile(push_us, 0.5),
              Percentile(push_us, 0.99));
  std::printf(
      "root motion per frame: sample_clip_in_place and sample_root_motion p50 %.2f us, "
      "p99 %.2f us\n",
      Percentile(root_us, 0.5), Percentile(root_us, 0.99));
  if (!json_path.empty()) {
    const nlohmann::json j = {
        {"clips", clips},
        {"played", played},
        {"window_seconds", window},
        {"frame_hint", !no_frame_hint && !leave_out},
        {"leave_out_playing", leave_out},
        {"candidates", candidates},
        {"cost_factor", cost_factor},
        {"worker", worker},
        {"request_us",
         {{"p50", Percentile(request_us, 0.5)}, {"p99", Percentile(request_us, 0.99)}}},
        {"found_other_clip", other},
        {"lookups", lookups},
        {"lookup_ms",
         {{"p50", Percentile(lookup_us, 0.5) / 1000},
          {"p99", Percentile(lookup_us, 0.99) / 1000},
          {"max", Percentile(lookup_us, 1.0) / 1000}}},
        {"found_playing_clip", found},
        {"frame_error",
         {{"p50", Percentile(frame_error, 0.5)}, {"p90", Percentile(frame_error, 0.9)}}},
        {"sample_clip_us",
         {{"p50", Percentile(sample_us, 0.5)}, {"p99", Percentile(sample_us, 0.99)}}},
        {points ? "push_points_us" : "push_pose_us",
         {{"p50", Percentile(push_us, 0.5)}, {"p99", Percentile(push_us, 0.99)}}},
        {"root_motion_us", {{"p50", Percentile(root_us, 0.5)}, {"p99", Percentile(root_us, 0.99)}}},
        {"feature_store_ms", create_ms}};
    if (auto s = mocapdb::importers::WriteFileAtomic(json_path, mocapdb::baker::JsonText(j) + "\n");
        !s.ok()) {
      std::fprintf(stderr, "error: %s\n", s.message().c_str());
      return 1;
    }
  }
  for (mocapdb_matcher* m : matchers) {
    if (m != nullptr) mocapdb_matcher_destroy(m);
  }
  mocapdb_close(db);
  return 0;
}
