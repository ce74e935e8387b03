// BVH parsing. One pass over the text with a cursor that tracks line numbers; the hierarchy is
// parsed without recursion (an explicit stack), so nesting depth cannot overflow the call stack.

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <vector>

#include "bvh_text.h"
#include "mocapdb/importers/bvh.h"
#include "mocapdb/importers/file_io.h"

namespace mocapdb::importers {

using runtime::ChannelType;
using runtime::Skeleton;

namespace {

// Keywords and channel names match whatever their case ("End site", "XRotation": exporters
// differ); the header is kept as written, so the text comes back the same.
bool SameWord(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }
bool IsSpace(char c) { return IsBlank(c) || c == '\n'; }

class Cursor {
 public:
  // A UTF-8 byte order mark (some Windows tools write one) is skipped; the header keeps it.
  Cursor(std::string_view text, std::string_view file)
      : text_(text), file_(file), pos_(text.starts_with("\xEF\xBB\xBF") ? 3 : 0) {}

  struct Mark {
    size_t pos;
    int line;
  };
  Mark mark() const { return {pos_, line_}; }
  void Restore(Mark m) {
    pos_ = m.pos;
    line_ = m.line;
  }
  size_t pos() const { return pos_; }
  int line() const { return line_; }
  bool at_end() const { return pos_ >= text_.size(); }
  size_t remaining() const { return text_.size() - pos_; }

  void SkipSpace() {
    while (pos_ < text_.size() && IsSpace(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  void SkipBlanks() {
    while (pos_ < text_.size() && IsBlank(text_[pos_])) ++pos_;
  }
  // Next whitespace-delimited word, or empty at end of text.
  std::string_view Word() {
    SkipSpace();
    const size_t start = pos_;
    while (pos_ < text_.size() && !IsSpace(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }
  // Word on the current line only (empty at a line end).
  std::string_view WordOnLine() {
    SkipBlanks();
    const size_t start = pos_;
    while (pos_ < text_.size() && !IsSpace(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }
  // The rest of the current line, trimmed; the cursor stays before the line end.
  std::string_view RestOfLine() {
    SkipBlanks();
    const size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    size_t stop = pos_;
    while (stop > start && IsBlank(text_[stop - 1])) --stop;
    return text_.substr(start, stop - start);
  }
  // True (and consumes it) if only blanks remain on this line.
  bool EndOfLine() {
    SkipBlanks();
    if (pos_ >= text_.size()) return true;
    if (text_[pos_] != '\n') return false;
    ++pos_;
    ++line_;
    return true;
  }

  Status Error(const std::string& what) const {
    return Status::Error(std::string(file_) + ":" + std::to_string(line_) + ": " + what);
  }
  Status Expect(std::string_view keyword) {
    const std::string_view w = Word();
    if (SameWord(w, keyword)) return Status::Ok();
    return Error("expected '" + std::string(keyword) + "', got " + Quote(w));
  }
  static std::string Quote(std::string_view w) {
    if (w.empty()) return "end of file";
    constexpr size_t kShown = 40;
    return "'" + std::string(w.substr(0, kShown)) + (w.size() > kShown ? "...'" : "'");
  }

 private:
  std::string_view text_;
  std::string_view file_;
  size_t pos_;
  int line_ = 1;
};

Status ParseFloat(const Cursor& cursor, std::string_view token, float* out) {
  Status s = ParseBvhFloat(token, out);
  return s.ok() ? s : cursor.Error(s.message());
}

Status ParseChannelName(std::string_view name, ChannelType* type) {
  static constexpr std::pair<std::string_view, ChannelType> kNames[] = {
      {"Xposition", ChannelType::kTranslationX}, {"Yposition", ChannelType::kTranslationY},
      {"Zposition", ChannelType::kTranslationZ}, {"Xrotation", ChannelType::kRotationX},
      {"Yrotation", ChannelType::kRotationY},    {"Zrotation", ChannelType::kRotationZ}};
  for (const auto& [n, t] : kNames) {
    if (SameWord(n, name)) {
      *type = t;
      return Status::Ok();
    }
  }
  return Status::Error("expected a channel name (X/Y/Z + position/rotation), got " +
                       Cursor::Quote(name));
}

Status ParseOffset(Cursor& cursor, Eigen::Vector3f* offset) {
  if (Status s = cursor.Expect("OFFSET"); !s.ok()) return s;
  for (int k = 0; k < 3; ++k) {
    const std::string_view w = cursor.WordOnLine();
    if (w.empty()) return cursor.Error("OFFSET needs 3 numbers, got " + std::to_string(k));
    if (Status s = ParseFloat(cursor, w, &(*offset)[k]); !s.ok()) return s;
  }
  if (!cursor.EndOfLine()) return cursor.Error("OFFSET has more than 3 numbers");
  return Status::Ok();
}

Status ParseChannels(Cursor& cursor, Skeleton* skeleton) {
  const std::string_view count_word = cursor.WordOnLine();
  int count = -1;
  const auto r = std::from_chars(count_word.data(), count_word.data() + count_word.size(), count);
  if (r.ec != std::errc() || r.ptr != count_word.data() + count_word.size() || count < 0 ||
      count > 6) {
    return cursor.Error("CHANNELS needs a count from 0 to 6, got " + Cursor::Quote(count_word));
  }
  for (int k = 0; k < count; ++k) {
    const std::string_view w = cursor.WordOnLine();
    if (w.empty()) {
      return cursor.Error("CHANNELS " + std::to_string(count) + " lists only " + std::to_string(k) +
                          " names");
    }
    ChannelType type{};
    if (Status s = ParseChannelName(w, &type); !s.ok()) return cursor.Error(s.message());
    const auto first =
        skeleton->channels.begin() + skeleton->channel_begin[skeleton->joint_count() - 1];
    if (std::find(first, skeleton->channels.end(), type) != skeleton->channels.end()) {
      return cursor.Error("channel " + std::string(w) + " repeated");
    }
    skeleton->channels.push_back(type);
  }
  if (!cursor.EndOfLine()) return cursor.Error("CHANNELS lists more names than its count");
  skeleton->channel_begin.back() = static_cast<uint32_t>(skeleton->channels.size());
  return Status::Ok();
}

// The name is the rest of the line (names may hold blanks). A '{' ending it after a blank is the
// joint's brace, as some exporters write it ("JOINT Spine {"): *brace says so.
Status ParseJointName(Cursor& cursor, std::string* name, bool* brace) {
  std::string_view n = cursor.RestOfLine();
  *brace = n.size() >= 2 && n.back() == '{' && IsBlank(n[n.size() - 2]);
  if (*brace) {
    n.remove_suffix(1);
    while (!n.empty() && IsBlank(n.back())) n.remove_suffix(1);
  }
  if (n.empty()) return cursor.Error("joint has no name");
  if (n.size() > BvhLimits::kMaxNameBytes) {
    return cursor.Error("joint name longer than " + std::to_string(BvhLimits::kMaxNameBytes) +
                        " bytes");
  }
  *name = std::string(n);
  return Status::Ok();
}

Status ParseHierarchy(Cursor& cursor, Skeleton* skeleton) {
  if (Status s = cursor.Expect("HIERARCHY"); !s.ok()) return s;
  std::vector<int> open;  // joints whose '{' is not closed yet
  for (;;) {
    const std::string_view w = cursor.Word();
    const bool root = SameWord(w, "ROOT");
    if (root || SameWord(w, "JOINT")) {
      if (root != open.empty()) {
        return cursor.Error(root ? "ROOT inside a joint" : "JOINT outside any ROOT");
      }
      if (skeleton->joint_count() >= BvhLimits::kMaxJoints) {
        return cursor.Error("more than " + std::to_string(BvhLimits::kMaxJoints) + " joints");
      }
      std::string name;
      bool brace = false;
      if (Status s = ParseJointName(cursor, &name, &brace); !s.ok()) return s;
      const int parent = open.empty() ? -1 : open.back();
      const int joint = skeleton->AddJoint(std::move(name), parent, Eigen::Vector3f::Zero(), {});
      if (Status s = brace ? Status::Ok() : cursor.Expect("{"); !s.ok()) return s;
      if (Status s = ParseOffset(cursor, &skeleton->rest_translations[joint]); !s.ok()) return s;
      // CHANNELS is optional: a joint without it has no channels.
      const Cursor::Mark mark = cursor.mark();
      if (SameWord(cursor.Word(), "CHANNELS")) {
        if (Status s = ParseChannels(cursor, skeleton); !s.ok()) return s;
      } else {
        cursor.Restore(mark);
      }
      open.push_back(joint);
    } else if (SameWord(w, "End")) {
      if (open.empty()) return cursor.Error("End Site outside any joint");
      if (Status s = cursor.Expect("Site"); !s.ok()) return s;
      if (skeleton->joint_count() >= BvhLimits::kMaxJoints) {
        return cursor.Error("more than " + std::to_string(BvhLimits::kMaxJoints) + " joints");
      }
      const int parent = open.back();
      const int joint = skeleton->AddJoint(skeleton->joint_names[parent] + "_End", parent,
                                           Eigen::Vector3f::Zero(), {}, runtime::kJointEndSite);
      if (Status s = cursor.Expect("{"); !s.ok()) return s;
      if (Status s = ParseOffset(cursor, &skeleton->rest_translations[joint]); !s.ok()) return s;
      if (Status s = cursor.Expect("}"); !s.ok()) return s;
    } else if (w == "}") {
      if (open.empty()) return cursor.Error("'}' without an open joint");
      open.pop_back();
    } else if (SameWord(w, "MOTION")) {
      if (!open.empty()) {
        return cursor.Error("MOTION before joint '" + skeleton->joint_names[open.back()] +
                            "' is closed");
      }
      if (skeleton->joint_count() == 0) return cursor.Error("HIERARCHY has no ROOT");
      return Status::Ok();
    } else {
      return cursor.Error("expected ROOT, JOINT, End Site, '}' or MOTION, got " + Cursor::Quote(w));
    }
  }
}

// MOTION section after the keyword: Frames, Frame Time, then the frame lines.
Status ParseMotion(Cursor& cursor, int channels, Clip* clip, size_t* header_end) {
  if (Status s = cursor.Expect("Frames:"); !s.ok()) return s;
  const std::string_view frames_word = cursor.WordOnLine();
  int64_t frames = -1;
  const auto r =
      std::from_chars(frames_word.data(), frames_word.data() + frames_word.size(), frames);
  if (r.ec != std::errc() || r.ptr != frames_word.data() + frames_word.size() || frames < 0) {
    return cursor.Error("Frames: needs a whole number, got " + Cursor::Quote(frames_word));
  }
  if (frames > BvhLimits::kMaxFrames) {
    return cursor.Error("Frames: " + std::to_string(frames) + " is more than the limit of " +
                        std::to_string(BvhLimits::kMaxFrames));
  }
  if (!cursor.EndOfLine()) return cursor.Error("unexpected text after the Frames: count");
  if (Status s = cursor.Expect("Frame"); !s.ok()) return s;
  if (Status s = cursor.Expect("Time:"); !s.ok()) return s;
  const std::string_view time_word = cursor.WordOnLine();
  double frame_time = 0;
  const auto t = std::from_chars(time_word.data(), time_word.data() + time_word.size(), frame_time);
  if (t.ec != std::errc() || t.ptr != time_word.data() + time_word.size() ||
      !std::isfinite(frame_time) || frame_time <= 0) {
    return cursor.Error("Frame Time: needs a positive number, got " + Cursor::Quote(time_word));
  }
  if (!cursor.EndOfLine()) return cursor.Error("unexpected text after the Frame Time");
  *header_end = cursor.pos();
  if (frames > 0 && channels == 0)
    return cursor.Error("frames given for a skeleton without channels");

  clip->frame_time = frame_time;
  clip->frame_count = static_cast<int32_t>(frames);
  // Reserve no more than the remaining text can hold (each value takes at least two bytes), so a
  // lying Frames count cannot commit memory the file does not back.
  const size_t wanted = static_cast<size_t>(frames) * channels;
  clip->values.clear();
  clip->values.reserve(std::min(wanted, (cursor.remaining() + 1) / 2));
  for (int64_t f = 0; f < frames; ++f) {
    cursor.SkipSpace();  // blank lines between frames are tolerated
    if (cursor.at_end()) {
      return cursor.Error("file ends after " + std::to_string(f) + " of " + std::to_string(frames) +
                          " frames");
    }
    for (int c = 0; c < channels; ++c) {
      const std::string_view w = cursor.WordOnLine();
      if (w.empty()) {
        return cursor.Error("frame " + std::to_string(f) + " has " + std::to_string(c) +
                            " values, expected " + std::to_string(channels));
      }
      float v = 0;
      if (Status s = ParseFloat(cursor, w, &v); !s.ok()) return s;
      clip->values.push_back(v);
    }
    if (!cursor.EndOfLine()) {
      return cursor.Error("frame " + std::to_string(f) + " has more than " +
                          std::to_string(channels) + " values");
    }
  }
  const std::string_view extra = cursor.Word();
  if (!extra.empty()) {
    return cursor.Error("text after the last of " + std::to_string(frames) +
                        " frames (Frames: count too small?): " + Cursor::Quote(extra));
  }
  return Status::Ok();
}

std::string StemOf(std::string_view path) {
  return std::filesystem::path(std::string(path)).stem().string();
}

}  // namespace

Status ParseBvhFloat(std::string_view token, float* out) {
  std::string_view digits = token;
  if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);  // from_chars rejects '+'
  const char* end = digits.data() + digits.size();
  auto r = std::from_chars(digits.data(), end, *out);
  if (r.ec == std::errc::result_out_of_range && r.ptr == end) {
    // libstdc++ reports underflow as out of range; the correctly rounded float is a signed zero.
    double d = 0;
    const auto rd = std::from_chars(digits.data(), end, d);
    if (rd.ec != std::errc::invalid_argument && std::isfinite(d) && std::fabs(d) < 1.0) {
      *out = std::signbit(d) ? -0.0f : 0.0f;
      return Status::Ok();
    }
    return Status::Error("value " + Cursor::Quote(token) + " is out of float32 range");
  }
  if (r.ec != std::errc() || r.ptr != end || digits.empty()) {
    return Status::Error("expected a number, got " + Cursor::Quote(token));
  }
  if (!std::isfinite(*out)) {
    return Status::Error("expected a finite number, got " + Cursor::Quote(token));
  }
  return Status::Ok();
}

Status ReadBvh(std::string_view text, std::string_view file_name, Clip* clip, BvhFormat* format) {
  Cursor cursor(text, file_name);
  Clip result;
  result.name = StemOf(file_name);
  result.source_path = std::string(file_name);
  if (Status s = ParseHierarchy(cursor, &result.skeleton); !s.ok()) return s;
  size_t header_end = 0;
  if (Status s = ParseMotion(cursor, result.channel_count(), &result, &header_end); !s.ok()) {
    return s;
  }
  if (Status s = result.Validate(); !s.ok()) return s.Prefixed(std::string(file_name));
  if (format != nullptr) {
    *format = BvhFormat();
    format->header = std::string(text.substr(0, header_end));
    format->header_frames = result.frame_count;
    format->header_channels = result.channel_count();
    DetectMotionLayout(text.substr(header_end), result, format);
  }
  *clip = std::move(result);
  return Status::Ok();
}

Status ReadBvhFile(const std::string& path, Clip* clip, BvhFormat* format) {
  std::string text;
  if (Status s = ReadFile(path, BvhLimits::kMaxFileBytes, &text); !s.ok()) return s;
  return ReadBvh(text, path, clip, format);
}

}  // namespace mocapdb::importers
