// How a channel's values map to integers. Residuals are differences of these indices, so they
// count steps of the channel's own precision: decimal steps for values that came from decimal
// text (a "%g"-style value with P significant digits, or a fixed value with D decimals), steps of
// 1/N for glTF's normalized integers (gltfpack stores rotations as 16-bit ones), or float32 ulps
// for anything else. Every mapping is monotone in value (with -0 just below +0) and uses
// only IEEE arithmetic and fixed tables, never libm, so encoder and decoder agree on every
// platform.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

namespace mocapdb::runtime::codec {

enum class System : uint8_t {
  kConstant = 0,  // one value for the whole clip
  kFloatBits = 1,
  kGeneral = 2,  // m * 10^q, m < 10^P
  kFixed = 3,    // m * 10^-D
  // float(m) / N, |m| <= N, with N the normalized integer's largest value, a code in `digits`:
  // 1 byte (127), 2 unsigned byte (255), 3 short (32767), 4 unsigned short (65535). The quotient
  // is the glTF importer's (and the spec's) conversion, one IEEE division. Stored as a float-bits
  // tag with the code in its digits (bitstream version 7).
  kNormalized = 4,
};

struct NumberSystem {
  System system = System::kFloatBits;
  uint8_t digits = 0;  // P for kGeneral, D for kFixed, the divisor's code for kNormalized
};

constexpr int kNormalizedCodes = 4;
inline constexpr int64_t kNormalizedDivisors[kNormalizedCodes + 1] = {1, 127, 255, 32767, 65535};

constexpr int kMaxGeneralDigits = 8;
constexpr int kMaxFixedDecimals = 12;

// The shortest decimal that reads back as a finite float: value = digits * 10^exp.
struct Decimal {
  int64_t digits = 0;
  int16_t count = 0;  // significant digits
  int16_t exp = 0;
  bool negative = false;
  bool finite = false;
};
Decimal ShortestDecimal(float value);
// digits * 10^exp without trailing zeros (as ShortestDecimal gives them: zero is 0, count 1, exp
// 0); not finite for more than 18 digits or an exponent beyond float32's decimals.
Decimal NormalDecimal(int64_t digits, int exp, bool negative);
// The decimal an index of a decimal system stands for (not finite for other systems).
Decimal IndexDecimal(NumberSystem ns, int64_t index);
inline bool SameDecimal(const Decimal& a, const Decimal& b) {
  return a.finite && b.finite && a.digits == b.digits && a.exp == b.exp && a.negative == b.negative;
}

// Index of a float in the system. For the decimal systems the value's shortest round-trip
// decimal (given, as computed by ShortestDecimal) is used; returns false if it does not fit the
// system or does not decode back to the same bits (the encoder then picks another system).
bool ExactIndex(NumberSystem ns, float value, const Decimal& decimal, int64_t* index);

// The float a decimal reads as, correctly rounded as a text parser reads it; false for one
// NormalDecimal refuses.
bool DecimalReadsAs(int64_t digits, int exp, bool negative, float* value);

// The encoder's choice for one channel: float bits or a normalized system (unless decimal_only),
// or a decimal system that its values' decimals (`decimals`, one per frame; with use_decimals)
// fit exactly: of the systems that code every value exactly, the one
// whose indices extrapolate best in time (a proxy for the coded size). The values are
// values[f * stride]; `index` receives each one's index. False if no candidate fits (only
// possible with decimal_only).
bool ChooseNumberSystem(std::span<const float> values, size_t stride, uint32_t frames,
                        const std::vector<Decimal>& decimals, bool use_decimals, bool decimal_only,
                        NumberSystem* ns, std::vector<int64_t>* index);

// Precision step near |value| (for the encoder's cost estimates), in value units.
double StepNear(NumberSystem ns, float value);

namespace detail {
// Exponent range of normalized general decimals: float32 spans 1.4e-45 .. 3.4e38.
constexpr int kMinExp10 = -46 - kMaxGeneralDigits;
constexpr int kMaxExp10 = 39;

inline constexpr double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                    1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                    1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
inline constexpr float kPow10f[] = {1e0f, 1e1f, 1e2f, 1e3f, 1e4f, 1e5f,
                                    1e6f, 1e7f, 1e8f, 1e9f, 1e10f};
inline constexpr int64_t kPow10i[] = {
    1,        10,        100,        1000,        10000,        100000,       1000000,
    10000000, 100000000, 1000000000, 10000000000, 100000000000, 1000000000000};

// Classes of a general system: one per decimal exponent, each holding 9 * 10^(P-1) values.
inline int64_t ClassSize(int digits) { return 9 * kPow10i[digits - 1]; }

// m * 10^q as float. Exact operands and one IEEE operation give a correctly rounded float
// (Clinger's fast path); elsewhere a double is computed and rounded to float, which the encoder
// verifies value by value.
inline float DecimalToFloat(int64_t m, int q) {
  if (m < (int64_t{1} << 24) && q >= -10 && q <= 10) {
    const float fm = static_cast<float>(m);
    return q >= 0 ? fm * kPow10f[q] : fm / kPow10f[-q];
  }
  double d = static_cast<double>(m);
  while (q > 22) d *= 1e22, q -= 22;
  while (q < -22) d /= 1e22, q += 22;
  d = q >= 0 ? d * kPow10[q] : d / kPow10[-q];
  return static_cast<float>(d);
}

// 10^e as a double: exact up to 1e22, a fixed product beyond (only used for predictions).
constexpr double Pow10(int e) {
  double d = 1.0;
  while (e > 22) d *= 1e22, e -= 22;
  while (e < -22) d /= 1e22, e += 22;
  return e >= 0 ? d * kPow10[e] : d / kPow10[-e];
}

// Powers of ten as doubles from 10^-kPowRange to 10^kPowRange, built once with Pow10 so that every
// platform has the same table.
constexpr int kPowRange = 80;
struct PowTable {
  double v[2 * kPowRange + 1];
  constexpr PowTable() : v() {
    for (int e = -kPowRange; e <= kPowRange; ++e) v[e + kPowRange] = Pow10(e);
  }
  constexpr double operator()(int e) const { return v[e + kPowRange]; }
};
// Built at compile time (IEEE arithmetic, as at run time): no static-initialization order issue.
inline constexpr PowTable kPowTable{};

// floor(log2(a)) for a finite positive double, from its exponent bits (denormals: close enough
// for a first guess, corrected by the caller).
inline int BinaryExponent(double a) {
  uint64_t bits;
  std::memcpy(&bits, &a, 8);
  return static_cast<int>((bits >> 52) & 0x7FF) - 1023;
}

// Splits k into class and offset with a divisor the compiler knows (a division by a variable is
// the slowest instruction on the decoder's path).
template <int64_t kSize>
inline void Split(int64_t k, int64_t* cls, int64_t* offset) {
  *cls = k / kSize;
  *offset = k - *cls * kSize;
}
inline void SplitClass(int digits, int64_t k, int64_t* cls, int64_t* offset) {
  switch (digits) {
    case 1:
      return Split<9>(k, cls, offset);
    case 2:
      return Split<90>(k, cls, offset);
    case 3:
      return Split<900>(k, cls, offset);
    case 4:
      return Split<9000>(k, cls, offset);
    case 5:
      return Split<90000>(k, cls, offset);
    case 6:
      return Split<900000>(k, cls, offset);
    case 7:
      return Split<9000000>(k, cls, offset);
    default:
      return Split<90000000>(k, cls, offset);
  }
}

inline int64_t SignedIndex(bool negative, int64_t magnitude_index) {
  return negative ? -magnitude_index - 1 : magnitude_index;  // -0 -> -1, just below +0
}

// Stores v with its sign bit flipped where sign (0 or -1) is -1.
inline void StoreSigned(float v, int64_t sign, float* value) {
  uint32_t u;
  std::memcpy(&u, &v, 4);
  u ^= static_cast<uint32_t>(sign) & 0x80000000u;
  std::memcpy(value, &u, 4);
}

inline int64_t FloatBitsIndex(float value) {
  uint32_t u;
  std::memcpy(&u, &value, 4);
  return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}

}  // namespace detail

// The float an index stands for (false for an index outside the system's range), and the
// index's class: the values of one class are evenly spaced (a decimal exponent and sign of a
// general system, a sign of a fixed one, a binade of float bits), so that in one class a time
// prediction is exact integer arithmetic on indices (a normalized system is one class).
inline bool IndexToFloat(NumberSystem ns, int64_t index, float* value, int64_t* cls) {
  using namespace detail;  // NOLINT
  if (ns.system == System::kFloatBits) {
    if (index < 0 || index > 0xFFFFFFFFll) return false;
    const uint32_t m = static_cast<uint32_t>(index);
    const uint32_t u = (m & 0x80000000u) ? (m & 0x7FFFFFFFu) : ~m;
    std::memcpy(value, &u, 4);
    *cls = index >> 23;
    return true;
  }
  // The sign as a mask, not a branch: values near zero change sign at random.
  const int64_t sign = index >> 63;        // 0 or -1
  const int64_t magnitude = index ^ sign;  // -(index + 1) for a negative index
  float v = 0;
  int64_t k = 0;
  if (ns.system == System::kGeneral) {
    if (magnitude > 0) {
      int64_t offset = 0;
      SplitClass(ns.digits, magnitude - 1, &k, &offset);
      if (k > kMaxExp10 - kMinExp10) return false;
      v = DecimalToFloat(offset + kPow10i[ns.digits - 1], static_cast<int>(k) + kMinExp10);
      ++k;
    }
  } else if (ns.system == System::kFixed) {
    if (magnitude >= (int64_t{1} << 52)) return false;
    v = DecimalToFloat(magnitude, -ns.digits);
  } else if (ns.system == System::kNormalized) {  // last: the decimal systems' path is hotter
    const int64_t n = kNormalizedDivisors[ns.digits];
    if (index < -n || index > n) return false;
    *value = static_cast<float>(index) / static_cast<float>(n);
    *cls = 0;
    return true;
  } else {
    return false;
  }
  StoreSigned(v, sign, value);
  *cls = k ^ sign;  // -k - 1 for a negative index
  return true;
}
inline bool IndexToFloat(NumberSystem ns, int64_t index, float* value) {
  int64_t cls;
  return IndexToFloat(ns, index, value, &cls);
}
// IndexToFloat through the last general class it met: a channel stays in one decimal exponent
// for many frames, and inside it the float is the fast path of DecimalToFloat without the class
// split (the same bits). Classes whose decimals are not all below 2^24 with |q| <= 10 are not
// kept, and fall to IndexToFloat every time.
struct GeneralClassCache {
  int64_t lo = 1, hi = 0;  // magnitudes of the class kept (none yet)
  int64_t cls = 0, m_lo = 0;
  float scale = 1;
  bool divide = false;
};
// Always inlined: the decoder's hot path (out of line it costs about a tenth more instructions).
[[gnu::always_inline]] inline bool IndexToFloat(NumberSystem ns, int64_t index,
                                                GeneralClassCache* c, float* value, int64_t* cls) {
  using namespace detail;  // NOLINT
  const int64_t sign = index >> 63;
  const int64_t magnitude = index ^ sign;
  if (magnitude >= c->lo && magnitude <= c->hi) {
    const float fm = static_cast<float>(magnitude - c->lo + c->m_lo);
    StoreSigned(c->divide ? fm / c->scale : fm * c->scale, sign, value);
    *cls = c->cls ^ sign;
    return true;
  }
  if (!IndexToFloat(ns, index, value, cls)) return false;
  if (ns.system == System::kGeneral && magnitude > 0 && ns.digits <= 7) {
    const int64_t k = (*cls ^ sign) - 1;  // the class split of magnitude - 1
    const int64_t q = k + kMinExp10;
    if (q >= -10 && q <= 10) {
      c->lo = k * ClassSize(ns.digits) + 1;
      c->hi = (k + 1) * ClassSize(ns.digits);
      c->cls = k + 1;
      c->m_lo = kPow10i[ns.digits - 1];
      c->scale = kPow10f[q < 0 ? -q : q];
      c->divide = q < 0;
    }
  }
  return true;
}

// The class alone (IndexToFloat); an index out of range has none that matters (-1).
inline int64_t IndexClass(NumberSystem ns, int64_t index) {
  float value;
  int64_t cls;
  return IndexToFloat(ns, index, &value, &cls) ? cls : -1;
}

// The indices of class `cls` (as IndexToFloat gives it): [lo, hi].
inline void ClassBounds(NumberSystem ns, int64_t cls, int64_t* lo, int64_t* hi) {
  using namespace detail;  // NOLINT
  if (ns.system == System::kFloatBits) {
    *lo = cls * (int64_t{1} << 23), *hi = *lo + (int64_t{1} << 23) - 1;
    return;
  }
  if (ns.system == System::kNormalized) {
    *lo = -kNormalizedDivisors[ns.digits], *hi = kNormalizedDivisors[ns.digits];
    return;
  }
  const int64_t sign = cls >> 63;  // masks, not branches: see IndexToFloat
  const int64_t k = cls ^ sign;    // class of the magnitude
  int64_t m_lo = 0, m_hi = 0;      // its magnitudes
  if (ns.system == System::kGeneral) {
    if (k > 0) m_lo = (k - 1) * ClassSize(ns.digits) + 1, m_hi = k * ClassSize(ns.digits);
  } else {
    m_hi = (int64_t{1} << 52) - 1;
  }
  const int64_t swap = (m_lo ^ m_hi) & sign;  // a negative class mirrors its magnitudes
  *lo = (m_lo ^ swap) ^ sign;                 // ~m_hi = -m_hi - 1 when negative
  *hi = (m_hi ^ swap) ^ sign;
}

// Index of the representable value nearest a prediction (any double; non-finite -> fallback).
inline int64_t PredictionIndex(NumberSystem ns, double prediction, int64_t fallback) {
  using namespace detail;  // NOLINT
  if (ns.system == System::kFloatBits) {
    const float f = static_cast<float>(prediction);
    if (!std::isfinite(prediction) || !std::isfinite(f)) return fallback;
    return FloatBitsIndex(f);
  }
  if (ns.system == System::kNormalized) {  // the nearest of the range's values
    if (!(std::fabs(prediction) < 1e6)) return fallback;
    const int64_t n = kNormalizedDivisors[ns.digits];
    return std::clamp(static_cast<int64_t>(std::floor(prediction * double(n) + 0.5)), -n, n);
  }
  if (!(std::fabs(prediction) < 1e30)) return fallback;
  const bool negative = prediction < 0;
  const double a = std::fabs(prediction);
  int64_t magnitude = 0;
  if (ns.system == System::kFixed) {
    // Round half up; the value is non-negative and bounded, so truncation is floor.
    const double m = a * kPow10[ns.digits] + 0.5;
    if (m >= 4.5e15) return fallback;
    magnitude = static_cast<int64_t>(m);
  } else {
    const int p = ns.digits;
    // Decimal exponent of the first digit, from the binary exponent, then corrected by
    // comparison with fixed powers of ten.
    if (a < 1e-60) return negative ? -1 : 0;
    const PowTable& pow = kPowTable;
    int e10 = (BinaryExponent(a) * 78913) >> 18;  // floor(log10(2) * floor(log2(a)))
    // The binary estimate is one low a third of the time: correct it without a branch.
    e10 += a >= pow(e10 + 1);
    e10 -= a < pow(e10);
    int q = e10 - (p - 1);
    int64_t m = static_cast<int64_t>(a * pow(-q) + 0.5);  // < 10^(P+1): truncation is floor
    if (m >= kPow10i[p]) m = kPow10i[p - 1], ++q;
    if (m < kPow10i[p - 1]) m = kPow10i[p - 1];
    if (q < kMinExp10) return negative ? -1 : 0;
    if (q > kMaxExp10) return fallback;
    magnitude = (q - kMinExp10) * ClassSize(p) + (m - kPow10i[p - 1]) + 1;
  }
  return SignedIndex(negative, magnitude);
}

}  // namespace mocapdb::runtime::codec
