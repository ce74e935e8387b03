#include "mocapdb/importers/bvh.h"
#include "mocapdb/runtime/database_format.h"

namespace mocapdb::importers {

using runtime::dbformat::ByteReader;
using runtime::dbformat::ByteWriter;

namespace {

constexpr uint8_t kRecordVersion = 1;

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
  ByteWriter w;
  w.Put<uint8_t>(kRecordVersion);
  w.Put<uint8_t>(static_cast<uint8_t>(
      (split ? 1 : 0) | (f.motion_verbatim ? 2 : 0) | (f.last_line_terminated ? 4 : 0) |
      static_cast<int>(f.number.kind) << 3 | (f.number.exact_float ? 32 : 0)));
  w.Put<uint8_t>(f.number.digits);
  w.PutVarint(split ? pos + 1 : 0);
  w.PutVarint(static_cast<uint64_t>(f.header_frames));
  w.PutVarint(static_cast<uint64_t>(f.header_channels));
  for (const std::string* s :
       {&f.line_prefix, &f.separator, &f.line_suffix, &f.line_end, &f.trailer, &f.motion_text}) {
    w.PutVarString(*s);
  }
  w.PutVarint(f.exceptions.size());
  uint64_t previous = 0;
  for (const BvhTokenException& e : f.exceptions) {
    w.PutVarint(e.index - previous);  // sorted: deltas stay small
    previous = e.index;
    w.PutVarString(e.text);
  }
  out.record = std::move(w.bytes());
  return out;
}

Status DeserializeBvhFormat(std::string_view header_template, std::span<const uint8_t> record,
                            BvhFormat* format) {
  ByteReader in(record);
  BvhFormat f;
  const auto bad = [] { return Status::Error("BVH format record is damaged"); };
  if (in.Get<uint8_t>() != kRecordVersion || !in.ok()) {
    return Status::Error("BVH format record: unknown version");
  }
  const uint8_t flags = in.Get<uint8_t>();
  const uint8_t digits = in.Get<uint8_t>();
  const uint64_t pos = in.GetVarint();
  const uint64_t frames = in.GetVarint();
  const uint64_t channels = in.GetVarint();
  if (!in.ok() || frames > uint64_t{BvhLimits::kMaxFrames} || channels > (1u << 20) ||
      pos > header_template.size() + 1 || flags >= 64) {
    return bad();
  }
  for (std::string* s :
       {&f.line_prefix, &f.separator, &f.line_suffix, &f.line_end, &f.trailer, &f.motion_text}) {
    *s = in.GetVarString();
  }
  const uint64_t exceptions = in.GetVarint();
  if (!in.ok() || exceptions > frames * channels) return bad();
  uint64_t index = 0;
  for (uint64_t i = 0; i < exceptions; ++i) {
    const uint64_t delta = in.GetVarint();
    BvhTokenException e;
    e.text = in.GetVarString();
    index += delta;
    if (!in.ok() || index >= frames * channels || (i > 0 && delta == 0)) return bad();
    e.index = index;
    f.exceptions.push_back(std::move(e));
  }
  if (!in.done()) return bad();
  f.header_frames = static_cast<int32_t>(frames);
  f.header_channels = static_cast<int32_t>(channels);
  f.motion_verbatim = flags & 2;
  f.last_line_terminated = flags & 4;
  // Bits 3-4: the number format's kind (0 general, 1 fixed, 2 scientific, 3 repr).
  f.number = {static_cast<BvhNumberFormat::Kind>((flags >> 3) & 3), digits, (flags & 32) != 0};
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
