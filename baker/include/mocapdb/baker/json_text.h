// The tools' JSON text (`--json`, the benches' result files).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace mocapdb::baker {

// Clip names come from file names, and a Linux file name is bytes, not necessarily UTF-8 (a
// Latin-1 "café.bvh"): bytes that are not UTF-8 are written as U+FFFD instead of the exception
// nlohmann's strict dump throws, which ended the tool after its work was done.
inline std::string JsonText(const nlohmann::json& j) {
  return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace mocapdb::baker
