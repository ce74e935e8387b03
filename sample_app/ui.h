// The app's Dear ImGui panel: database, playback, clip browser, search, results, stats, bake.
#pragma once

#include <imgui.h>

#include <string>

#include "app.h"

namespace mocapdb::sample {

struct UiState {
  std::string db_path, query_path, bake_folder, bake_out = "baked.mocapdb";
  ImGuiTextFilter clip_filter;
  int label_filter = -1;  // index into App::label_values(), or -1 for all
};

// Draws the panel at the window's left edge, `width` pixels wide and `height` high, and the
// stats over the viewport's top-right corner.
void DrawUi(App& app, UiState& ui, float width, float window_width, float height);

}  // namespace mocapdb::sample
