// Tokens of text printed from doubles as integer codes given their float (BvhDigitRange and
// friends in bvh.h). A token that reads as the float f lies in f's rounding interval, half a
// float ulp either side of f: about 2^29 doubles, or as many decimals of the format's last digit
// as fit there. Either count is known from f alone, so the decoder knows each code's range.
// Doubles that a program computed from text it read are often a few ulps from the double of
// that text (f's shortest decimal): counted from there, their codes are small numbers.
#include <charconv>
#include <cmath>
#include <cstring>

#include "bvh_text.h"
#include "mocapdb/importers/bvh.h"

namespace mocapdb::importers {

namespace {

// Doubles on either side of a normal float that can read as it: half its ulp is 2^28 of theirs.
constexpr int64_t kDoubleHalf = int64_t{1} << 28;
// The double nearest the float's shortest decimal is somewhere in that interval: twice as many
// either side of it.
constexpr int64_t kNearHalf = int64_t{1} << 29;
// Decimal grids finer than this are left to kDouble (which has at most 2^29 + 1 codes).
constexpr double kMaxDecimalHalf = double(int64_t{1} << 40);
constexpr int kMaxDecimalDigits = 18;  // a decimal's digits in an int64

// 10^e by exact products (exact to 1e22), the same bits on every IEEE platform.
double Pow10(int e) {
  double p = 1;
  for (int i = 0; i < (e < 0 ? -e : e); ++i) p *= 10;
  return e < 0 ? 1 / p : p;
}

// f's place among the decimals of the format's last digit: steps of 10^q, the step nearest f
// (`center`, of |f|), and how many steps a token of f can be from it (`half`).
struct DecimalGrid {
  int q = 0;
  int64_t center = 0, half = 0;
};

bool GridOf(float value, BvhNumberFormat number, DecimalGrid* g) {
  using Kind = BvhNumberFormat::Kind;
  if (!std::isnormal(value) || number.kind == Kind::kRepr) return false;
  const double a = std::fabs(double(value));
  char text[kNumberBuffer];
  std::to_chars_result r;
  int q = 0;
  if (number.kind == Kind::kFixed) {
    q = -number.digits;
    r = std::to_chars(text, text + sizeof(text), a, std::chars_format::fixed, number.digits);
  } else {
    const int p =
        number.kind == Kind::kGeneral ? std::max<int>(number.digits, 1) : number.digits + 1;
    if (p > kMaxDecimalDigits) return false;
    r = std::to_chars(text, text + sizeof(text), a, std::chars_format::scientific, p - 1);
  }
  if (r.ec != std::errc()) return false;
  int64_t center = 0;
  int count = 0;
  const char* p = text;
  for (; p < r.ptr && *p != 'e'; ++p) {
    if (*p == '.') continue;
    if (center == 0 && *p == '0') continue;
    if (++count > kMaxDecimalDigits) return false;
    center = center * 10 + (*p - '0');
  }
  if (number.kind != Kind::kFixed) {
    int e10 = 0;
    if (p == r.ptr || std::from_chars(p + 1 + (p[1] == '+'), r.ptr, e10).ec != std::errc())
      return false;
    q = e10 - count + 1;
  }
  if (q < -80 || q > 80) return false;
  int e2 = 0;
  std::frexp(a, &e2);  // a in [2^(e2-1), 2^e2): its ulp is 2^(e2-24)
  const double half = std::ldexp(1.0, e2 - 25) * Pow10(-q);
  if (!(half < kMaxDecimalHalf)) return false;
  // A token is within half an ulp of f, f within half a step of center: one step of margin for
  // the product's rounding.
  g->q = q;
  g->center = center;
  g->half = static_cast<int64_t>(half) + 2;
  return true;
}

uint64_t Magnitude(double x) {
  uint64_t u;
  std::memcpy(&u, &x, 8);
  return u & ~(uint64_t{1} << 63);
}

// Where a double mode counts from: the float itself, or the double its shortest decimal reads as
// (what a program that read the float's text into a double holds before its arithmetic).
double Origin(float value, BvhDigitMode mode) {
  if (mode == BvhDigitMode::kDouble) return double(value);
  char text[48];
  const auto r = std::to_chars(text, text + sizeof(text), value);
  double d = 0;
  std::from_chars(text, r.ptr, d);
  return d;
}

int64_t HalfRange(BvhDigitMode mode) {
  return mode == BvhDigitMode::kDouble ? kDoubleHalf : kNearHalf;
}
}  // namespace

uint64_t BvhDigitRange(float value, BvhNumberFormat number, BvhDigitMode mode) {
  if (mode != BvhDigitMode::kDecimal) {
    return std::isnormal(value) ? static_cast<uint64_t>(2 * HalfRange(mode) + 1) : 0;
  }
  DecimalGrid g;
  return GridOf(value, number, &g) ? static_cast<uint64_t>(2 * g.half + 1) : 0;
}

size_t BvhDigitToken(uint64_t code, float value, BvhNumberFormat number, BvhDigitMode mode,
                     char* buffer) {
  if (code >= BvhDigitRange(value, number, mode)) return 0;
  const bool negative = std::signbit(value);
  if (mode != BvhDigitMode::kDecimal) {
    uint64_t u = Magnitude(Origin(value, mode)) + code - static_cast<uint64_t>(HalfRange(mode));
    if (negative) u |= uint64_t{1} << 63;
    double x;
    std::memcpy(&x, &u, 8);
    return std::isfinite(x) ? FormatBvhDouble(x, number, buffer) : 0;
  }
  DecimalGrid g;
  GridOf(value, number, &g);
  const int64_t digits = g.center + static_cast<int64_t>(code) - g.half;
  if (digits <= 0) return 0;  // a token of f has f's sign, and zero is no normal float's
  return FormatBvhDecimal({0, digits, g.q, negative}, number, buffer);
}

bool BvhDigitCode(std::string_view token, float value, BvhNumberFormat number, BvhDigitMode mode,
                  uint64_t* code) {
  if (BvhDigitRange(value, number, mode) == 0) return false;
  const bool negative = std::signbit(value);
  if (mode != BvhDigitMode::kDecimal) {
    std::string_view digits = token;
    if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);  // printf's '+' flag
    double x = 0;
    const char* end = digits.data() + digits.size();
    const auto r = std::from_chars(digits.data(), end, x);
    if (r.ec != std::errc() || r.ptr != end || std::signbit(x) != negative) return false;
    const int64_t delta = static_cast<int64_t>(Magnitude(x) - Magnitude(Origin(value, mode)));
    const int64_t half = HalfRange(mode);
    if (delta < -half || delta > half) return false;
    *code = static_cast<uint64_t>(delta + half);
  } else {
    DecimalGrid g;
    runtime::ValueDecimal d;
    if (!GridOf(value, number, &g) || !TokenDecimal(token, number, &d) || d.digits == 0 ||
        d.negative != negative || d.exp < g.q || d.exp - g.q > kMaxDecimalDigits) {
      return false;
    }
    int64_t digits = d.digits;  // at the grid's exponent
    for (int i = g.q; i < d.exp; ++i) {
      if (digits > (int64_t{1} << 59)) return false;
      digits *= 10;
    }
    const int64_t delta = digits - g.center;
    if (delta < -g.half || delta > g.half) return false;
    *code = static_cast<uint64_t>(delta + g.half);
  }
  char buffer[kNumberBuffer];
  return std::string_view(buffer, BvhDigitToken(*code, value, number, mode, buffer)) == token;
}

double BvhDigitBits(float value, BvhNumberFormat number, BvhDigitMode mode, uint64_t code) {
  const uint64_t n = BvhDigitRange(value, number, mode);
  if (mode != BvhDigitMode::kNearDecimal) return std::log2(double(n));
  const uint64_t half = (n - 1) / 2;
  const uint64_t offset = code > half ? code - half : half - code;
  // The sign and the bits below the leading one, and about 2 bits for the length (its state: the
  // lengths of random offsets are 28-30 bits, 1-2 bits of entropy once zstd has the states).
  return (offset == 0 ? 0 : 1 + std::floor(std::log2(double(offset)))) + 2;
}

bool BvhDigitCodeOf(std::string_view token, float value, BvhNumberFormat number, BvhDigitMode* mode,
                    uint64_t* code) {
  double best = 0;
  bool found = false;
  for (const BvhDigitMode m :
       {BvhDigitMode::kDecimal, BvhDigitMode::kDouble, BvhDigitMode::kNearDecimal}) {
    uint64_t c = 0;
    if (!BvhDigitCode(token, value, number, m, &c)) continue;
    const double bits =
        BvhDigitBits(value, number, m, c) + (m == BvhDigitMode::kNearDecimal ? kNearMargin : 0);
    if (!found || bits < best) found = true, best = bits, *mode = m, *code = c;
  }
  return found;
}

bool HasBvhDigitCode(std::string_view token, float value, BvhNumberFormat number) {
  uint64_t code;
  return BvhDigitCode(token, value, number, BvhDigitMode::kNearDecimal, &code) ||
         BvhDigitCode(token, value, number, BvhDigitMode::kDecimal, &code);
}

}  // namespace mocapdb::importers
