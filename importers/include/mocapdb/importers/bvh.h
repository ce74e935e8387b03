#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mocapdb/runtime/clip.h"
#include "mocapdb/runtime/clip_codec.h"
#include "mocapdb/runtime/status.h"

namespace mocapdb::importers {

using runtime::Clip;
using runtime::Status;

// Input limits. Each is checked before memory is committed to it; beyond them a file is
// rejected with an error (docs/bvh.md).
struct BvhLimits {
  static constexpr int kMaxJoints = 4096;
  static constexpr int kMaxFrames = 10'000'000;
  static constexpr size_t kMaxNameBytes = 1024;
  static constexpr uint64_t kMaxFileBytes = uint64_t{4} << 30;  // 4 GiB
};

// How motion values are printed: the value's shortest round-trip decimal, printed as printf's
// %.{digits}g, %.{digits}f or %.{digits}e (or Python's repr) would print it. Printing the shortest
// decimal rather than the float's exact binary value is what reproduces text that was written from
// decimals (or doubles) with more digits than float32 holds: "92.469400" parses to 92.46939849...,
// whose %.6f is "92.469398", but whose shortest decimal 92.4694 prints as "92.469400" again.
struct BvhNumberFormat {
  // kRepr: Python's repr of the shortest digits: positional from 1e-4 to below 1e16, ".0" on
  // whole numbers, else scientific ("1e-05"); `digits` unused.
  enum class Kind : uint8_t { kGeneral, kFixed, kScientific, kRepr };
  Kind kind = Kind::kGeneral;
  uint8_t digits =
      6;  // significant digits (general); decimals (fixed), after the point (scientific)
  // Print the float's own binary value instead of its shortest decimal: text a program wrote from
  // float32 variables (printf's %f of a float 92.409999847 gives "92.410000", %.9g "92.4099998").
  bool exact_float = false;
  // printf's flags: '+' on values that are not negative (%+f), and 'E' for the exponent (%E, %G).
  bool plus = false;
  bool upper = false;
  bool operator==(const BvhNumberFormat&) const = default;
};

// A number format's kind and flags as one byte, as records store them (bits 0-1 kind, 2 exact
// float, 3 '+', 4 'E'), and back with its digits (false for a byte with bits 5-7 set).
uint8_t BvhNumberBits(const BvhNumberFormat& number);
bool BvhNumberFromBits(uint8_t bits, uint8_t digits, BvhNumberFormat* number);

// A value whose text the number format does not reproduce (more digits than float32 holds, say).
struct BvhTokenException {
  uint64_t index = 0;  // frame * channel_count + channel
  std::string text;
  bool operator==(const BvhTokenException&) const = default;
};

// Everything besides the float values that writing the source file back byte for byte needs.
//
// The header (hierarchy and the MOTION/Frames/Frame Time lines) is kept as written. The frame lines
// are described by a number format, a line layout and the few tokens the format does not
// reproduce; a motion section whose layout varies (blank lines, uneven spacing, more than a quarter
// of the tokens off the format) is kept verbatim instead.
struct BvhFormat {
  std::string header;           // from the first byte through the line end of "Frame Time:"
  int32_t header_frames = 0;    // the Frames: count the header states
  int32_t header_channels = 0;  // the channel count its hierarchy declares

  bool motion_verbatim = false;
  std::string motion_text;  // everything after the header, when motion_verbatim

  BvhNumberFormat number;
  // A number format per channel where channels are printed in different styles (positions
  // "%.4f" beside rotations "%.6f"): empty, or one per channel. NumberOf says which applies.
  std::vector<BvhNumberFormat> channel_numbers;
  const BvhNumberFormat& NumberOf(uint64_t value_index) const {
    return channel_numbers.empty() ? number : channel_numbers[value_index % channel_numbers.size()];
  }
  std::vector<BvhTokenException> exceptions;  // sorted by index
  // Some exceptions are left out because a compressed clip carries their decimals (a database's
  // records): RestoreCarriedExceptions puts them back before the format can be written.
  bool exceptions_in_clip = false;
  std::string line_prefix;      // before the first value of a frame line
  std::string separator = " ";  // between values
  std::string line_suffix;      // after the last value (the Bandai files end lines with a blank)
  // printf's field width (%10.4f): each value right-aligned with spaces in a field of this many
  // characters, after its separator; 0 for none. At most kMaxFieldWidth.
  int32_t field_width = 0;
  static constexpr int32_t kMaxFieldWidth = 64;
  std::string line_end = "\n";
  bool last_line_terminated = true;
  std::string trailer;  // bytes after the last frame line

  bool operator==(const BvhFormat&) const = default;
};

// (A motion section whose exceptions are mostly tokens with more digits than float32 keeps, as
// "%.6f" of doubles writes them, is not verbatim: a database's codec carries those digits.)

// Parses BVH text. `file_name` names the source in error messages ("file:line: ...") and becomes
// the clip's source_path; the clip name is the file's stem. `format` (optional) receives what
// byte-exact re-export needs. Values are what a correctly rounding parser yields.
Status ReadBvh(std::string_view text, std::string_view file_name, Clip* clip,
               BvhFormat* format = nullptr);
Status ReadBvhFile(const std::string& path, Clip* clip, BvhFormat* format = nullptr);

// Writes a clip as BVH text with the given format. With a format from ReadBvh and the clip's
// values unchanged, the output is the source file byte for byte. An exception token is written
// only while its value is unchanged; an edited value is printed with the number format. Fails if
// the clip does not fit the format (frame or channel count differ from the header, or values
// differ from a verbatim motion text).
Status WriteBvh(const Clip& clip, const BvhFormat& format, std::string* out);
// Same, to a file; written to a temporary file and renamed, so a failure leaves no partial file.
Status WriteBvhFile(const Clip& clip, const BvhFormat& format, const std::string& path);

// A fresh format for a clip that has no source text (generated or edited motion): a standard
// hierarchy written from the skeleton, one frame per line, values printed with `number`.
// Fails for skeletons BVH cannot express (quaternion or scale channels).
Status MakeBvhFormat(const Clip& clip, BvhNumberFormat number, BvhFormat* format);

// Formats one value as `number` says; returns the number of characters written (buffer >= 96).
size_t FormatBvhNumber(float value, BvhNumberFormat number, char* buffer);

// Text printed from doubles with more digits than a compressed clip carries (numpy's "%.18e",
// "%.17g" or Python's repr of doubles) has its float's digits and up to about 29 bits more.
// Such a token is its number format's printing of a double near its float, or its layout of a
// decimal near it, and given the float it is then one integer code in [0, BvhDigitRange): a
// database's packed records store the codes (docs/database.md). The modes count
// - kDecimal: steps of the format's last digit from the float rounded there (where the format
//   prints fewer digits than a double has: "%.15g");
// - kDouble: doubles from the float's own (random digits below the float: 2^29 + 1 codes);
// - kNearDecimal: doubles from the double of the float's shortest decimal, 2^30 + 1 codes, of
//   which a double computed from text that was read (95.8877 -> 95.88770000000001) takes one a
//   few steps from the middle (a database stores it in as many bits as the offset has).
enum class BvhDigitMode : uint8_t { kDecimal = 1, kDouble = 2, kNearDecimal = 3 };
// How many codes a value has in a mode: 0 for none (only normal floats have codes, and kDecimal
// only in the general, fixed and scientific formats, at most 18 digits).
uint64_t BvhDigitRange(float value, BvhNumberFormat number, BvhDigitMode mode);
// The code of `token` (read as `value`), if the mode has one that gives the token back.
bool BvhDigitCode(std::string_view token, float value, BvhNumberFormat number, BvhDigitMode mode,
                  uint64_t* code);
// What a code costs a database in bits: log2 of the range (kNearDecimal: the offset's sign and
// bits below its leading one, and about 2 for its length, which its state byte gives).
double BvhDigitBits(float value, BvhNumberFormat number, BvhDigitMode mode, uint64_t code);
// Near codes among double codes cost every token of the record in the entropy of its states:
// on 19 bandai1 files re-printed from doubles with "%.17g", taking them where they saved 2 bits
// made the database 3.2% larger, 6 bits 0.6%, 10 bits 0.07%, 14 bits 0.01% (against none).
constexpr double kNearMargin = 12;
// The mode whose code for the token costs the fewest bits, a kNearDecimal code only where it
// saves kNearMargin bits (false: none has a code for it).
bool BvhDigitCodeOf(std::string_view token, float value, BvhNumberFormat number, BvhDigitMode* mode,
                    uint64_t* code);
// Whether any mode has a code for the token (what the reader asks; cheaper than BvhDigitCodeOf).
bool HasBvhDigitCode(std::string_view token, float value, BvhNumberFormat number);
// The token of a code (its length; 0 for a code that has none). `buffer` holds 96 bytes.
size_t BvhDigitToken(uint64_t code, float value, BvhNumberFormat number, BvhDigitMode mode,
                     char* buffer);

}  // namespace mocapdb::importers

namespace mocapdb::importers {

// A BvhFormat as bytes, for a database to store. The header is split off as a template: the
// header text with the Frames: count cut out, which every take on one skeleton shares (so a
// database keeps it once); the record holds the rest, the count and where it goes.
struct SerializedBvhFormat {
  std::string header_template;
  std::vector<uint8_t> record;
};
SerializedBvhFormat SerializeBvhFormat(const BvhFormat& format);
Status DeserializeBvhFormat(std::string_view header_template, std::span<const uint8_t> record,
                            BvhFormat* format);

// Text written from doubles ("%.6f" of 123.456789) has more digits than its floats keep, and each
// such token is an exception. Those whose token is the number format's own layout of their
// decimal can travel in the compressed clip instead of the record (runtime::EncodeClip's
// `decimals`, for which this gives them; its `carried` says which it took)...
std::vector<runtime::ValueDecimal> BvhExceptionDecimals(const BvhFormat& format, const Clip& clip);
// ...which then leaves them out of the format (marking it exceptions_in_clip)...
void DropCarriedExceptions(std::span<const uint64_t> carried, BvhFormat* format);
// ...and puts them back from runtime::DecodeClipDecimals' decimals. An error if a decimal has no
// token in the format or names a value that has an exception already (damaged data).
Status RestoreCarriedExceptions(std::span<const runtime::ValueDecimal> decimals, BvhFormat* format);

}  // namespace mocapdb::importers
