# The demo viewer: GLFW window, OpenGL 3.3 core, Dear ImGui (Debian's libimgui-dev, which ships
# its GLFW and OpenGL3 backends in libimgui.a). It uses the runtime for playback and search, the
# importers for query files and the baker's public Bake() for "bake a folder".
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET GLOBAL stb)
find_package(OpenGL REQUIRED COMPONENTS OpenGL)
find_package(Threads REQUIRED)

# The app's state and scene, without a window: what tests/sample_app checks.
add_library(mocapdb_sample_core STATIC app.cc matching.cc scene.cc)
target_include_directories(mocapdb_sample_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mocapdb_sample_core
  PUBLIC mocapdb::runtime mocapdb::importers
  PRIVATE mocapdb::baker Threads::Threads mocapdb_warnings)

add_executable(sample_app main.cc ui.cc renderer.cc)
target_link_libraries(sample_app PRIVATE
  mocapdb_sample_core CLI11::CLI11
  PkgConfig::IMGUI PkgConfig::GLFW PkgConfig::STB OpenGL::OpenGL ${CMAKE_DL_LIBS}
  mocapdb_warnings)
# Where the sample database comes from (and is baked to on first run).
target_compile_definitions(sample_app PRIVATE
  MOCAPDB_SAMPLE_ASSETS="${PROJECT_SOURCE_DIR}/assets"
  MOCAPDB_SAMPLE_DATABASE="${PROJECT_BINARY_DIR}/assets.mocapdb")
