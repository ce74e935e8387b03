#include "ui.h"

#include <imgui_stdlib.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

namespace mocapdb::sample {

namespace {

ImVec4 ToImGui(Color c) { return ImVec4(c.r, c.g, c.b, 1.0f); }

std::string LabelText(const std::vector<runtime::Label>& labels) {
  std::string s;
  for (const runtime::Label& l : labels) s += (s.empty() ? "" : ", ") + l.key + "=" + l.value;
  return s;
}

bool HasLabel(const std::vector<runtime::Label>& labels, const std::string& key_value) {
  for (const runtime::Label& l : labels) {
    if (l.key + "=" + l.value == key_value) return true;
  }
  return false;
}

std::string Megabytes(uint64_t bytes) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.2f MB", double(bytes) / 1e6);
  return text;
}

void DatabaseSection(App& app, UiState& ui) {
  ImGui::InputText("##db", &ui.db_path);
  ImGui::SameLine();
  if (ImGui::Button("Open") && !ui.db_path.empty()) app.OpenDatabase(ui.db_path);
  if (const runtime::Database* db = app.db()) {
    ImGui::TextWrapped("%s: %zu clips, %zu groups, %zu skeletons", app.db_path().c_str(),
                       db->clips().size(), db->groups().size(), db->skeletons().size());
  } else {
    ImGui::TextDisabled("no database open");
  }
  if (!app.error.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.35f, 0.3f, 1.0f));
    ImGui::TextWrapped("%s", app.error.c_str());
    ImGui::PopStyleColor();
    if (ImGui::SmallButton("Dismiss")) app.error.clear();
  }
}

void PlaybackSection(App& app) {
  Scene& scene = app.scene();
  const runtime::Database* db = app.db();
  if (app.showing_results) {
    ImGui::Text("Query %s and %zu results", app.query_name().c_str(), app.hits().size());
  } else if (db != nullptr && app.playing_clip >= 0) {
    ImGui::Text("Playing %s", db->clips()[size_t(app.playing_clip)].name.c_str());
  } else {
    ImGui::TextDisabled("nothing playing");
  }
  if (ImGui::Button(app.playing ? "Pause" : "Play")) app.playing = !app.playing;
  ImGui::SameLine();
  ImGui::Checkbox("Loop", &app.loop);
  ImGui::SameLine();
  ImGui::Checkbox("In place", &scene.in_place);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(120);
  float speed = float(app.speed);
  if (ImGui::SliderFloat("Speed", &speed, 0.1f, 3.0f, "%.2fx")) app.speed = speed;
  float t = float(scene.time());
  ImGui::SetNextItemWidth(-1);
  if (ImGui::SliderFloat("##time", &t, 0.0f, float(scene.duration()), "%.2f s")) {
    scene.set_time(t);
  }
  // The query's frame range is picked on the scrub bar of the clip playing alone.
  if (!app.showing_results && db != nullptr && app.playing_clip >= 0) {
    const runtime::DatabaseClip& c = db->clips()[size_t(app.playing_clip)];
    const uint32_t frame = uint32_t(std::lround(scene.time() / c.frame_time));
    ImGui::Text("Frame %u   range [%u, %u)", frame, app.range_begin, app.range_end);
    ImGui::SameLine();
    if (ImGui::SmallButton("Set start")) app.range_begin = std::min(frame, app.range_end - 1);
    ImGui::SameLine();
    if (ImGui::SmallButton("Set end")) app.range_end = std::max(frame + 1, app.range_begin + 1);
  }
  if (app.showing_results) {
    int sync = app.sync == SyncMode::kMatchedRange ? 0 : 1;
    ImGui::SetNextItemWidth(200);
    if (ImGui::Combo("Sync", &sync, "matched range (DTW)\0plain time\0")) {
      app.sync = sync == 0 ? SyncMode::kMatchedRange : SyncMode::kPlainTime;
      scene.set_sync(app.sync);
    }
  }
}

// Motion matching: the clip playing goes on, at its end, with the best continuation.
void MatchingSection(App& app) {
  bool on = app.matching();
  if (ImGui::Checkbox("At a clip's end, go on with the best match", &on)) {
    if (on) {
      app.StartMatching();
    } else {
      app.StopMatching();
    }
  }
  MotionMatching& m = app.motion_matching();
  float lead = float(m.lead);
  ImGui::SetNextItemWidth(200);
  if (ImGui::SliderFloat("Choose (s before the end)", &lead, 0.1f, 2.0f, "%.2f s")) m.lead = lead;
  ImGui::Checkbox("Steer", &m.steer);
  ImGui::SameLine();
  float turn = float(m.steer_turn);
  ImGui::SetNextItemWidth(150);
  if (ImGui::SliderFloat("turn (deg/s, left +)", &turn, -90.0f, 90.0f, "%.0f")) m.steer_turn = turn;
  const runtime::Database* db = app.db();
  if (db == nullptr || m.transitions().empty()) return;
  ImGui::Text("%zu transitions; last lookup %.3f ms", m.transitions().size(),
              m.last_match().search_ms);
  const ImGuiTableFlags flags =
      ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerV | ImGuiTableFlags_ScrollY;
  if (ImGui::BeginTable("transitions", 4, flags, ImVec2(0, 110))) {
    ImGui::TableSetupScrollFreeze(0, 1);
    ImGui::TableSetupColumn("From (frame)");
    ImGui::TableSetupColumn("To (frame)");
    ImGui::TableSetupColumn("DTW", ImGuiTableColumnFlags_WidthFixed, 56);
    ImGui::TableSetupColumn("deg/s", ImGuiTableColumnFlags_WidthFixed, 44);
    ImGui::TableHeadersRow();
    for (auto it = m.transitions().rbegin(); it != m.transitions().rend(); ++it) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::Text("%s (%u)", db->clips()[it->from_clip].name.c_str(), it->from_frame);
      ImGui::TableNextColumn();
      ImGui::Text("%s (%u)", db->clips()[it->to_clip].name.c_str(), it->to_frame);
      ImGui::TableNextColumn();
      if (std::isinf(it->cost)) {
        ImGui::TextDisabled("loop");
      } else {
        ImGui::Text("%.3g", it->cost);
      }
      ImGui::TableNextColumn();
      ImGui::Text("%.0f", it->turn);
    }
    ImGui::EndTable();
  }
}

void ClipBrowser(App& app, UiState& ui) {
  const runtime::Database* db = app.db();
  if (db == nullptr) return;
  ui.clip_filter.Draw("Name filter", 200);
  const std::vector<std::string>& labels = app.label_values();
  const char* current = ui.label_filter < 0 ? "any label" : labels[size_t(ui.label_filter)].c_str();
  ImGui::SetNextItemWidth(200);
  if (ImGui::BeginCombo("Label", current)) {
    if (ImGui::Selectable("any label", ui.label_filter < 0)) ui.label_filter = -1;
    for (size_t i = 0; i < labels.size(); ++i) {
      if (ImGui::Selectable(labels[i].c_str(), ui.label_filter == int(i))) ui.label_filter = int(i);
    }
    ImGui::EndCombo();
  }
  std::vector<int> shown;
  for (size_t i = 0; i < db->clips().size(); ++i) {
    const runtime::DatabaseClip& c = db->clips()[i];
    if (!ui.clip_filter.PassFilter(c.name.c_str())) continue;
    if (ui.label_filter >= 0 && !HasLabel(c.labels, labels[size_t(ui.label_filter)])) continue;
    shown.push_back(int(i));
  }
  const ImGuiTableFlags flags = ImGuiTableFlags_ScrollY | ImGuiTableFlags_RowBg |
                                ImGuiTableFlags_BordersInnerV | ImGuiTableFlags_Resizable;
  if (ImGui::BeginTable("clips", 3, flags, ImVec2(0, 170))) {
    ImGui::TableSetupScrollFreeze(0, 1);
    ImGui::TableSetupColumn("Clip");
    ImGui::TableSetupColumn("Labels");
    ImGui::TableSetupColumn("Seconds", ImGuiTableColumnFlags_WidthFixed, 56);
    ImGui::TableHeadersRow();
    ImGuiListClipper clipper;
    clipper.Begin(int(shown.size()));
    while (clipper.Step()) {
      for (int row = clipper.DisplayStart; row < clipper.DisplayEnd; ++row) {
        const int i = shown[size_t(row)];
        const runtime::DatabaseClip& c = db->clips()[size_t(i)];
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        const bool selected = !app.showing_results && app.playing_clip == i;
        if (ImGui::Selectable(c.name.c_str(), selected, ImGuiSelectableFlags_SpanAllColumns)) {
          app.PlayClip(i);
        }
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(LabelText(c.labels).c_str());
        ImGui::TableNextColumn();
        ImGui::Text("%.1f", c.frame_count > 1 ? (c.frame_count - 1) * c.frame_time : 0.0);
      }
    }
    ImGui::EndTable();
  }
}

void SearchSection(App& app, UiState& ui) {
  int source = int(app.source);
  ImGui::RadioButton("clip playing", &source, int(QuerySource::kPlayingClip));
  ImGui::SameLine();
  ImGui::RadioButton("its range", &source, int(QuerySource::kClipRange));
  ImGui::SameLine();
  ImGui::RadioButton("file", &source, int(QuerySource::kFile));
  app.source = QuerySource(source);
  if (app.source == QuerySource::kFile) {
    ImGui::SetNextItemWidth(-60);
    ImGui::InputText("##query", &ui.query_path);
    ImGui::SameLine();
    if (ImGui::Button("Load") && !ui.query_path.empty()) app.LoadQueryFile(ui.query_path);
    if (const runtime::Clip* c = app.query_file_clip()) {
      ImGui::Text("%s: %d frames", c->name.c_str(), c->frame_count);
    }
  }
  int method = int(app.options.method);
  ImGui::SetNextItemWidth(200);
  ImGui::Combo("Method", &method, "proposed\0non-filtering\0non-DTW\0non-compression\0");
  app.options.method = runtime::SearchMethod(method);
  float group = float(app.options.group_threshold), clip = float(app.options.clip_threshold);
  ImGui::SetNextItemWidth(200);
  if (ImGui::SliderFloat("FilterThrLel1", &group, 0.0f, 1.0f)) app.options.group_threshold = group;
  ImGui::SetNextItemWidth(200);
  if (ImGui::SliderFloat("FilterThrLel2", &clip, 0.0f, 1.0f)) app.options.clip_threshold = clip;
  ImGui::SetNextItemWidth(200);
  ImGui::SliderInt("Top K", &app.options.top_k, 1, 20);
  ImGui::Checkbox("Leave the query clip out", &app.exclude_query_clip);
  if (ImGui::Button("Search", ImVec2(120, 0))) app.RunSearch();
  if (app.searched() && !app.showing_results) {
    ImGui::SameLine();
    if (ImGui::Button("Show all results")) app.PlayResults();
  }
  if (!app.searched() || app.db() == nullptr) return;
  const runtime::Database& db = *app.db();
  const ImGuiTableFlags flags =
      ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerV | ImGuiTableFlags_ScrollY;
  if (ImGui::BeginTable("results", 6, flags, ImVec2(0, 150))) {
    ImGui::TableSetupScrollFreeze(0, 1);
    ImGui::TableSetupColumn("#", ImGuiTableColumnFlags_WidthFixed, 22);
    ImGui::TableSetupColumn("Clip");
    ImGui::TableSetupColumn("Labels");
    ImGui::TableSetupColumn("EigenDis", ImGuiTableColumnFlags_WidthFixed, 56);
    ImGui::TableSetupColumn("DTW", ImGuiTableColumnFlags_WidthFixed, 56);
    ImGui::TableSetupColumn("Frames", ImGuiTableColumnFlags_WidthFixed, 70);
    ImGui::TableHeadersRow();
    for (size_t i = 0; i < app.hits().size(); ++i) {
      const runtime::SearchHit& h = app.hits()[i];
      const runtime::DatabaseClip& c = db.clips()[h.clip];
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextColored(ToImGui(i < 3 ? kBestColor : kOtherColor), "%zu", i + 1);
      ImGui::TableNextColumn();
      if (ImGui::Selectable(c.name.c_str(), false, ImGuiSelectableFlags_SpanAllColumns)) {
        app.PlayResult(i);
      }
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(LabelText(c.labels).c_str());
      ImGui::TableNextColumn();
      ImGui::Text("%.3f", h.score);
      ImGui::TableNextColumn();
      if (std::isnan(h.dtw)) {
        ImGui::TextDisabled("-");
      } else {
        ImGui::Text("%.3g", h.dtw);
      }
      ImGui::TableNextColumn();
      ImGui::Text("%u-%u", h.start_frame, h.end_frame);
    }
    ImGui::EndTable();
  }
}

void StatsSection(const App& app) {
  if (app.searched()) {
    const runtime::SearchStats& s = app.stats();
    ImGui::Text("Last search: %.2f ms", s.total_ms);
    ImGui::Text("  group filter %.3f ms: %u of %u groups pass", s.group_filter_ms, s.groups_passed,
                s.groups);
    ImGui::Text("  clip filter  %.3f ms: %u of %u clips pass", s.clip_filter_ms, s.clips_passed,
                s.clips_scored);
    ImGui::Text("  bounds %.3f ms: %u clips skipped undecoded", s.bounds_ms, s.clips_bounded);
    ImGui::Text("  decode %.3f ms, features %.3f ms", s.decode_ms, s.features_ms);
    ImGui::Text("  DTW %.3f ms: %u clips matched", s.dtw_ms, s.clips_matched);
  }
  if (const runtime::Database* db = app.db()) {
    uint64_t original = 0, compressed = 0;
    for (const runtime::DatabaseClip& c : db->clips()) {
      original += c.original_bytes;
      compressed += c.data_size;
    }
    ImGui::Text("Source files %s, database %s (%.1f%%)", Megabytes(original).c_str(),
                Megabytes(db->file_size()).c_str(),
                original ? 100.0 * double(db->file_size()) / double(original) : 0.0);
    ImGui::Text("Compressed clips %s", Megabytes(compressed).c_str());
    const runtime::Database::Stats io = db->stats();
    ImGui::Text("Decoded-clip cache %s of %s", Megabytes(io.cache_bytes).c_str(),
                Megabytes(io.cache_budget).c_str());
    ImGui::Text("  %llu decodes, %llu cache hits, %llu evictions",
                static_cast<unsigned long long>(io.decodes),
                static_cast<unsigned long long>(io.cache_hits),
                static_cast<unsigned long long>(io.evictions));
    ImGui::Text("  %llu reads, %s read", static_cast<unsigned long long>(io.reads),
                Megabytes(io.bytes_read).c_str());
  }
  ImGui::Text("%.1f ms per frame, %zu skeletons",
              1000.0f / std::max(ImGui::GetIO().Framerate, 1e-3f), app.scene_track_count());
}

void BakeSection(App& app, UiState& ui) {
  ImGui::InputText("Folder", &ui.bake_folder);
  // A small folder picker: the sub-folders of the one typed, click to descend.
  std::error_code ec;
  const std::filesystem::path folder = ui.bake_folder.empty() ? "." : ui.bake_folder;
  if (std::filesystem::is_directory(folder, ec)) {
    ImGui::BeginChild("folders", ImVec2(0, 80), true);
    if (ImGui::Selectable(".."))
      ui.bake_folder = std::filesystem::absolute(folder, ec).parent_path().string();
    // increment(ec), not ++ (which throws when an entry cannot be read).
    for (std::filesystem::directory_iterator it(folder, ec), end; !ec && it != end;
         it.increment(ec)) {
      std::error_code dir_ec;
      if (!it->is_directory(dir_ec)) continue;
      if (ImGui::Selectable(it->path().filename().string().c_str()))
        ui.bake_folder = it->path().string();
    }
    ImGui::EndChild();
  }
  ImGui::InputText("Output", &ui.bake_out);
  if (app.baking()) {
    ImGui::ProgressBar(app.bake_progress());
  } else if (ImGui::Button("Bake and open") && !ui.bake_folder.empty() && !ui.bake_out.empty()) {
    app.StartBake(ui.bake_folder, ui.bake_out);
  }
}

}  // namespace

void DrawUi(App& app, UiState& ui, float width, float window_width, float height) {
  ImGui::SetNextWindowPos(ImVec2(0, 0));
  ImGui::SetNextWindowSize(ImVec2(width, height));
  ImGui::SetNextWindowBgAlpha(1.0f);
  const ImGuiWindowFlags flags =
      ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse;
  ImGui::Begin("mocapdb", nullptr, flags);
  DatabaseSection(app, ui);
  if (ImGui::CollapsingHeader("Playback", ImGuiTreeNodeFlags_DefaultOpen)) PlaybackSection(app);
  if (app.matching()) ImGui::SetNextItemOpen(true, ImGuiCond_Once);
  if (ImGui::CollapsingHeader("Motion matching")) MatchingSection(app);
  if (ImGui::CollapsingHeader("Clips", ImGuiTreeNodeFlags_DefaultOpen)) ClipBrowser(app, ui);
  if (ImGui::CollapsingHeader("Search", ImGuiTreeNodeFlags_DefaultOpen)) SearchSection(app, ui);
  if (ImGui::CollapsingHeader("Bake a folder")) BakeSection(app, ui);
  ImGui::End();
  // Stats float over the viewport's top-right corner, as in engine samples.
  ImGui::SetNextWindowPos(ImVec2(window_width - 8, 8), ImGuiCond_Always, ImVec2(1, 0));
  ImGui::SetNextWindowBgAlpha(0.75f);
  ImGui::Begin("Stats", nullptr,
               ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize |
                   ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoFocusOnAppearing |
                   ImGuiWindowFlags_NoNav);
  StatsSection(app);
  ImGui::End();
}

}  // namespace mocapdb::sample
