// sample_app: a database's clips, playback and the three-step search in one window (GLFW,
// OpenGL 3.3 core, Dear ImGui). With --screenshot it renders a few frames, writes a PNG and
// exits, which is how CI checks it under Xvfb; --measure-frames prints frame times.

#define GL_GLEXT_PROTOTYPES
#include <GL/glcorearb.h>
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "app.h"
#include "renderer.h"
#include "ui.h"

namespace {

using namespace mocapdb;  // NOLINT: a program, not a header

struct Args {
  std::string database, screenshot, query, query_frames, query_file, method = "proposed";
  int width = 1280, height = 720, frames = 8, measure_frames = 0, top = 5;
  double time = 0, group_threshold = 0.2, clip_threshold = 0.45, match = -1;
  bool search = false;
};

// "A:B" into a frame range; false if malformed.
bool ParseRange(const std::string& text, uint32_t* begin, uint32_t* end) {
  unsigned a = 0, b = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%u:%u%c", &a, &b, &tail) != 2 || b <= a) return false;
  *begin = a;
  *end = b;
  return true;
}

// What the command line asks for before the first frame (clip, query, search).
bool Prepare(const Args& a, sample::App& app) {
  if (!a.query.empty() && app.db() != nullptr) {
    const int clip = app.db()->FindClip(a.query);
    if (clip < 0) {
      app.Report("--query: no clip '" + a.query + "' in the database");
      return false;
    }
    app.PlayClip(clip);
    if (!a.query_frames.empty()) {
      if (!ParseRange(a.query_frames, &app.range_begin, &app.range_end)) {
        app.Report("--query-frames '" + a.query_frames + "': expected A:B with A < B");
        return false;
      }
      app.source = sample::QuerySource::kClipRange;
    }
  }
  if (!a.query_file.empty() && !app.LoadQueryFile(a.query_file)) return false;
  if (!runtime::ParseSearchMethod(a.method, &app.options.method)) {
    app.Report("--method '" + a.method + "': expected proposed, nofilter, nodtw or nocompress");
    return false;
  }
  app.options.top_k = a.top;
  app.options.group_threshold = a.group_threshold;
  app.options.clip_threshold = a.clip_threshold;
  if (a.search && !app.RunSearch()) return false;
  app.scene().set_time(a.time);
  if (a.match >= 0) {  // motion matching, played for a.match seconds at 60 Hz first
    if (!app.StartMatching()) return false;
    for (int i = 0; i < int(a.match * 60) && app.matching(); ++i) app.Update(1.0 / 60);
  }
  return true;
}

void PrintFrameTimes(std::vector<double> ms, size_t skeletons) {
  if (ms.empty()) return;
  const size_t worst = size_t(std::max_element(ms.begin(), ms.end()) - ms.begin());
  std::sort(ms.begin(), ms.end());
  double sum = 0;
  for (double m : ms) sum += m;
  std::printf(
      "frame time over %zu frames, %zu skeletons: mean %.2f ms, p50 %.2f ms, p99 %.2f ms, max "
      "%.2f ms (frame %zu)\n",
      ms.size(), skeletons, sum / double(ms.size()), ms[ms.size() / 2],
      ms[std::min(ms.size() - 1, ms.size() * 99 / 100)], ms.back(), worst + 1);
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App cli{"mocapdb sample app: playback and search of a motion database"};
  cli.add_option("database", a.database,
                 "Database file (default: the sample database, baked from assets/ if missing)");
  cli.add_option("--screenshot", a.screenshot, "Render --frames frames, write this PNG, exit");
  cli.add_option("--frames", a.frames, "Frames rendered before the screenshot")
      ->check(CLI::Range(1, 10000));
  cli.add_option("--width", a.width, "Window width")->check(CLI::Range(320, 8192));
  cli.add_option("--height", a.height, "Window height")->check(CLI::Range(240, 8192));
  cli.add_option("--query", a.query, "Play this clip of the database (the query)");
  cli.add_option("--query-frames", a.query_frames, "Frames A:B of --query as the query");
  cli.add_option("--query-file", a.query_file, "A BVH or glTF file as the query");
  cli.add_flag("--search", a.search, "Run the search before the first frame");
  cli.add_option("--method", a.method, "proposed | nofilter | nodtw | nocompress");
  cli.add_option("--top", a.top, "Number of results")->check(CLI::Range(1, 100));
  cli.add_option("--group-threshold", a.group_threshold, "FilterThrLel1");
  cli.add_option("--clip-threshold", a.clip_threshold, "FilterThrLel2");
  cli.add_option("--time", a.time, "Playback time (seconds) of the first frame");
  cli.add_option("--match", a.match,
                 "Motion matching on the clip playing, played this many seconds first")
      ->check(CLI::Range(0.0, 3600.0));
  cli.add_option("--measure-frames", a.measure_frames,
                 "Render this many frames as fast as possible, print frame times, exit")
      ->check(CLI::Range(1, 100000));
  CLI11_PARSE(cli, argc, argv);

  if (!glfwInit()) {
    std::fprintf(stderr, "sample_app: cannot initialize GLFW (no display?)\n");
    return 1;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  const bool offline = !a.screenshot.empty() || a.measure_frames > 0;
  if (offline) glfwWindowHint(GLFW_VISIBLE, GLFW_FALSE);
  GLFWwindow* window = glfwCreateWindow(a.width, a.height, "mocapdb", nullptr, nullptr);
  if (window == nullptr) {
    std::fprintf(stderr, "sample_app: cannot create an OpenGL 3.3 core window\n");
    glfwTerminate();
    return 1;
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(offline ? 0 : 1);
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename =
      nullptr;  // the layout is fixed; no imgui.ini beside the user's files
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForOpenGL(window, true);
  ImGui_ImplOpenGL3_Init("#version 330 core");

  int exit_code = 0;
  {
    sample::Renderer renderer;
    if (runtime::Status s = renderer.Init(); !s.ok()) {
      std::fprintf(stderr, "sample_app: %s\n", s.message().c_str());
      exit_code = 1;
    }
    sample::App app;
    sample::UiState ui;
    const bool opened = a.database.empty()
                            ? app.OpenOrBakeSample(MOCAPDB_SAMPLE_DATABASE, MOCAPDB_SAMPLE_ASSETS)
                            : app.OpenDatabase(a.database);
    ui.db_path = app.db_path();
    ui.bake_folder = MOCAPDB_SAMPLE_ASSETS;
    if (opened) Prepare(a, app);
    if (!a.query_file.empty()) ui.query_path = a.query_file;

    sample::OrbitCamera camera;
    uint64_t framed = ~uint64_t{0};
    std::vector<sample::Pose> poses;
    std::vector<double> frame_ms;
    auto last = std::chrono::steady_clock::now();
    for (int frame = 0; exit_code == 0 && !glfwWindowShouldClose(window); ++frame) {
      glfwPollEvents();
      const auto now = std::chrono::steady_clock::now();
      const double dt = std::chrono::duration<double>(now - last).count();
      last = now;
      if (a.measure_frames > 0 && frame > 0) frame_ms.push_back(dt * 1000.0);
      // Screenshots advance a fixed step, so the picture does not depend on the machine's speed.
      app.Update(a.screenshot.empty() ? std::min(dt, 0.1) : 1.0 / 60.0);

      int fb_width = 0, fb_height = 0;
      glfwGetFramebufferSize(window, &fb_width, &fb_height);
      const float panel = std::min(460.0f, 0.45f * float(fb_width));
      ImGui_ImplOpenGL3_NewFrame();
      ImGui_ImplGlfw_NewFrame();
      ImGui::NewFrame();
      sample::DrawUi(app, ui, panel, float(fb_width), float(fb_height));
      ImGui::Render();

      // The viewport is the window right of the panel: drag to orbit, wheel to zoom.
      const ImGuiIO& io = ImGui::GetIO();
      if (!io.WantCaptureMouse && io.MousePos.x > panel) {
        if (ImGui::IsMouseDragging(ImGuiMouseButton_Left)) {
          camera.Orbit(io.MouseDelta.x, io.MouseDelta.y);
        }
        if (io.MouseWheel != 0) camera.Zoom(io.MouseWheel);
      }
      if (app.scene().generation() != framed) {
        camera.Frame(app.scene().bounds());
        framed = app.scene().generation();
      }
      if (runtime::Status s = app.scene().Evaluate(&poses); !s.ok()) {
        app.Report("playback: " + s.message());
        app.scene().Clear();
      }
      glViewport(0, 0, fb_width, fb_height);
      glClearColor(0.16f, 0.17f, 0.19f, 1.0f);
      glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
      renderer.Draw(camera, poses, app.scene().bounds(), int(panel), 0, fb_width - int(panel),
                    fb_height);
      ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
      if (!a.screenshot.empty() && frame + 1 >= a.frames) {
        if (runtime::Status s = sample::WriteFramebufferPng(a.screenshot, fb_width, fb_height);
            !s.ok()) {
          std::fprintf(stderr, "sample_app: %s\n", s.message().c_str());
          exit_code = 1;
        } else {
          std::printf("sample_app: wrote %s (%dx%d, UI panel %d px)\n", a.screenshot.c_str(),
                      fb_width, fb_height, int(panel));
        }
        break;
      }
      if (a.measure_frames > 0 && int(frame_ms.size()) >= a.measure_frames) {
        PrintFrameTimes(frame_ms, poses.size());
        break;
      }
      glfwSwapBuffers(window);
    }
  }
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(window);
  glfwTerminate();
  return exit_code;
}
