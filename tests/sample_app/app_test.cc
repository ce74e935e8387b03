// The sample app's state and scene, without a window: what the UI's buttons call.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "app.h"
#include "baker/moved_bvh.h"
#include "matching.h"
#include "mocapdb/baker/bake.h"
#include "mocapdb/runtime/sampling.h"
#include "test_data.h"

namespace mocapdb::sample {
namespace {

class SampleApp : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    path_ = ::testing::TempDir() + "/sample_app_assets.mocapdb";
    baker::BakeStats stats;
    const runtime::Status s = baker::Bake({testing::Assets("")}, path_, {}, &stats);
    ASSERT_TRUE(s.ok()) << s.message();
  }
  static inline std::string path_;
};

bool SameColor(Color a, Color b) { return a.r == b.r && a.g == b.g && a.b == b.b; }

TEST_F(SampleApp, BadDatabaseIsReportedNotFatal) {
  App app;
  EXPECT_FALSE(app.OpenDatabase("/nonexistent/none.mocapdb"));
  EXPECT_EQ(app.db(), nullptr);
  EXPECT_NE(app.error.find("/nonexistent/none.mocapdb"), std::string::npos) << app.error;
  EXPECT_FALSE(app.RunSearch());  // no database: an error, nothing else
  EXPECT_TRUE(app.scene().tracks().empty());
  app.Update(0.1);
  // A file that is not a database at all.
  EXPECT_FALSE(app.OpenDatabase(testing::Assets("labels.csv")));
  EXPECT_NE(app.error.find("labels.csv"), std::string::npos) << app.error;
  // Then a good one opens and plays its first clip.
  EXPECT_TRUE(app.OpenDatabase(path_));
  EXPECT_TRUE(app.error.empty());
  EXPECT_EQ(app.playing_clip, 0);
  EXPECT_EQ(app.scene().tracks().size(), 1u);
}

TEST_F(SampleApp, RangeSearchPlaysQueryAndResultsInFigure3Colors) {
  App app;
  ASSERT_TRUE(app.OpenDatabase(path_));
  const int wave = app.db()->FindClip("wave_002");
  ASSERT_GE(wave, 0);
  app.PlayClip(wave);
  app.source = QuerySource::kClipRange;
  app.range_begin = 10;
  app.range_end = 50;
  app.options.method = runtime::SearchMethod::kNoFilter;  // every clip ranked: more than 3 hits
  app.options.top_k = 6;
  ASSERT_TRUE(app.RunSearch()) << app.error;
  ASSERT_EQ(app.hits().size(), 6u);
  for (const runtime::SearchHit& h : app.hits()) EXPECT_NE(int(h.clip), wave);  // left out
  const std::vector<Track>& tracks = app.scene().tracks();
  ASSERT_EQ(tracks.size(), 7u);
  EXPECT_TRUE(SameColor(tracks[0].color, kQueryColor));
  for (size_t i = 1; i < tracks.size(); ++i) {
    EXPECT_TRUE(SameColor(tracks[i].color, i <= 3 ? kBestColor : kOtherColor)) << i;
    EXPECT_EQ(tracks[i].clip, int(app.hits()[i - 1].clip));
  }
  // The query plays frames [10, 50): 39 frame times.
  const double ft = app.db()->clips()[size_t(wave)].frame_time;
  EXPECT_DOUBLE_EQ(app.scene().duration(), 39 * ft);

  // Matched-range sync: at the query's last frame every result is at its last matched frame.
  Scene& scene = app.scene();
  scene.set_time(scene.duration());
  std::vector<Pose> poses;
  ASSERT_TRUE(scene.Evaluate(&poses).ok());
  const runtime::SearchHit& best = app.hits()[0];
  const runtime::DatabaseClip& c = app.db()->clips()[best.clip];
  const runtime::Skeleton& sk = app.db()->skeletons()[c.skeleton];
  std::vector<runtime::JointTransform> locals(sk.joint_count());
  std::vector<Eigen::Affine3f> models(sk.joint_count());
  ASSERT_TRUE(
      (runtime::SampleClipJob{app.db(), best.clip, (best.end_frame - 1) * c.frame_time, locals})
          .Run()
          .ok());
  ASSERT_TRUE((runtime::LocalToModelJob{&sk, locals, models}).Run().ok());
  // Same pose up to the lane offset (a translation): compare bone vectors.
  for (int j = 1; j < sk.joint_count(); ++j) {
    const int p = sk.parents[j];
    if (p < 0) continue;
    const Eigen::Vector3f expected = models[j].translation() - models[p].translation();
    const Eigen::Vector3f got = poses[1].joints[j] - poses[1].joints[p];
    EXPECT_TRUE(got.isApprox(expected, 1e-4f) || (got - expected).norm() < 1e-4f) << j;
  }

  // Lanes side by side: the start poses' boxes do not overlap along x.
  scene.set_time(0);
  ASSERT_TRUE(scene.Evaluate(&poses).ok());
  std::vector<std::pair<float, float>> spans;
  for (const Pose& pose : poses) {
    float lo = 1e30f, hi = -1e30f;
    for (const Eigen::Vector3f& j : pose.joints) lo = std::min(lo, j.x()), hi = std::max(hi, j.x());
    spans.push_back({lo, hi});
  }
  std::sort(spans.begin(), spans.end());
  for (size_t i = 1; i < spans.size(); ++i) EXPECT_LT(spans[i - 1].second, spans[i].first) << i;

  // A click on a result plays it alone from its matched frames.
  app.PlayResult(1);
  EXPECT_FALSE(app.showing_results);
  EXPECT_EQ(app.playing_clip, int(app.hits()[1].clip));
  EXPECT_EQ(app.scene().tracks().size(), 1u);
  EXPECT_NEAR(app.scene().time(),
              app.hits()[1].start_frame * app.db()->clips()[app.hits()[1].clip].frame_time, 1e-9);
}

TEST_F(SampleApp, FileQueryAndImportErrors) {
  App app;
  ASSERT_TRUE(app.OpenDatabase(path_));
  EXPECT_FALSE(app.LoadQueryFile(testing::Assets("labels.csv")));
  EXPECT_FALSE(app.error.empty());
  EXPECT_FALSE(app.LoadQueryFile(testing::Assets("bvh/missing.bvh")));
  ASSERT_TRUE(app.LoadQueryFile(testing::Assets("bvh/kick_002.bvh"))) << app.error;
  EXPECT_EQ(app.source, QuerySource::kFile);
  app.options.top_k = 3;
  ASSERT_TRUE(app.RunSearch()) << app.error;
  ASSERT_FALSE(app.hits().empty());
  // The file is the same motion as the database's kick_002 (not left out: it is a file).
  EXPECT_EQ(app.db()->clips()[app.hits()[0].clip].name, "kick_002");
  EXPECT_EQ(app.scene().tracks()[0].clip, -1);  // the query plays from the file's values
  std::vector<Pose> poses;
  app.Update(0.25);
  EXPECT_TRUE(app.scene().Evaluate(&poses).ok());
  // Loading another file stops the scene that plays the old one's values.
  ASSERT_TRUE(app.LoadQueryFile(testing::Assets("bvh/walk_001.bvh")));
  EXPECT_TRUE(app.scene().tracks().empty());
}

TEST_F(SampleApp, PlaybackLoopsOrStopsAtTheEnd) {
  App app;
  ASSERT_TRUE(app.OpenDatabase(path_));
  Scene& scene = app.scene();
  const double d = scene.duration();
  ASSERT_GT(d, 0);
  app.loop = true;
  app.Update(d + 0.25);
  EXPECT_NEAR(scene.time(), 0.25, 1e-9);
  app.loop = false;
  app.Update(d);
  EXPECT_DOUBLE_EQ(scene.time(), d);
  app.speed = -1;  // backwards, clamped at the start
  app.Update(2 * d);
  EXPECT_DOUBLE_EQ(scene.time(), 0.0);
  app.playing = false;
  app.speed = 1;
  app.Update(0.5);
  EXPECT_DOUBLE_EQ(scene.time(), 0.0);
}

// Motion matching: at the end of the clip playing, playback goes on with the best continuation
// among the other clips, from the frame after the match, for as long as it runs; a search's
// results stop it.
TEST_F(SampleApp, MotionMatchingGoesOnFromClipToClip) {
  App app;
  EXPECT_FALSE(app.StartMatching());
  EXPECT_NE(app.error.find("no database"), std::string::npos) << app.error;
  ASSERT_TRUE(app.OpenDatabase(path_));
  const runtime::Database& db = *app.db();
  const int walk = db.FindClip("walk_001");
  ASSERT_GE(walk, 0);
  app.PlayClip(walk);
  ASSERT_TRUE(app.StartMatching()) << app.error;
  const MotionMatching& m = app.motion_matching();
  // Where the figure faces as drawn, before and after each transition: the next clip goes on in
  // the heading the last one left (lined up by its root motion), where its own would differ.
  const auto facing = [&] {
    runtime::CharacterFrame f;
    const runtime::FeatureJoints& joints =
        db.feature_joints()[db.clips()[size_t(app.playing_clip)].skeleton];
    EXPECT_TRUE(app.scene().CharacterFrameOf(0, joints, &f).ok());
    return f;
  };
  int turned = 0;
  for (int i = 0; i < 60 * 60 && m.transitions().size() < 8; ++i) {
    const size_t before = m.transitions().size();
    const runtime::CharacterFrame was = facing();
    app.Update(1.0 / 60);
    if (m.transitions().size() == before) continue;
    const Transition& t = m.transitions().back();
    EXPECT_LT((facing().left - was.left).norm(), 0.05f) << t.from_clip << " -> " << t.to_clip;
    const runtime::DatabaseClip& to = db.clips()[t.to_clip];
    std::vector<runtime::JointTransform> locals(db.skeletons()[to.skeleton].joint_count());
    std::vector<Eigen::Affine3f> globals(locals.size());
    runtime::CharacterFrame own;
    ASSERT_TRUE((runtime::SampleCharacterFrameJob{&db, t.to_clip, t.to_frame * to.frame_time,
                                                  locals, globals, &own}
                     .Run()
                     .ok()));
    turned += (own.left - was.left).norm() > 0.2f;
  }
  EXPECT_GT(turned, 0);  // without the alignment some transitions would turn the figure
  ASSERT_TRUE(app.matching()) << app.error;
  ASSERT_GE(m.transitions().size(), 8u);
  int matched = 0, across_skeletons = 0;
  for (const Transition& t : m.transitions()) {
    const runtime::DatabaseClip& from = db.clips()[t.from_clip];
    const runtime::DatabaseClip& to = db.clips()[t.to_clip];
    // Chosen within `lead` of the end (give or take a frame)...
    EXPECT_LE((from.frame_count - 1 - t.from_frame) * from.frame_time, m.lead + from.frame_time);
    if (std::isinf(t.cost)) {  // no continuation: a loop
      EXPECT_EQ(t.to_clip, t.from_clip);
      EXPECT_EQ(t.to_frame, 0u);
      continue;
    }
    // ...another clip, from the frame after its match, with more than `lead` to play.
    ++matched;
    EXPECT_NE(t.to_clip, t.from_clip);
    EXPECT_GE(t.to_frame, 1u);
    EXPECT_GT((to.frame_count - 1 - t.to_frame) * to.frame_time, 2 * m.lead);
    across_skeletons += from.skeleton != to.skeleton;
  }
  EXPECT_GT(matched, 0);
  // The bundled walks and turns are BVH and glTF takes (two skeletons): the history, handed in as
  // feature points, runs on across them.
  EXPECT_GT(across_skeletons, 0);
  for (size_t i = 1; i < m.transitions().size(); ++i) {  // each goes on from where the last went
    EXPECT_EQ(m.transitions()[i].from_clip, m.transitions()[i - 1].to_clip);
  }
  EXPECT_EQ(app.playing_clip, int(m.transitions().back().to_clip));
  // A search's results stop it; the results then play as before.
  app.source = QuerySource::kPlayingClip;
  ASSERT_TRUE(app.RunSearch()) << app.error;
  EXPECT_FALSE(app.matching());
  const size_t count = m.transitions().size();
  for (int i = 0; i < 120; ++i) app.Update(1.0 / 60);
  EXPECT_EQ(m.transitions().size(), count);
  app.PlayClip(walk);  // playing a clip by hand does not start it again
  EXPECT_FALSE(app.matching());
  ASSERT_TRUE(app.StartMatching()) << app.error;  // it does, with an empty history
  EXPECT_TRUE(m.transitions().empty());
}

// Steering: among the close continuations, the one whose root motion turns the way asked. Over
// the same walk, steering left goes on with clips that turn more to the left than not steering,
// and that more than steering right.
TEST_F(SampleApp, SteeringGoesOnWithClipsThatTurnThatWay) {
  double mean[3] = {0, 0, 0};  // steering left, right, not at all
  for (int side = 0; side < 3; ++side) {
    App app;
    ASSERT_TRUE(app.OpenDatabase(path_));
    const runtime::Database& db = *app.db();
    app.PlayClip(db.FindClip("walk_001"));
    ASSERT_TRUE(app.StartMatching()) << app.error;
    MotionMatching& m = app.motion_matching();
    m.steer = side < 2;
    m.steer_turn = side == 0 ? 90 : -90;
    for (int i = 0; i < 60 * 120 && m.transitions().size() < 12; ++i) app.Update(1.0 / 60);
    ASSERT_GE(m.transitions().size(), 12u) << app.error;
    int matched = 0;
    for (const Transition& t : m.transitions()) {
      // `turn` is the root motion of the clip gone on with, over its next second.
      const runtime::DatabaseClip& to = db.clips()[t.to_clip];
      const double from = t.to_frame * to.frame_time;
      const double until = std::min(from + 1.0, (to.frame_count - 1) * to.frame_time);
      std::vector<runtime::JointTransform> locals(db.skeletons()[to.skeleton].joint_count());
      std::vector<Eigen::Affine3f> globals(locals.size());
      runtime::CharacterFrame a, b;
      ASSERT_TRUE(
          (runtime::SampleCharacterFrameJob{&db, t.to_clip, from, locals, globals, &a}.Run().ok()));
      ASSERT_TRUE((
          runtime::SampleCharacterFrameJob{&db, t.to_clip, until, locals, globals, &b}.Run().ok()));
      EXPECT_NEAR(t.turn, runtime::RootMotionBetween(a, b).turn * 180 / M_PI / (until - from),
                  1e-3);
      if (std::isinf(t.cost)) continue;
      mean[side] += t.turn;
      ++matched;
    }
    ASSERT_GT(matched, 0);
    mean[side] /= matched;
  }
  std::printf(
      "steering: mean turn of the clips gone on with %.1f deg/s steering left (+90), "
      "%.1f right (-90), %.1f not steering\n",
      mean[0], mean[1], mean[2]);
  EXPECT_GT(mean[0], mean[1] + 10);
  EXPECT_GT(mean[0], mean[2]);
  EXPECT_GT(mean[2], mean[1]);
}

// A library recorded Z-up stands up in the viewer as its Y-up twin does: the same height for
// every joint and the same figure over the ground (it faces another way: the Z-up convention's
// forward is drawn as +Z).
TEST_F(SampleApp, AZUpLibraryStandsUpInTheViewer) {
  const std::string folder = ::testing::TempDir() + "/sample_app_zup";
  baker::WriteTurnedAssets(folder, 'X', "90");
  const std::string zup = ::testing::TempDir() + "/sample_app_zup.mocapdb";
  ASSERT_TRUE(baker::BakeAndOpen({folder}, zup));
  App y, z;
  ASSERT_TRUE(y.OpenDatabase(path_));
  ASSERT_TRUE(z.OpenDatabase(zup));
  const int wy = y.db()->FindClip("walk_001"), wz = z.db()->FindClip("walk_001");
  ASSERT_GE(wy, 0);
  ASSERT_GE(wz, 0);
  ASSERT_EQ(z.db()->feature_joints()[z.db()->clips()[wz].skeleton].up, runtime::UpAxis::kPosZ);
  y.PlayClip(wy);
  z.PlayClip(wz);
  for (const double t : {0.0, 0.8, 1.9}) {
    SCOPED_TRACE(t);
    y.scene().set_time(t);
    z.scene().set_time(t);
    std::vector<Pose> py, pz;
    ASSERT_TRUE(y.scene().Evaluate(&py).ok());
    ASSERT_TRUE(z.scene().Evaluate(&pz).ok());
    ASSERT_EQ(py.size(), 1u);
    ASSERT_EQ(pz.size(), 1u);
    // The turned files have one more joint, the world above the hips.
    const std::vector<Eigen::Vector3f>&a = py[0].joints, &b = pz[0].joints;
    ASSERT_EQ(b.size(), a.size() + 1);
    float tallest = 0;
    for (size_t j = 0; j < a.size(); ++j) {
      EXPECT_NEAR(b[j + 1].y(), a[j].y(), 1e-3f) << j;
      tallest = std::max(tallest, a[j].y());
      const Eigen::Vector2f ga(a[j].x() - a[0].x(), a[j].z() - a[0].z());
      const Eigen::Vector2f gb(b[j + 1].x() - b[1].x(), b[j + 1].z() - b[1].z());
      EXPECT_NEAR(gb.norm(), ga.norm(), 1e-3f) << j;
    }
    EXPECT_GT(tallest, 100.0f);  // standing: the head well above the ground
  }
}

TEST_F(SampleApp, BakesAFolderInTheBackgroundThenOpensIt) {
  App app;
  const std::string out = ::testing::TempDir() + "/sample_app_baked.mocapdb";
  std::remove(out.c_str());
  app.StartBake(testing::Assets("bvh"), out);
  for (int i = 0; i < 6000 && app.baking(); ++i) {  // at most a minute
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    app.PollBake();
  }
  ASSERT_FALSE(app.baking());
  ASSERT_NE(app.db(), nullptr) << app.error;
  EXPECT_EQ(app.db_path(), out);
  size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(testing::Assets("bvh"))) {
    files += e.path().extension() == ".bvh";
  }
  EXPECT_EQ(app.db()->clips().size(), files);
  // A folder without motion files fails with a message, and nothing is opened in its place.
  app.StartBake(testing::Assets("generator"), out + ".2");
  for (int i = 0; i < 6000 && app.baking(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    app.PollBake();
  }
  EXPECT_FALSE(app.error.empty());
}

TEST_F(SampleApp, SampleDatabaseIsBakedOnFirstRunOnly) {
  const std::string path = ::testing::TempDir() + "/sample_app_first_run.mocapdb";
  std::filesystem::remove(path);
  App app;
  ASSERT_TRUE(app.OpenOrBakeSample(path, testing::Assets(""))) << app.error;
  ASSERT_NE(app.db(), nullptr);
  EXPECT_EQ(app.db()->clips().size(), 24u);  // bvh/ and gltf/ of the assets
  const auto baked = std::filesystem::last_write_time(path);
  App again;
  ASSERT_TRUE(again.OpenOrBakeSample(path, "/nonexistent/assets"));  // present: not baked again
  EXPECT_EQ(std::filesystem::last_write_time(path), baked);
  // Missing and unbakeable: an error, no database.
  App none;
  EXPECT_FALSE(none.OpenOrBakeSample(path + ".none", "/nonexistent/assets"));
  EXPECT_NE(none.error.find("cannot bake the sample database"), std::string::npos) << none.error;
}

}  // namespace
}  // namespace mocapdb::sample
