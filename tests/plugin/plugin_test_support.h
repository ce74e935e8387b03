// What the plugin's test files share: a temporary folder and the bundled assets baked once.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "mocapdb/baker/bake.h"
#include "test_data.h"

namespace mocapdb::plugin_testing {

inline std::string Temp(const std::string& name) { return ::testing::TempDir() + "/" + name; }

// The bundled assets baked once for all tests of the executable.
inline const std::string& AssetsDb() {
  static const std::string path = [] {
    const std::string p = Temp("plugin_assets.mocapdb");
    mocapdb::baker::BakeStats stats;
    EXPECT_TRUE(mocapdb::baker::Bake({mocapdb::testing::Assets("")}, p, {}, &stats).ok());
    return p;
  }();
  return path;
}

}  // namespace mocapdb::plugin_testing
