#include "mocapdb/importers/labels.h"

#include <filesystem>

#include "mocapdb/importers/file_io.h"

namespace mocapdb::importers {

using runtime::Label;
using runtime::Status;

namespace {

std::string NormalizedKey(const std::filesystem::path& p) {
  std::error_code ec;  // a folder that cannot be read: the path as written
  const std::filesystem::path canonical = std::filesystem::weakly_canonical(p, ec);
  return (ec ? p : canonical).lexically_normal().string();
}

// Splits one CSV record starting at *pos (which it advances past the record's line end).
Status ParseRecord(const std::string& text, size_t* pos, int* line, const std::string& file,
                   std::vector<std::string>* fields) {
  fields->assign(1, "");
  bool quoted = false;
  const int start_line = *line;
  size_t i = *pos;
  for (; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        fields->back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        if (c == '\n') ++*line;
        fields->back() += c;
      }
    } else if (c == '"' && fields->back().empty()) {
      quoted = true;
    } else if (c == ',') {
      fields->emplace_back();
    } else if (c == '\n') {
      ++*line;
      ++i;
      break;
    } else if (c != '\r') {
      fields->back() += c;
    }
  }
  if (quoted) {
    return Status::Error(file + ":" + std::to_string(start_line) + ": unterminated quoted field");
  }
  *pos = i;
  return Status::Ok();
}

}  // namespace

std::string LabelsCsvFor(const std::string& input, const std::string& given) {
  if (!given.empty()) return given;
  std::error_code ec;
  const std::filesystem::path candidate = std::filesystem::path(input) / "labels.csv";
  return std::filesystem::is_directory(input, ec) && std::filesystem::exists(candidate, ec)
             ? candidate.string()
             : std::string();
}

Status LabelTable::Load(const std::string& csv_path) {
  std::string text;
  if (Status s = ReadFile(csv_path, LabelLimits::kMaxFileBytes, &text); !s.ok()) return s;
  folder_ = std::filesystem::path(csv_path).parent_path().string();
  rows_.clear();
  // A UTF-8 byte order mark (spreadsheets write one: Excel's "CSV UTF-8") is not part of the
  // first column's name.
  size_t pos = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  int line = 1;
  std::vector<std::string> header, fields;
  if (Status s = ParseRecord(text, &pos, &line, csv_path, &header); !s.ok()) return s;
  int file_column = -1;
  for (size_t k = 0; k < header.size(); ++k) {
    if (header[k] == "file") file_column = static_cast<int>(k);
  }
  if (file_column < 0) return Status::Error(csv_path + ":1: header has no 'file' column");
  while (pos < text.size()) {
    const int record_line = line;
    if (Status s = ParseRecord(text, &pos, &line, csv_path, &fields); !s.ok()) return s;
    if (fields.size() == 1 && fields[0].empty()) continue;  // blank line
    if (fields.size() != header.size()) {
      return Status::Error(csv_path + ":" + std::to_string(record_line) + ": " +
                           std::to_string(fields.size()) + " fields, the header has " +
                           std::to_string(header.size()));
    }
    std::vector<Label> labels;
    for (size_t k = 0; k < header.size(); ++k) {
      if (static_cast<int>(k) != file_column) labels.push_back({header[k], fields[k]});
    }
    rows_[NormalizedKey(std::filesystem::path(folder_) / fields[file_column])] = std::move(labels);
  }
  return Status::Ok();
}

const std::vector<Label>* LabelTable::Find(const std::string& motion_path) const {
  const auto it = rows_.find(NormalizedKey(motion_path));
  return it == rows_.end() ? nullptr : &it->second;
}

}  // namespace mocapdb::importers
