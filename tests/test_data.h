#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace mocapdb::testing {

inline std::string SharedData(const std::string& sub) {
  return (std::filesystem::path(MOCAPDB_SHARED_DATA) / sub).string();
}
inline std::string Assets(const std::string& sub) {
  return (std::filesystem::path(MOCAPDB_ASSETS_DIR) / sub).string();
}
inline std::string TestData(const std::string& sub) {
  return (std::filesystem::path(MOCAPDB_TEST_DATA) / sub).string();
}
inline bool InCi() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string(ci) == "true";
}

}  // namespace mocapdb::testing

// Skips a test whose shared data is missing (with the path it looked for), but fails in CI,
// where ../shared/data is always present.
#define MOCAPDB_REQUIRE_SHARED_DATA(sub)                                                        \
  do {                                                                                          \
    const std::string mocapdb_path_ = ::mocapdb::testing::SharedData(sub);                      \
    if (!std::filesystem::exists(mocapdb_path_)) {                                              \
      if (::mocapdb::testing::InCi()) FAIL() << "shared data missing in CI: " << mocapdb_path_; \
      GTEST_SKIP() << "shared data not found at " << mocapdb_path_                              \
                   << " (set -DMOCAPDB_SHARED_DATA=...)";                                       \
    }                                                                                           \
  } while (0)
