#include <charconv>

#include "mocapdb/importers/bvh.h"

namespace mocapdb::importers {
namespace {

constexpr uint8_t kRecordVersion = 1;
constexpr uint64_t kMaxString = uint64_t{1} << 32;

void PutVarint(std::vector<uint8_t>* out, uint64_t v) {
  while (v >= 0x80) {
    out->push_back(static_cast<uint8_t>(v | 0x80));
    v >>= 7;
  }
  out->push_back(static_cast<uint8_t>(v));
}
void PutString(std::vector<uint8_t>* out, std::string_view s) {
  PutVarint(out, s.size());
  out->insert(out->end(), s.begin(), s.end());
}

class RecordReader {
 public:
  explicit RecordReader(std::span<const uint8_t> bytes)
      : p_(bytes.data()), end_(p_ + bytes.size()) {}
  bool Varint(uint64_t* v) {
    *v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (p_ >= end_) return false;
      const uint8_t b = *p_++;
      *v |= static_cast<uint64_t>(b & 0x7F) << shift;
      if (!(b & 0x80)) return true;
    }
    return false;
  }
  bool String(std::string* s) {
    uint64_t n = 0;
    if (!Varint(&n) || n > kMaxString || n > static_cast<uint64_t>(end_ - p_)) return false;
    s->assign(reinterpret_cast<const char*>(p_), n);
    p_ += n;
    return true;
  }
  bool Byte(uint8_t* b) {
    if (p_ >= end_) return false;
    *b = *p_++;
    return true;
  }
  bool done() const { return p_ == end_; }

 private:
  const uint8_t* p_;
  const uint8_t* end_;
};

// Where the Frames: count's digits sit in the header, if they are its canonical decimal.
bool FindFramesDigits(const std::string& header, int32_t frames, size_t* pos, size_t* len) {
  const size_t key = header.rfind("Frames:");
  if (key == std::string::npos) return false;
  size_t p = key + 7;
  while (p < header.size() && (header[p] == ' ' || header[p] == '\t')) ++p;
  const std::string digits = std::to_string(frames);
  if (header.compare(p, digits.size(), digits) != 0) return false;
  const size_t after = p + digits.size();
  if (after < header.size() && header[after] >= '0' && header[after] <= '9') return false;
  *pos = p;
  *len = digits.size();
  return true;
}

}  // namespace

SerializedBvhFormat SerializeBvhFormat(const BvhFormat& f) {
  SerializedBvhFormat out;
  size_t pos = 0, len = 0;
  const bool split = FindFramesDigits(f.header, f.header_frames, &pos, &len);
  out.header_template = split ? f.header.substr(0, pos) + f.header.substr(pos + len) : f.header;
  std::vector<uint8_t>& r = out.record;
  r.push_back(kRecordVersion);
  r.push_back(static_cast<uint8_t>((split ? 1 : 0) | (f.motion_verbatim ? 2 : 0) |
                                   (f.last_line_terminated ? 4 : 0) |
                                   (f.number.kind == BvhNumberFormat::Kind::kFixed ? 8 : 0)));
  r.push_back(f.number.digits);
  PutVarint(&r, split ? pos + 1 : 0);
  PutVarint(&r, static_cast<uint64_t>(f.header_frames));
  PutVarint(&r, static_cast<uint64_t>(f.header_channels));
  PutString(&r, f.line_prefix);
  PutString(&r, f.separator);
  PutString(&r, f.line_suffix);
  PutString(&r, f.line_end);
  PutString(&r, f.trailer);
  PutString(&r, f.motion_text);
  PutVarint(&r, f.exceptions.size());
  uint64_t previous = 0;
  for (const BvhTokenException& e : f.exceptions) {
    PutVarint(&r, e.index - previous);  // sorted: deltas stay small
    previous = e.index;
    PutString(&r, e.text);
  }
  return out;
}

Status DeserializeBvhFormat(std::string_view header_template, std::span<const uint8_t> record,
                            BvhFormat* format) {
  RecordReader in(record);
  BvhFormat f;
  uint8_t version = 0, flags = 0, digits = 0;
  uint64_t pos = 0, frames = 0, channels = 0, exceptions = 0;
  const auto bad = [] { return Status::Error("BVH format record is damaged"); };
  if (!in.Byte(&version) || version != kRecordVersion) {
    return Status::Error("BVH format record: unknown version");
  }
  if (!in.Byte(&flags) || !in.Byte(&digits) || !in.Varint(&pos) || !in.Varint(&frames) ||
      !in.Varint(&channels) || frames > uint64_t{BvhLimits::kMaxFrames} || channels > (1u << 20) ||
      pos > header_template.size() + 1) {
    return bad();
  }
  if (!in.String(&f.line_prefix) || !in.String(&f.separator) || !in.String(&f.line_suffix) ||
      !in.String(&f.line_end) || !in.String(&f.trailer) || !in.String(&f.motion_text) ||
      !in.Varint(&exceptions) || exceptions > frames * channels) {
    return bad();
  }
  uint64_t index = 0;
  for (uint64_t i = 0; i < exceptions; ++i) {
    uint64_t delta = 0;
    BvhTokenException e;
    if (!in.Varint(&delta) || !in.String(&e.text)) return bad();
    index += delta;
    if (index >= frames * channels || (i > 0 && delta == 0)) return bad();
    e.index = index;
    f.exceptions.push_back(std::move(e));
  }
  if (!in.done()) return bad();
  f.header_frames = static_cast<int32_t>(frames);
  f.header_channels = static_cast<int32_t>(channels);
  f.motion_verbatim = flags & 2;
  f.last_line_terminated = flags & 4;
  f.number = {flags & 8 ? BvhNumberFormat::Kind::kFixed : BvhNumberFormat::Kind::kGeneral, digits};
  if (flags & 1) {
    const size_t at = static_cast<size_t>(pos - 1);
    f.header = std::string(header_template.substr(0, at)) + std::to_string(frames) +
               std::string(header_template.substr(at));
  } else {
    f.header = std::string(header_template);
  }
  *format = std::move(f);
  return Status::Ok();
}

}  // namespace mocapdb::importers
