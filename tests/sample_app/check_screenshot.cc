// Checks a sample_app screenshot: its size, the UI panel at the left, and in the viewport the
// bone colors of the paper's Figure 3 (query red, best three blue, other results green).
// Usage: check_screenshot FILE.png WIDTH HEIGHT PANEL_WIDTH [COLOR...], COLOR one of red, blue,
// green (must be there) or no-red, no-blue, no-green (must not).
#include <stb_image.h>

#include <cstdio>
#include <cstdlib>
#include <string>

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: %s FILE.png WIDTH HEIGHT PANEL_WIDTH [red] [blue] [green]\n",
                 argv[0]);
    return 2;
  }
  int w = 0, h = 0, n = 0;
  unsigned char* pixels = stbi_load(argv[1], &w, &h, &n, 3);
  if (pixels == nullptr) {
    std::fprintf(stderr, "check_screenshot: cannot read %s: %s\n", argv[1], stbi_failure_reason());
    return 1;
  }
  const int want_w = std::atoi(argv[2]), want_h = std::atoi(argv[3]), panel = std::atoi(argv[4]);
  bool ok = true;
  if (w != want_w || h != want_h) {
    std::fprintf(stderr, "check_screenshot: %dx%d, expected %dx%d\n", w, h, want_w, want_h);
    ok = false;
  }
  long red = 0, blue = 0, green = 0, panel_dark = 0, panel_text = 0, panel_pixels = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const unsigned char* p = &pixels[(size_t(y) * w + x) * 3];
      const int r = p[0], g = p[1], b = p[2];
      if (x < panel) {
        ++panel_pixels;
        panel_dark += r <= 30 && g <= 30 && b <= 30;  // ImGui's dark window background
        panel_text += r >= 200 && g >= 200 && b >= 200;
        continue;
      }
      red += r >= 90 && r > 2 * g && r > 2 * b;
      blue += b >= 90 && 10 * b > 18 * r && 10 * b > 13 * g;
      green += g >= 90 && g > 2 * r && 10 * g > 18 * b;
    }
  }
  stbi_image_free(pixels);
  std::printf(
      "check_screenshot: %dx%d, panel %ld%% dark with %ld text pixels, viewport red %ld, "
      "blue %ld, green %ld pixels\n",
      w, h, panel_pixels ? 100 * panel_dark / panel_pixels : 0, panel_text, red, blue, green);
  if (panel_pixels == 0 || panel_dark * 2 < panel_pixels || panel_text < 500) {
    std::fprintf(stderr, "check_screenshot: no UI panel at the left\n");
    ok = false;
  }
  const long kMinimum = 150;  // a skeleton covers thousands; noise and antialiasing far fewer
  for (int i = 5; i < argc; ++i) {
    std::string want = argv[i];
    const bool absent = want.rfind("no-", 0) == 0;
    if (absent) want = want.substr(3);
    const long count = want == "red" ? red : want == "blue" ? blue : want == "green" ? green : -1;
    if (count < 0) {
      std::fprintf(stderr, "check_screenshot: unknown color %s\n", argv[i]);
      ok = false;
    } else if (!absent && count < kMinimum) {
      std::fprintf(stderr, "check_screenshot: too few %s pixels (%ld)\n", want.c_str(), count);
      ok = false;
    } else if (absent && count >= kMinimum) {
      std::fprintf(stderr, "check_screenshot: %ld %s pixels, expected none\n", count, want.c_str());
      ok = false;
    }
  }
  return ok ? 0 : 1;
}
