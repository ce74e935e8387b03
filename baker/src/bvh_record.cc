#include "mocapdb/baker/bvh_record.h"

#include <string>

#include "mocapdb/runtime/database_format.h"
#include "zstd_frame.h"

namespace mocapdb::baker {

using importers::BvhDigitMode;
using importers::BvhFormat;
using runtime::Status;
namespace fmt = runtime::dbformat;

namespace {

// A format record starts with its version (1 to 3); a packed one with one of these: the record
// compressed against the printed values, or that with the exceptions coded by their digits.
constexpr uint8_t kPackedTag = 0x80;
constexpr uint8_t kPackedDigitsTag = 0x81;
// What each value's state byte in a kPackedDigitsTag record says about its token: none, the
// channel's last code again, a code of importers::BvhDigitMode kDecimal or kDouble (truncated
// binary in its range), or one of kNearDecimal whose offset from the middle of its range has
// kNearCode + L bits (L = 0: none; else a sign bit and the L - 1 bits below the leading one).
enum State : uint8_t {
  kNoCode = 0,
  kSameCode = 1,
  kDecimalCode = 2,
  kDoubleCode = 3,
  kNearCode = 4
};
constexpr int kMaxNearBits = 30;  // the offset is at most 2^29
// Records this short are mostly numbers and flags: packing would not pay.
constexpr size_t kMinPackedBytes = 64;
// zstd's optimal parsers: only they find the digits that the text shares with the printed
// values (on a 17 MB take printed with "%.18e": its record 3.71 MB at level 19, 3.69 MB at 16,
// 7.14-7.18 MB at 12 to 15). Level 19 for records of up to a MiB, 16 above, at about twice its
// speed.
int Level(size_t bytes) { return bytes <= (size_t{1} << 20) ? 19 : 16; }

// What a packed record may unpack to: a record is layout and text for its values, so its size
// follows theirs (a larger one is stored unpacked); checked before allocating.
uint64_t MaxUnpackedBytes(size_t values) { return 64 * uint64_t(values) + (uint64_t{1} << 20); }

// The clip's values as its number format prints them, one frame per line (channels > 0 unless
// there are no values: a clip of no frames).
std::string PrintedValues(std::span<const float> values, uint32_t channels,
                          importers::BvhNumberFormat number) {
  std::string out;
  char buffer[96];
  for (size_t i = 0; i < values.size(); ++i) {
    out.append(buffer, importers::FormatBvhNumber(values[i], number, buffer));
    out += (i + 1) % channels == 0 ? '\n' : ' ';
  }
  return out;
}

// The flags byte after the tag: the number format's (bits 0-4), and for kPackedDigitsTag whether
// the frame is compressed against the printed values (a kPackedTag frame always is).
constexpr uint8_t kAgainstValues = 32;

// Codes in [0, n) in floor(log2 n) or one more bits (truncated binary: no bit is wasted on a
// range that is not a power of two), least significant bit first.
class CodeWriter {
 public:
  void Put(uint64_t code, uint64_t n) {
    const int k = 63 - __builtin_clzll(n);
    const uint64_t shorter = (uint64_t{2} << k) - n;  // the codes that take k bits
    if (code < shorter) return Bits(code, k);
    Bits((code + shorter) >> 1, k);
    Bits((code + shorter) & 1, 1);
  }
  std::vector<uint8_t> Finish() {
    if (count_ > 0) bytes_.push_back(static_cast<uint8_t>(acc_));
    return std::move(bytes_);
  }
  void Bits(uint64_t v, int k) {  // k <= 56
    acc_ |= v << count_;
    count_ += k;
    for (; count_ >= 8; count_ -= 8, acc_ >>= 8) bytes_.push_back(static_cast<uint8_t>(acc_));
  }

 private:
  std::vector<uint8_t> bytes_;
  uint64_t acc_ = 0;
  int count_ = 0;
};

class CodeReader {
 public:
  explicit CodeReader(std::span<const uint8_t> bytes) : bytes_(bytes) {}
  bool Get(uint64_t n, uint64_t* code) {
    const int k = 63 - __builtin_clzll(n);
    const uint64_t shorter = (uint64_t{2} << k) - n;
    uint64_t v = 0, low = 0;
    if (!Bits(k, &v)) return false;
    if (v < shorter) return *code = v, true;
    if (!Bits(1, &low)) return false;
    *code = (v << 1 | low) - shorter;
    return true;
  }
  // Every byte read, and the bits after the last code zero.
  bool Done() const { return next_ == bytes_.size() && acc_ == 0; }
  bool Bits(int k, uint64_t* v) {
    while (count_ < k) {
      if (next_ == bytes_.size()) return false;
      acc_ |= uint64_t{bytes_[next_++]} << count_;
      count_ += 8;
    }
    *v = k == 0 ? 0 : acc_ & (~uint64_t{0} >> (64 - k));
    acc_ = k == 64 ? 0 : acc_ >> k;
    count_ -= k;
    return true;
  }

 private:
  std::span<const uint8_t> bytes_;
  size_t next_ = 0;
  uint64_t acc_ = 0;
  int count_ = 0;
};

// What a record of codes checks: the values it is decoded against and the tokens it gives.
uint64_t CodesHash(std::span<const float> values, const std::string& tokens) {
  fmt::Hash64Stream h;
  h.Update({reinterpret_cast<const uint8_t*>(values.data()), values.size_bytes()});
  h.Update({reinterpret_cast<const uint8_t*>(tokens.data()), tokens.size()});
  return h.Digest();
}

// The tag, the flags and the number format's digits.
void PutHeader(uint8_t tag, importers::BvhNumberFormat number, bool against_values,
               fmt::ByteWriter* w) {
  w->Put<uint8_t>(tag);
  w->Put<uint8_t>(importers::BvhNumberBits(number) |
                  (tag == kPackedDigitsTag && against_values ? kAgainstValues : 0));
  w->Put<uint8_t>(number.digits);
}

// The text a format keeps: its exceptions' and its verbatim motion.
size_t TextBytes(const BvhFormat& format) {
  size_t n = format.motion_text.size();
  for (const importers::BvhTokenException& e : format.exceptions) n += e.text.size();
  return n;
}

// The exceptions of a format that are codes (importers::BvhDigitCodeOf) as a record of codes
// holds them: a state byte per value, the codes, and their tokens for the hash; `rest` is the
// format with the other exceptions. No states where no exception is a code.
struct DigitCodes {
  std::vector<uint8_t> states, codes;
  std::string tokens;
};
using LastCode = std::pair<uint8_t, uint64_t>;  // a channel's last state and code

DigitCodes CodeDigits(const BvhFormat& format, std::span<const float> values, uint32_t channels,
                      BvhFormat* rest) {
  DigitCodes out;
  *rest = format;
  rest->exceptions.clear();
  std::vector<LastCode> last(channels, {kNoCode, 0});
  CodeWriter codes;
  for (const importers::BvhTokenException& e : format.exceptions) {
    BvhDigitMode mode;
    uint64_t code = 0;
    if (e.index >= values.size() ||
        !importers::BvhDigitCodeOf(e.text, values[e.index], format.NumberOf(e.index), &mode,
                                   &code)) {
      rest->exceptions.push_back(e);
      continue;
    }
    if (out.states.empty()) out.states.assign(values.size(), kNoCode);
    out.tokens += e.text;
    out.tokens += '\n';
    const uint64_t n = importers::BvhDigitRange(values[e.index], format.NumberOf(e.index), mode);
    const uint64_t half = (n - 1) / 2, offset = code > half ? code - half : half - code;
    const int length = offset == 0 ? 0 : 64 - __builtin_clzll(offset);
    uint8_t state = static_cast<uint8_t>(kNearCode + length);
    if (mode != BvhDigitMode::kNearDecimal) {
      state = mode == BvhDigitMode::kDecimal ? kDecimalCode : kDoubleCode;
    }
    // A channel's token with the same code as its last is its state byte alone (constants).
    LastCode& previous = last[e.index % channels];
    if (previous == LastCode(state, code)) {
      out.states[e.index] = kSameCode;
      continue;
    }
    out.states[e.index] = state;
    previous = {state, code};
    if (state < kNearCode) {
      codes.Put(code, n);
    } else if (length > 0) {
      codes.Bits(code < half, 1);
      codes.Bits(offset & ~(~uint64_t{0} << (length - 1)), length - 1);
    }
  }
  out.codes = codes.Finish();
  return out;
}

BvhDigitMode ModeOf(uint8_t state) {
  return state == kDecimalCode  ? BvhDigitMode::kDecimal
         : state == kDoubleCode ? BvhDigitMode::kDouble
                                : BvhDigitMode::kNearDecimal;
}

// The code a state (kDecimalCode and above) says follows, read as CodeDigits writes it.
bool ReadCode(uint8_t state, float value, importers::BvhNumberFormat number, CodeReader* codes,
              uint64_t* code) {
  if (state < kDecimalCode || state > kNearCode + kMaxNearBits) return false;
  const uint64_t n = importers::BvhDigitRange(value, number, ModeOf(state));
  if (n == 0) return false;
  if (state < kNearCode) return codes->Get(n, code);
  const uint64_t half = (n - 1) / 2;
  const int length = state - kNearCode;
  uint64_t below = 0, low = 0;
  if (length == 0) return *code = half, true;
  if (!codes->Bits(1, &below) || !codes->Bits(length - 1, &low)) return false;
  const uint64_t offset = uint64_t{1} << (length - 1) | low;
  if (offset > half) return false;
  *code = below != 0 ? half - offset : half + offset;
  return true;
}

// The coded exceptions back from their states and codes, merged into `format`'s by index; an
// error for any state, code or token that is not what CodeDigits writes, or a wrong hash.
Status DecodeDigits(std::span<const uint8_t> states, std::span<const uint8_t> code_bytes,
                    uint64_t hash, std::span<const float> values, uint32_t channels,
                    BvhFormat* format) {
  const auto damaged = [](const std::string& what) {
    return Status::Error("packed BVH record is damaged: " + what);
  };
  std::vector<importers::BvhTokenException> exceptions;
  std::vector<LastCode> last(channels, {kNoCode, 0});
  CodeReader codes(code_bytes);
  std::string tokens;
  char buffer[96];
  size_t next = 0;  // into format->exceptions
  for (size_t i = 0; i < states.size(); ++i) {
    if (states[i] == kNoCode) continue;
    LastCode& previous = last[i % channels];
    if (states[i] == kSameCode) {
      if (previous.first == kNoCode) return damaged("a repeated code with none before it");
    } else if (!ReadCode(states[i], values[i], format->NumberOf(i), &codes, &previous.second)) {
      return damaged("the code of value " + std::to_string(i));
    } else {
      previous.first = states[i];
    }
    const BvhDigitMode mode = ModeOf(previous.first);
    const size_t len =
        importers::BvhDigitToken(previous.second, values[i], format->NumberOf(i), mode, buffer);
    if (len == 0) return damaged("the code of value " + std::to_string(i));
    while (next < format->exceptions.size() && format->exceptions[next].index < i) {
      exceptions.push_back(std::move(format->exceptions[next++]));
    }
    if (next < format->exceptions.size() && format->exceptions[next].index == i) {
      return damaged("two tokens for value " + std::to_string(i));
    }
    exceptions.push_back({i, std::string(buffer, len)});
    tokens += exceptions.back().text;
    tokens += '\n';
  }
  if (!codes.Done() || CodesHash(values, tokens) != hash) return damaged("its codes or values");
  while (next < format->exceptions.size()) {
    exceptions.push_back(std::move(format->exceptions[next++]));
  }
  format->exceptions = std::move(exceptions);
  return Status::Ok();
}

}  // namespace

bool IsPackedBvhRecord(std::span<const uint8_t> stored) {
  return !stored.empty() && (stored[0] == kPackedTag || stored[0] == kPackedDigitsTag);
}

Status PackBvhRecord(const BvhFormat& format, std::span<const float> values, uint32_t channels,
                     std::vector<uint8_t>* stored) {
  *stored = importers::SerializeBvhFormat(format).record;
  if (stored->size() <= kMinPackedBytes || stored->size() > MaxUnpackedBytes(values.size()) ||
      (channels == 0 && !values.empty())) {
    return Status::Ok();
  }
  BvhFormat rest;
  const DigitCodes coded = CodeDigits(format, values, channels, &rest);
  fmt::ByteWriter w;
  std::string content, printed;
  if (coded.states.empty()) {
    // The record against the values as printed.
    PutHeader(kPackedTag, format.number, true, &w);
    w.PutVarint(stored->size());
    content.assign(stored->begin(), stored->end());
    printed = PrintedValues(values, channels, format.number);
  } else {
    // The codes, and the rest of the record with a state byte per value, compressed against the
    // values as printed where the rest holds text (the frame's checksum then also refuses other
    // values; the hash of values and tokens does anyway, and the prefix, which zstd indexes for
    // every record, would only slow it: bandai1 re-printed from doubles with "%.17g" packed at
    // 5.1 MB/s of BVH with it, 16.6 without, 47 bytes larger in 1.5 MB; 19 files, one run
    // each). The text is not packed as well to compare: doubles a little off short decimals
    // (95.8877 + 1e-9 * k) share digits that codes do not see, but even in a take of 3 frames
    // their codes came to 1,049 bytes against 1,060.
    const std::vector<uint8_t> inner = importers::SerializeBvhFormat(rest).record;
    const bool against_values = TextBytes(rest) > kMinPackedBytes;
    PutHeader(kPackedDigitsTag, format.number, against_values, &w);
    w.PutVarint(inner.size());
    w.PutVarint(coded.codes.size());
    w.Put<uint64_t>(CodesHash(values, coded.tokens));
    w.PutBytes(coded.codes);
    content.assign(inner.begin(), inner.end());
    content.append(coded.states.begin(), coded.states.end());
    if (against_values) printed = PrintedValues(values, channels, format.number);
  }
  std::vector<uint8_t> frame;
  if (Status s = ZstdCompress(content, printed, Level(content.size()), "BVH record", &frame);
      !s.ok()) {
    return s;
  }
  w.PutBytes(frame);
  if (w.bytes().size() < stored->size()) *stored = std::move(w.bytes());
  return Status::Ok();
}

Status UnpackBvhRecord(std::span<const uint8_t> stored, std::string_view header_template,
                       std::span<const float> values, uint32_t channels, BvhFormat* format) {
  const auto damaged = [](const std::string& what) {
    return Status::Error("packed BVH record is damaged: " + what);
  };
  fmt::ByteReader r(stored);
  const uint8_t tag = r.Get<uint8_t>(), flags = r.Get<uint8_t>(), digits = r.Get<uint8_t>();
  const bool coded = tag == kPackedDigitsTag;
  const uint64_t size = r.GetVarint();
  const uint64_t code_bytes = coded ? r.GetVarint() : 0;
  const uint64_t hash = coded ? r.Get<uint64_t>() : 0;
  const uint64_t content = size + (coded ? values.size() : 0);
  const bool against_values = !coded || (flags & kAgainstValues) != 0;
  if (!r.ok() || (tag != kPackedTag && !coded) || flags >= (coded ? 64 : 32) || digits > 24 ||
      (channels == 0 && !values.empty()) || size > MaxUnpackedBytes(values.size()) ||
      code_bytes > r.remaining()) {
    return damaged("header or size");
  }
  importers::BvhNumberFormat number;
  importers::BvhNumberFromBits(flags & ~kAgainstValues, digits, &number);  // < 32, checked above
  const std::span<const uint8_t> code_span = r.GetSpan(code_bytes);
  const std::span<const uint8_t> frame = r.GetSpan(r.remaining());
  if (!ZstdFrameHolds(frame, content)) {  // before the values are printed for it
    return damaged("its data is not a zstd frame of " + std::to_string(content) + " bytes");
  }
  std::string bytes;
  if (!ZstdDecompress(frame,
                      against_values ? PrintedValues(values, channels, number) : std::string(),
                      content, &bytes)) {
    return damaged("its data does not decode against its clip");
  }
  const std::span<const uint8_t> all(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  BvhFormat f;
  if (Status s = importers::DeserializeBvhFormat(header_template, all.first(size), &f); !s.ok()) {
    return s;
  }
  if (coded) {
    if (f.number != number) return damaged("two number formats");
    if (Status s = DecodeDigits(all.subspan(size), code_span, hash, values, channels, &f); !s.ok())
      return s;
  }
  *format = std::move(f);
  return Status::Ok();
}

}  // namespace mocapdb::baker
