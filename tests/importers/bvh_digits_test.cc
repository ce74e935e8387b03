// Tokens of text printed from doubles as integer codes given their float (BvhDigitCode): every
// printf of a double comes back from its code, the code is within the value's range, the mode
// with the fewer codes is taken, and tokens that no double of the format prints have no code.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "bvh_text.h"
#include "mocapdb/importers/bvh.h"

namespace mocapdb::importers {
namespace {

using Kind = BvhNumberFormat::Kind;
using testing::DoublePrintedBvh;

// Doubles of every magnitude a float holds, both signs, with all 53 bits random.
double RandomDouble(std::mt19937_64& rng) {
  const double mantissa = std::uniform_real_distribution<double>(1.0, 2.0)(rng);
  const int e2 = std::uniform_int_distribution<int>(-120, 120)(rng);
  return (rng() & 1 ? -1 : 1) * std::ldexp(mantissa, e2);
}

// Python's repr of a double, written here without the importers' code: the shortest digits,
// positional from 1e-4 to below 1e16 with ".0" on whole numbers, else "1.5e-05".
std::string PythonRepr(double x) {
  char buffer[64];
  const double a = std::fabs(x);
  const bool positional = a >= 1e-4 && a < 1e16;
  const auto r =
      std::to_chars(buffer, buffer + sizeof(buffer), x,
                    positional ? std::chars_format::fixed : std::chars_format::scientific);
  std::string s(buffer, r.ptr);
  if (positional && s.find('.') == std::string::npos) s += ".0";
  return s;
}

struct Case {
  const char* spec;  // printf's, or nullptr for repr
  BvhNumberFormat number;
  BvhDigitMode expected;  // the mode with the fewer codes
};

TEST(BvhDigits, PrintfOfDoublesComesBackFromItsCode) {
  const Case cases[] = {
      {"%.17g", {Kind::kGeneral, 17}, BvhDigitMode::kDouble},
      {"%.18e", {Kind::kScientific, 18}, BvhDigitMode::kDouble},
      {"%+.17E", {Kind::kScientific, 17, false, true, true}, BvhDigitMode::kDouble},
      {nullptr, {Kind::kRepr, 0}, BvhDigitMode::kDouble},
      {"%.15g", {Kind::kGeneral, 15}, BvhDigitMode::kDecimal},
      {"%.13e", {Kind::kScientific, 13}, BvhDigitMode::kDecimal},
  };
  std::mt19937_64 rng(29);
  char printed[96], buffer[96];
  for (const Case& c : cases) {
    SCOPED_TRACE(c.spec != nullptr ? c.spec : "repr");
    int expected_mode = 0;
    for (int i = 0; i < 20000; ++i) {
      const double x = RandomDouble(rng);
      const std::string token = c.spec != nullptr
                                    ? std::string(printed, std::snprintf(printed, 96, c.spec, x))
                                    : PythonRepr(x);
      float value = 0;  // as the reader reads it (a '+' aside)
      const size_t plus = token[0] == '+';
      ASSERT_EQ(std::from_chars(token.data() + plus, token.data() + token.size(), value).ec,
                std::errc())
          << token;
      if (!std::isnormal(value)) continue;
      BvhDigitMode mode;
      uint64_t code = 0;
      ASSERT_TRUE(BvhDigitCodeOf(token, value, c.number, &mode, &code)) << token;
      ASSERT_LT(code, BvhDigitRange(value, c.number, mode));
      ASSERT_EQ(std::string_view(buffer, BvhDigitToken(code, value, c.number, mode, buffer)),
                token);
      // No other mode's code for the token costs fewer bits (a near code: kNearMargin fewer).
      const auto bits = [&](BvhDigitMode m, uint64_t k) {
        return BvhDigitBits(value, c.number, m, k) +
               (m == BvhDigitMode::kNearDecimal ? kNearMargin : 0);
      };
      for (const BvhDigitMode other :
           {BvhDigitMode::kDecimal, BvhDigitMode::kDouble, BvhDigitMode::kNearDecimal}) {
        uint64_t other_code;
        if (BvhDigitCode(token, value, c.number, other, &other_code)) {
          ASSERT_LE(bits(mode, code), bits(other, other_code)) << token;
        }
      }
      expected_mode += mode == c.expected;
    }
    // Random digits below the float: the expected mode, but where the expected one has no code
    // (a decimal one power of ten from its float's digits) or another is cheaper.
    EXPECT_GT(expected_mode, 19000);
  }
}

// A double computed from text that was read (degrees to radians and back) is a few ulps from the
// double of that text: its code counts from there, in a few bits.
TEST(BvhDigits, DoublesComputedFromReadTextAreNearCodes) {
  std::mt19937_64 rng(5);
  char text[64], printed[96];
  int off = 0;
  for (int i = 0; i < 5000; ++i) {
    const float value = static_cast<float>(std::uniform_real_distribution<double>(-180, 180)(rng));
    double read = 0;
    std::from_chars(text, std::to_chars(text, text + sizeof(text), value).ptr, read);
    const double x = read * (M_PI / 180) * (180 / M_PI);
    if (x == read) continue;  // then %.17g prints the float's shortest digits' double
    ++off;
    const int n = std::snprintf(printed, sizeof(printed), "%.17g", x);
    BvhDigitMode mode;
    uint64_t code = 0;
    const BvhNumberFormat g17{Kind::kGeneral, 17};
    ASSERT_TRUE(BvhDigitCodeOf({printed, size_t(n)}, value, g17, &mode, &code)) << printed;
    EXPECT_EQ(mode, BvhDigitMode::kNearDecimal) << printed;
    EXPECT_LE(BvhDigitBits(value, g17, mode, code), 6) << printed;
  }
  EXPECT_GT(off, 500);
}

TEST(BvhDigits, RangesAreTheDoublesOrDecimalsAFloatCanReadAs) {
  const float value = 123.456f;  // in [64, 128): an ulp of 2^-17, 2^29 doubles
  EXPECT_EQ(BvhDigitRange(value, {Kind::kGeneral, 17}, BvhDigitMode::kDouble),
            (uint64_t{1} << 29) + 1);
  // Counted from the double of its shortest decimal, anywhere in that interval: twice as many.
  EXPECT_EQ(BvhDigitRange(value, {Kind::kRepr, 0}, BvhDigitMode::kNearDecimal),
            (uint64_t{1} << 30) + 1);
  // %.15g: steps of 1e-12, half an ulp (3.8e-6) either side: about 7.6e6 codes.
  const uint64_t decimal = BvhDigitRange(value, {Kind::kGeneral, 15}, BvhDigitMode::kDecimal);
  EXPECT_GT(decimal, 7'600'000u);
  EXPECT_LT(decimal, 7'700'000u);
  // None for zeros, denormals, or decimal steps of a format that has no fixed last digit.
  for (const float v : {0.0f, -0.0f, 1e-40f}) {
    EXPECT_EQ(BvhDigitRange(v, {Kind::kGeneral, 17}, BvhDigitMode::kDouble), 0u) << v;
  }
  EXPECT_EQ(BvhDigitRange(value, {Kind::kRepr, 0}, BvhDigitMode::kDecimal), 0u);
  EXPECT_EQ(BvhDigitRange(value, {Kind::kScientific, 18}, BvhDigitMode::kDecimal), 0u);
}

TEST(BvhDigits, TokensThatNoDoubleOfTheFormatPrintsHaveNoCode) {
  BvhDigitMode mode;
  uint64_t code;
  const BvhNumberFormat g17{Kind::kGeneral, 17};
  // More digits than %.17g prints; a '+' the format does not write; another value; zero.
  EXPECT_FALSE(BvhDigitCodeOf("1.2345678901234567891", 1.2345679f, g17, &mode, &code));
  EXPECT_FALSE(BvhDigitCodeOf("+1.2345678901234567", 1.2345679f, g17, &mode, &code));
  EXPECT_FALSE(BvhDigitCodeOf("2.2345678901234567", 1.2345679f, g17, &mode, &code));
  EXPECT_FALSE(BvhDigitCodeOf("-1.2345678901234567", 1.2345679f, g17, &mode, &code));
  EXPECT_FALSE(BvhDigitCodeOf("0", 0.0f, g17, &mode, &code));
  EXPECT_FALSE(BvhDigitCodeOf("1.2345678901234567e+00", 1.2345679f, g17, &mode, &code));
  EXPECT_TRUE(BvhDigitCodeOf("1.2345678901234567", 1.2345679f, g17, &mode, &code));
}

// Any code of any value gives a token or nothing: a damaged record cannot crash the reader.
TEST(BvhDigits, EveryCodeGivesATokenOrNone) {
  std::mt19937_64 rng(7);
  char buffer[96];
  const BvhNumberFormat formats[] = {
      {Kind::kGeneral, 17}, {Kind::kScientific, 18}, {Kind::kFixed, 20},     {Kind::kRepr, 0},
      {Kind::kFixed, 6},    {Kind::kGeneral, 1},     {Kind::kScientific, 0}, {Kind::kGeneral, 24}};
  for (const BvhNumberFormat& number : formats) {
    for (int i = 0; i < 2000; ++i) {
      const float value = static_cast<float>(RandomDouble(rng));
      for (const BvhDigitMode mode :
           {BvhDigitMode::kDecimal, BvhDigitMode::kDouble, BvhDigitMode::kNearDecimal}) {
        const uint64_t n = BvhDigitRange(value, number, mode);
        for (const uint64_t code : {uint64_t{0}, n / 2, n - 1, n, rng()}) {
          const size_t len = BvhDigitToken(code, value, number, mode, buffer);
          EXPECT_LT(len, 96u);
          if (code >= n) {
            EXPECT_EQ(len, 0u);
          }
        }
      }
    }
  }
}

// Text printed from doubles with 17 to 19 digits is a number format with exceptions (which a
// database codes), not verbatim text, and comes back byte for byte.
TEST(BvhDigits, TextOfDoublesIsAFormatWithExceptions) {
  for (const char* spec : {"%.18e", "%.17g", "%.16g"}) {
    SCOPED_TRACE(spec);
    const std::string text = DoublePrintedBvh(60, spec);
    Clip clip;
    BvhFormat format;
    ASSERT_TRUE(ReadBvh(text, "doubles.bvh", &clip, &format).ok());
    EXPECT_FALSE(format.motion_verbatim);
    EXPECT_GT(format.exceptions.size(), clip.values.size() / 2);
    std::string out;
    ASSERT_TRUE(WriteBvh(clip, format, &out).ok());
    EXPECT_EQ(out, text);
  }
}

}  // namespace
}  // namespace mocapdb::importers
