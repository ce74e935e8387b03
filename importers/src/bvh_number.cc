// BVH numbers as text: how a decimal is laid out in each number format, FormatBvhNumber, and
// the token tests the format detection and the decimal exceptions use.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>

#include "bvh_text.h"
#include "mocapdb/importers/bvh.h"

namespace mocapdb::importers {

namespace {

// printf's exponent: "e", its sign, at least two digits.
char* LayOutExponent(int e10, char* out) {
  *out++ = 'e';
  *out++ = e10 < 0 ? '-' : '+';
  const int x = e10 < 0 ? -e10 : e10;
  if (x < 10) *out++ = '0';
  return std::to_chars(out, out + 8, x).ptr;
}

// Lays out a decimal (digits d[0..k), value d.ddd x 10^e10) as printf's %.Pg would print it,
// given k <= P, so that no rounding is involved. Returns the end of the output.
char* LayOutGeneral(bool negative, const char* d, int k, int e10, int precision, char* out) {
  if (negative) *out++ = '-';
  if (e10 < -4 || e10 >= precision) {
    *out++ = d[0];
    if (k > 1) {
      *out++ = '.';
      out = std::copy(d + 1, d + k, out);
    }
    return LayOutExponent(e10, out);
  }
  if (e10 < 0) {
    *out++ = '0';
    *out++ = '.';
    out = std::fill_n(out, -e10 - 1, '0');
    return std::copy(d, d + k, out);
  }
  for (int i = 0; i <= e10; ++i) *out++ = i < k ? d[i] : '0';
  if (k > e10 + 1) {
    *out++ = '.';
    out = std::copy(d + e10 + 1, d + k, out);
  }
  return out;
}

// Same for %.Df, given the decimal has at most D decimals.
char* LayOutFixed(bool negative, const char* d, int k, int e10, int decimals, char* out) {
  if (negative) *out++ = '-';
  if (e10 < 0) {
    *out++ = '0';
  } else {
    for (int i = 0; i <= e10; ++i) *out++ = i < k ? d[i] : '0';
  }
  if (decimals == 0) return out;
  *out++ = '.';
  for (int j = 1; j <= decimals; ++j) {  // digit at 10^-j
    const int i = e10 + j;
    *out++ = i >= 0 && i < k ? d[i] : '0';
  }
  return out;
}

// Same for %.De, given k <= D + 1.
char* LayOutScientific(bool negative, const char* d, int k, int e10, int decimals, char* out) {
  if (negative) *out++ = '-';
  *out++ = d[0];
  if (decimals > 0) {
    *out++ = '.';
    for (int i = 1; i <= decimals; ++i) *out++ = i < k ? d[i] : '0';
  }
  return LayOutExponent(e10, out);
}

// Same for Python's repr of the shortest decimal: positional for 1e-4 <= |x| < 1e16 with at
// least one decimal, else d.ddde-05.
char* LayOutRepr(bool negative, const char* d, int k, int e10, char* out) {
  if (e10 < -4 || e10 >= 16) {
    if (negative) *out++ = '-';
    *out++ = d[0];
    if (k > 1) {
      *out++ = '.';
      out = std::copy(d + 1, d + k, out);
    }
    return LayOutExponent(e10, out);
  }
  return LayOutFixed(negative, d, k, e10, std::max(1, k - 1 - e10), out);
}

// The shortest decimal of a to_chars scientific form ("-9.241e+01"): sign, digits, exponent.
struct ShortestDecimal {
  bool negative = false, zero = false;
  char digits[24];
  int k = 0, e10 = 0;
};
ShortestDecimal ParseScientific(const char* p, const char* end) {
  ShortestDecimal s;
  s.negative = p < end && *p == '-';
  if (s.negative) ++p;
  for (; p < end && *p != 'e' && s.k < 24; ++p) {
    if (*p != '.') s.digits[s.k++] = *p;
  }
  if (p < end && *p == 'e') std::from_chars(p + 1 + (p[1] == '+'), end, s.e10);
  s.zero = s.k == 1 && s.digits[0] == '0';
  if (s.zero) s.e10 = 0;
  return s;
}

// printf's '+' and 'E' flags on text laid out without them (n characters in buffer).
size_t ApplyFlags(BvhNumberFormat number, char* buffer, size_t n) {
  if (number.upper) std::replace(buffer, buffer + n, 'e', 'E');
  if (number.plus && n > 0 && buffer[0] != '-' && n + 1 < kNumberBuffer) {
    std::memmove(buffer + 1, buffer, n);
    buffer[0] = '+';
    ++n;
  }
  return n;
}

// A token as it would read without the flags of `number` ("+1.5E+02" -> "1.5e+02" in `out`),
// or false if the flags say it cannot be one of its tokens (a non-negative value without its
// '+', a lower-case exponent under %E).
bool StripFlags(std::string_view token, BvhNumberFormat number, char* out,
                std::string_view* plain) {
  if (token.size() >= kNumberBuffer) return false;
  if (number.plus) {
    if (token.empty() || (token[0] != '+' && token[0] != '-')) return false;
    if (token[0] == '+') {
      token.remove_prefix(1);
      if (!token.empty() && (token[0] == '-' || token[0] == '+')) return false;  // "+-1.5"
    }
  }
  const size_t n = token.copy(out, token.size());
  if (number.upper) {
    for (size_t i = 0; i < n; ++i) {
      if (out[i] == 'e') return false;
      if (out[i] == 'E') out[i] = 'e';
    }
  }
  *plain = std::string_view(out, n);
  return true;
}

std::chars_format CharsFormat(BvhNumberFormat number) {
  return number.kind == BvhNumberFormat::Kind::kFixed        ? std::chars_format::fixed
         : number.kind == BvhNumberFormat::Kind::kScientific ? std::chars_format::scientific
                                                             : std::chars_format::general;
}

// printf of a double's own value (repr: its shortest decimal, as Python's repr of a float).
size_t FormatPlainDouble(double value, BvhNumberFormat number, char* buffer) {
  if (number.kind == BvhNumberFormat::Kind::kRepr) {
    char sci[48];
    const auto rs = std::to_chars(sci, sci + sizeof(sci), value, std::chars_format::scientific);
    const ShortestDecimal d = ParseScientific(sci, rs.ptr);
    return static_cast<size_t>(LayOutRepr(d.negative, d.digits, d.k, d.e10, buffer) - buffer);
  }
  const auto r = std::to_chars(buffer, buffer + kNumberBuffer - 1, value, CharsFormat(number),
                               static_cast<int>(number.digits));
  return r.ec == std::errc() ? static_cast<size_t>(r.ptr - buffer) : 0;
}

size_t FormatPlain(float value, BvhNumberFormat number, char* buffer) {
  // The float's own value: printf of the double it converts to (repr: the shortest decimal that
  // reads back as that double, as Python's float() has it).
  if (number.exact_float) return FormatPlainDouble(double(value), number, buffer);
  // The shortest decimal that reads back as `value`...
  char sci[48];
  const auto rs = std::to_chars(sci, sci + sizeof(sci), value, std::chars_format::scientific);
  const ShortestDecimal d = ParseScientific(sci, rs.ptr);
  if (number.kind == BvhNumberFormat::Kind::kRepr)
    return static_cast<size_t>(LayOutRepr(d.negative, d.digits, d.k, d.e10, buffer) - buffer);
  const int k = d.k, e10 = d.e10;
  // ...printed as printf would print it. When the decimal fits the format no rounding happens
  // and the digits are laid out directly; otherwise printf semantics through to_chars.
  char* out = nullptr;
  if (number.kind == BvhNumberFormat::Kind::kGeneral && k <= number.digits && number.digits > 0) {
    out = LayOutGeneral(d.negative, d.digits, k, e10, number.digits, buffer);
  }
  // (Fixed: only while the double of the decimal is within half a unit of the last decimal, so
  // printf's rounding gives back the decimal itself.)
  if (number.kind == BvhNumberFormat::Kind::kFixed && (d.zero || k - 1 - e10 <= number.digits) &&
      e10 + number.digits < 15) {
    out = LayOutFixed(d.negative, d.digits, k, e10, number.digits, buffer);
  }
  // (Scientific: while at most 15 significant digits are printed, which a double's rounding
  // error does not reach.)
  if (number.kind == BvhNumberFormat::Kind::kScientific && k <= number.digits + 1 &&
      number.digits < 15) {
    out = LayOutScientific(d.negative, d.digits, k, e10, number.digits, buffer);
  }
  if (out != nullptr) return static_cast<size_t>(out - buffer);
  double decimal = 0;
  std::from_chars(sci, rs.ptr, decimal);
  const auto r = std::to_chars(buffer, buffer + kNumberBuffer - 1, decimal, CharsFormat(number),
                               static_cast<int>(number.digits));
  return static_cast<size_t>(r.ptr - buffer);
}

bool PlainTokenMatches(std::string_view token, float value, BvhNumberFormat number, char* buffer);
size_t FormatPlainDecimal(const runtime::ValueDecimal& decimal, BvhNumberFormat number,
                          char* buffer);
bool PlainTokenDecimal(std::string_view token, BvhNumberFormat number, runtime::ValueDecimal* out);

}  // namespace

size_t FormatBvhNumber(float value, BvhNumberFormat number, char* buffer) {
  return ApplyFlags(number, buffer, FormatPlain(value, number, buffer));
}

bool TokenMatches(std::string_view token, float value, BvhNumberFormat number, char* buffer) {
  if (!number.plus && !number.upper) return PlainTokenMatches(token, value, number, buffer);
  char stripped[kNumberBuffer];
  std::string_view plain;
  if (!StripFlags(token, number, stripped, &plain)) return false;
  number.plus = number.upper = false;
  return PlainTokenMatches(plain, value, number, buffer);
}

size_t FormatBvhDouble(double value, BvhNumberFormat number, char* buffer) {
  const size_t n = FormatPlainDouble(value, number, buffer);
  return n == 0 ? 0 : ApplyFlags(number, buffer, n);
}

size_t FormatBvhDecimal(const runtime::ValueDecimal& decimal, BvhNumberFormat number,
                        char* buffer) {
  return ApplyFlags(number, buffer, FormatPlainDecimal(decimal, number, buffer));
}

bool TokenDecimal(std::string_view token, BvhNumberFormat number, runtime::ValueDecimal* out) {
  if (!number.plus && !number.upper) return PlainTokenDecimal(token, number, out);
  char stripped[kNumberBuffer];
  std::string_view plain;
  if (!StripFlags(token, number, stripped, &plain)) return false;
  number.plus = number.upper = false;
  return PlainTokenDecimal(plain, number, out);
}

namespace {

// True if FormatPlain(value, number) would print exactly `token` (which parsed to value).
// A token of at most 6 significant digits is the shortest decimal of its normal float (6 digits
// always round-trip through float32's normal range, and a shorter decimal cannot fall in the
// float's rounding interval), so its own digits are laid out and compared: no float-to-text
// conversion. Others take the general path, and so do tokens that became a denormal (fewer
// digits) or underflowed to zero ("1e-81" reads as 0, which prints as "0").
bool PlainTokenMatches(std::string_view token, float value, BvhNumberFormat number, char* buffer) {
  if (number.exact_float || number.kind == BvhNumberFormat::Kind::kRepr) {
    return std::string_view(buffer, FormatPlain(value, number, buffer)) == token;
  }
  const char* p = token.data();
  const char* end = p + token.size();
  const bool negative = p < end && *p == '-';
  if (negative) ++p;
  char digits[16];
  int k = 0, int_len = 0, first = -1, last = -1, count = 0;
  bool point = false;
  for (; p < end && *p != 'e' && *p != 'E'; ++p) {
    if (*p == '.') {
      if (point) return false;
      point = true;
      continue;
    }
    if (*p < '0' || *p > '9') return false;  // '+', '.5'-style or junk: printf never writes it
    if (!point) ++int_len;
    if (*p != '0') {
      if (first < 0) first = count;
      last = count;
    }
    if (first >= 0 && k < 16) digits[k++] = *p;
    ++count;
  }
  int exp = 0;
  if (p < end) {
    const char* e = p + 1 + (p + 1 < end && p[1] == '+');
    if (std::from_chars(e, end, exp).ptr != end) return false;
  }
  const int significant = first < 0 ? 1 : last - first + 1;
  if (significant > 6 || (first >= 0 && !std::isnormal(value))) {
    return std::string_view(buffer, FormatPlain(value, number, buffer)) == token;
  }
  int e10 = 0;
  if (first < 0) {
    digits[0] = '0';
  } else {
    e10 = int_len - 1 - first + exp;
  }
  k = significant;
  // More digits than the format keeps: printf would round to another decimal, not the token.
  char* out = nullptr;
  if (number.kind == BvhNumberFormat::Kind::kGeneral) {
    if (k > number.digits) return false;
    out = LayOutGeneral(negative, digits, k, e10, number.digits, buffer);
  } else if (number.kind == BvhNumberFormat::Kind::kScientific) {
    if (k > number.digits + 1) return false;
    if (number.digits >= 15) {
      return std::string_view(buffer, FormatPlain(value, number, buffer)) == token;
    }
    out = LayOutScientific(negative, digits, k, e10, number.digits, buffer);
  } else {
    if (first >= 0 && k - 1 - e10 > number.digits) return false;
    if (e10 + number.digits >= 15) {
      return std::string_view(buffer, FormatPlain(value, number, buffer)) == token;
    }
    out = LayOutFixed(negative, digits, k, e10, number.digits, buffer);
  }
  return std::string_view(buffer, static_cast<size_t>(out - buffer)) == token;
}

size_t FormatPlainDecimal(const runtime::ValueDecimal& decimal, BvhNumberFormat number,
                          char* buffer) {
  if (decimal.digits < 0 || decimal.exp < -400 || decimal.exp > 400) return 0;
  char d[24];
  int k = static_cast<int>(std::to_chars(d, d + sizeof(d), decimal.digits).ptr - d);
  int exp = decimal.digits == 0 ? 0 : decimal.exp;
  while (k > 1 && d[k - 1] == '0') --k, ++exp;
  const int e10 = exp + k - 1;  // the exponent of the first digit
  // Positional layouts write about |e10| + digits characters: keep them inside the buffer.
  if (e10 > 60 || e10 < -60) return 0;
  char* out = nullptr;
  switch (number.kind) {
    case BvhNumberFormat::Kind::kGeneral:
      if (number.digits == 0 || k > number.digits) return 0;
      out = LayOutGeneral(decimal.negative, d, k, e10, number.digits, buffer);
      break;
    case BvhNumberFormat::Kind::kFixed:
      if (decimal.digits != 0 && -exp > number.digits) return 0;
      out = LayOutFixed(decimal.negative, d, k, e10, number.digits, buffer);
      break;
    case BvhNumberFormat::Kind::kScientific:
      if (k > number.digits + 1) return 0;
      out = LayOutScientific(decimal.negative, d, k, e10, number.digits, buffer);
      break;
    case BvhNumberFormat::Kind::kRepr:
      out = LayOutRepr(decimal.negative, d, k, e10, buffer);
      break;
  }
  return static_cast<size_t>(out - buffer);
}

bool PlainTokenDecimal(std::string_view token, BvhNumberFormat number, runtime::ValueDecimal* out) {
  const char* p = token.data();
  const char* end = p + token.size();
  runtime::ValueDecimal d;
  d.negative = p < end && *p == '-';
  if (d.negative) ++p;
  int significant = 0, after_point = 0, digit_count = 0;
  bool point = false;
  for (; p < end && *p != 'e' && *p != 'E'; ++p) {
    if (*p == '.' && !point) {
      point = true;
      continue;
    }
    if (*p < '0' || *p > '9') return false;
    ++digit_count;
    after_point += point;
    if (d.digits == 0 && *p == '0') continue;  // leading zeros
    if (++significant > 18) return false;
    d.digits = d.digits * 10 + (*p - '0');
  }
  if (digit_count == 0) return false;
  int exp = 0;
  if (p < end) {
    const char* e = p + 1 + (p + 1 < end && p[1] == '+');
    if (std::from_chars(e, end, exp).ptr != end || exp < -400 || exp > 400) return false;
  }
  d.exp = exp - after_point;
  if (d.digits == 0) d.exp = 0;
  while (d.digits != 0 && d.digits % 10 == 0) d.digits /= 10, ++d.exp;
  char buffer[kNumberBuffer];
  const size_t n = FormatPlainDecimal(d, number, buffer);
  if (n == 0 || std::string_view(buffer, n) != token) return false;
  *out = d;
  return true;
}

}  // namespace
}  // namespace mocapdb::importers
