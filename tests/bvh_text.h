// BVH text for tests: a one-joint take printed from doubles.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

namespace mocapdb::testing {

// A root with six channels and `frames` lines of doubles printed with `spec` ("%.6f", as
// Blender's exporter writes them; "%.18e", as numpy's savetxt does): rotations in degrees up to
// 170, positions up to 120, so that "%.6f" tokens have 8 or 9 digits, more than a float32 keeps.
// With `rotations`, the three rotations are printed with it (positions with `spec`).
inline std::string DoublePrintedBvh(int frames, const char* spec = "%.6f",
                                    const char* rotations = nullptr) {
  std::string text =
      "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0.000000 0.000000 0.000000\n\tCHANNELS 6 Xposition "
      "Yposition Zposition Zrotation Xrotation Yrotation\n\tEnd Site\n\t{\n\t\tOFFSET 0.000000 "
      "10.000000 0.000000\n\t}\n}\nMOTION\nFrames: " +
      std::to_string(frames) + "\nFrame Time: 0.033333\n";
  for (int f = 0; f < frames; ++f) {
    const double t = f / 30.0;
    const double values[6] = {120.0 * std::sin(t),
                              95.0 + 3.0 * std::sin(5.1 * t),
                              -40.0 * t,
                              170.0 * std::sin(0.7 * t + 1),
                              -33.3 * std::cos(2.3 * t),
                              88.8 * std::sin(1.9 * t + 0.4)};
    for (int c = 0; c < 6; ++c) {
      char token[64];
      std::snprintf(token, sizeof(token), c >= 3 && rotations != nullptr ? rotations : spec,
                    values[c]);
      text += token;
      text += c < 5 ? " " : "\n";
    }
  }
  return text;
}

}  // namespace mocapdb::testing
