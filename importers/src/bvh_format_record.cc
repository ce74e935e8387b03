#include <cmath>
#include <cstring>

#include "bvh_text.h"
#include "mocapdb/importers/bvh.h"
#include "mocapdb/runtime/database_format.h"

namespace mocapdb::importers {

using runtime::dbformat::ByteReader;
using runtime::dbformat::ByteWriter;

namespace {

// Version 2: exceptions carried by the clip (flag 64); version 3: printf's flags and field
// width follow the digits (carried or not by flag 64). A record stays at the lowest version that
// holds it, so that older readers still read it and refuse the others by version.
constexpr uint8_t kRecordVersion = 1;
constexpr uint8_t kRecordVersionCarried = 2;
constexpr uint8_t kRecordVersionPrintf = 3;
// Version 4: a version 3 record followed by the channels' number formats (distinct ones, then
// one index per channel).
constexpr uint8_t kRecordVersionChannels = 4;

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

uint8_t BvhNumberBits(const BvhNumberFormat& n) {
  return static_cast<uint8_t>(static_cast<int>(n.kind) | (n.exact_float ? 4 : 0) |
                              (n.plus ? 8 : 0) | (n.upper ? 16 : 0));
}

bool BvhNumberFromBits(uint8_t bits, uint8_t digits, BvhNumberFormat* number) {
  if (bits >= 32) return false;
  *number = {static_cast<BvhNumberFormat::Kind>(bits & 3), digits, (bits & 4) != 0, (bits & 8) != 0,
             (bits & 16) != 0};
  return true;
}

SerializedBvhFormat SerializeBvhFormat(const BvhFormat& f) {
  SerializedBvhFormat out;
  size_t pos = 0, len = 0;
  const bool split = FindFramesDigits(f.header, f.header_frames, &pos, &len);
  out.header_template = split ? f.header.substr(0, pos) + f.header.substr(pos + len) : f.header;
  ByteWriter w;
  const bool channels = !f.channel_numbers.empty();
  const bool printf_flags = f.number.plus || f.number.upper || f.field_width != 0 || channels;
  w.Put<uint8_t>(channels               ? kRecordVersionChannels
                 : printf_flags         ? kRecordVersionPrintf
                 : f.exceptions_in_clip ? kRecordVersionCarried
                                        : kRecordVersion);
  w.Put<uint8_t>(
      static_cast<uint8_t>((split ? 1 : 0) | (f.motion_verbatim ? 2 : 0) |
                           (f.last_line_terminated ? 4 : 0) | static_cast<int>(f.number.kind) << 3 |
                           (f.number.exact_float ? 32 : 0) | (f.exceptions_in_clip ? 64 : 0)));
  w.Put<uint8_t>(f.number.digits);
  if (printf_flags) {
    w.Put<uint8_t>(static_cast<uint8_t>((f.number.plus ? 1 : 0) | (f.number.upper ? 2 : 0)));
    w.PutVarint(static_cast<uint64_t>(f.field_width));
  }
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
  if (channels) {
    std::vector<BvhNumberFormat> distinct;
    std::vector<uint64_t> index;
    for (const BvhNumberFormat& n : f.channel_numbers) {
      size_t k = 0;
      while (k < distinct.size() && !(distinct[k] == n)) ++k;
      if (k == distinct.size()) distinct.push_back(n);
      index.push_back(k);
    }
    w.PutVarint(distinct.size());
    for (const BvhNumberFormat& n : distinct) {
      w.Put<uint8_t>(BvhNumberBits(n));
      w.Put<uint8_t>(n.digits);
    }
    w.PutVarint(index.size());
    for (const uint64_t k : index) w.PutVarint(k);
  }
  out.record = std::move(w.bytes());
  return out;
}

Status DeserializeBvhFormat(std::string_view header_template, std::span<const uint8_t> record,
                            BvhFormat* format) {
  ByteReader in(record);
  BvhFormat f;
  const auto bad = [] { return Status::Error("BVH format record is damaged"); };
  const uint8_t version = in.Get<uint8_t>();
  if ((version != kRecordVersion && version != kRecordVersionCarried &&
       version != kRecordVersionPrintf && version != kRecordVersionChannels) ||
      !in.ok()) {
    return Status::Error("BVH format record: unknown version");
  }
  const uint8_t flags = in.Get<uint8_t>();
  const uint8_t digits = in.Get<uint8_t>();
  uint8_t printf_flags = 0;
  uint64_t width = 0;
  const bool has_channels = version == kRecordVersionChannels;
  if (version == kRecordVersionPrintf || has_channels) {
    printf_flags = in.Get<uint8_t>();
    width = in.GetVarint();
    if (printf_flags >= 4 || width > uint64_t{BvhFormat::kMaxFieldWidth} ||
        (printf_flags == 0 && width == 0 && !has_channels)) {
      return bad();
    }
  }
  const uint64_t pos = in.GetVarint();
  const uint64_t frames = in.GetVarint();
  const uint64_t channels = in.GetVarint();
  if (!in.ok() || frames > uint64_t{BvhLimits::kMaxFrames} || channels > (1u << 20) ||
      pos > header_template.size() + 1 || flags >= 128 ||
      (version != kRecordVersionPrintf && !has_channels &&
       ((flags & 64) != 0) != (version == kRecordVersionCarried))) {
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
  if (has_channels) {
    const uint64_t kinds = in.GetVarint();
    if (!in.ok() || kinds == 0 || kinds > channels) return bad();
    std::vector<BvhNumberFormat> distinct(kinds);
    for (BvhNumberFormat& n : distinct) {
      const uint8_t bits = in.Get<uint8_t>(), n_digits = in.Get<uint8_t>();
      if (!BvhNumberFromBits(bits, n_digits, &n) || n_digits > 24) return bad();
    }
    const uint64_t count = in.GetVarint();
    if (!in.ok() || count != channels || count == 0) return bad();
    for (uint64_t c = 0; c < count; ++c) {
      const uint64_t k = in.GetVarint();
      if (!in.ok() || k >= kinds) return bad();
      f.channel_numbers.push_back(distinct[k]);
    }
  }
  if (!in.done()) return bad();
  f.header_frames = static_cast<int32_t>(frames);
  f.header_channels = static_cast<int32_t>(channels);
  f.motion_verbatim = flags & 2;
  f.last_line_terminated = flags & 4;
  f.exceptions_in_clip = flags & 64;
  // Bits 3-4: the number format's kind (0 general, 1 fixed, 2 scientific, 3 repr).
  f.number = {static_cast<BvhNumberFormat::Kind>((flags >> 3) & 3), digits, (flags & 32) != 0,
              (printf_flags & 1) != 0, (printf_flags & 2) != 0};
  f.field_width = static_cast<int32_t>(width);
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

std::vector<runtime::ValueDecimal> BvhExceptionDecimals(const BvhFormat& format, const Clip& clip) {
  std::vector<runtime::ValueDecimal> out;
  for (const BvhTokenException& e : format.exceptions) {
    runtime::ValueDecimal d;
    float parsed = 0;
    if (e.index >= clip.values.size() || !TokenDecimal(e.text, format.NumberOf(e.index), &d)) {
      continue;
    }
    // Only the value the token was read as (not an edited one), and only normal floats and
    // zeros: a decimal that underflowed is no decimal of its float.
    const float value = clip.values[e.index];
    if (!ParseBvhFloat(e.text, &parsed).ok() || std::memcmp(&parsed, &value, 4) != 0 ||
        !(std::isnormal(value) || (value == 0 && d.digits == 0))) {
      continue;
    }
    d.value = e.index;
    out.push_back(d);
  }
  return out;
}

void DropCarriedExceptions(std::span<const uint64_t> carried, BvhFormat* format) {
  if (carried.empty()) return;
  std::vector<BvhTokenException> kept;
  size_t i = 0;
  for (BvhTokenException& e : format->exceptions) {
    while (i < carried.size() && carried[i] < e.index) ++i;
    if (i < carried.size() && carried[i] == e.index) continue;
    kept.push_back(std::move(e));
  }
  format->exceptions = std::move(kept);
  format->exceptions_in_clip = true;
}

Status RestoreCarriedExceptions(std::span<const runtime::ValueDecimal> decimals,
                                BvhFormat* format) {
  std::vector<BvhTokenException> merged;
  merged.reserve(format->exceptions.size() + decimals.size());
  size_t i = 0;
  char buffer[kNumberBuffer];
  for (const runtime::ValueDecimal& d : decimals) {
    while (i < format->exceptions.size() && format->exceptions[i].index < d.value) {
      merged.push_back(std::move(format->exceptions[i++]));
    }
    const size_t n = FormatBvhDecimal(d, format->NumberOf(d.value), buffer);
    if (n == 0 || (i < format->exceptions.size() && format->exceptions[i].index == d.value) ||
        (!merged.empty() && merged.back().index >= d.value)) {
      return Status::Error("BVH format record: the decimal of value " + std::to_string(d.value) +
                           " carried by the clip does not fit the record (damaged data)");
    }
    merged.push_back({d.value, std::string(buffer, n)});
  }
  while (i < format->exceptions.size()) merged.push_back(std::move(format->exceptions[i++]));
  format->exceptions = std::move(merged);
  format->exceptions_in_clip = false;
  return Status::Ok();
}

}  // namespace mocapdb::importers
