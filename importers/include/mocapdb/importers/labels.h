#pragma once

#include <map>
#include <string>
#include <vector>

#include "mocapdb/runtime/clip.h"
#include "mocapdb/runtime/status.h"

namespace mocapdb::importers {

// Labels from a CSV file with a header row: one column named "file" (a path relative to the CSV's
// folder) and any others, each of which becomes a label key (e.g. content, style, take). Fields may
// be quoted ("a, b" and "" for a quote), as RFC 4180 has it.
// The labels CSV for one input path: `given` if not empty, else labels.csv inside the input when
// it is a folder that has one, else "" (no labels).
std::string LabelsCsvFor(const std::string& input, const std::string& given);

struct LabelLimits {
  static constexpr uint64_t kMaxFileBytes = uint64_t{256} << 20;  // docs/limits.md
};

class LabelTable {
 public:
  runtime::Status Load(const std::string& csv_path);

  // Labels for a motion file, matched by its path relative to the CSV's folder; nullptr if none.
  const std::vector<runtime::Label>* Find(const std::string& motion_path) const;
  size_t size() const { return rows_.size(); }

 private:
  std::string folder_;
  std::map<std::string, std::vector<runtime::Label>> rows_;
};

}  // namespace mocapdb::importers
