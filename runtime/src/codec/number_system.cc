#include "number_system.h"

#include "blob_format.h"  // ZigZag, BitLength

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

namespace mocapdb::runtime::codec {
using namespace detail;  // NOLINT

Decimal ShortestDecimal(float value) {
  Decimal d;
  if (!std::isfinite(value)) return d;
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), value, std::chars_format::scientific);
  const char* p = buf;
  d.negative = *p == '-';
  if (d.negative) ++p;
  int frac = 0;
  bool after_point = false;
  for (; p < r.ptr && *p != 'e'; ++p) {
    if (*p == '.') {
      after_point = true;
      continue;
    }
    d.digits = d.digits * 10 + (*p - '0');
    ++d.count;
    frac += after_point;
  }
  int e10 = 0;
  if (p < r.ptr) std::from_chars(p + 1 + (p[1] == '+'), r.ptr, e10);
  d.exp = static_cast<int16_t>(e10 - frac);
  d.finite = true;
  return d;
}

Decimal NormalDecimal(int64_t digits, int exp, bool negative) {
  Decimal d;
  if (digits < 0 || digits >= 1'000'000'000'000'000'000 || exp < -80 || exp > 80) return d;
  if (digits == 0) exp = 0;
  while (digits != 0 && digits % 10 == 0) digits /= 10, ++exp;
  d.digits = digits;
  d.exp = static_cast<int16_t>(exp);
  d.negative = negative;
  d.count = 1;
  for (int64_t m = digits; m >= 10; m /= 10) ++d.count;
  d.finite = true;
  return d;
}

Decimal IndexDecimal(NumberSystem ns, int64_t index) {
  const bool negative = index < 0;
  const int64_t magnitude = negative ? -(index + 1) : index;
  if (ns.system == System::kFixed) return NormalDecimal(magnitude, -ns.digits, negative);
  if (ns.system != System::kGeneral) return Decimal{};
  if (magnitude == 0) return NormalDecimal(0, 0, negative);
  int64_t k = 0, offset = 0;
  SplitClass(ns.digits, magnitude - 1, &k, &offset);
  return NormalDecimal(offset + kPow10i[ns.digits - 1], static_cast<int>(k) + kMinExp10, negative);
}

bool ExactIndex(NumberSystem ns, float value, const Decimal& decimal, int64_t* index) {
  if (ns.system == System::kFloatBits) {
    *index = FloatBitsIndex(value);
    return true;
  }
  if (ns.system == System::kNormalized) {
    if (!(std::fabs(value) <= 1.0f)) return false;  // and NaN: outside every normalized range
    const int64_t n = kNormalizedDivisors[ns.digits];
    *index = static_cast<int64_t>(std::floor(double(value) * double(n) + 0.5));
    float back = 0;
    return IndexToFloat(ns, *index, &back) && std::memcmp(&back, &value, 4) == 0;
  }
  if (!decimal.finite) return false;
  const bool negative = decimal.negative;
  const int64_t digits = decimal.digits;
  const int count = decimal.count, exp = decimal.exp;
  int64_t magnitude = 0;
  if (ns.system == System::kGeneral) {
    if (digits == 0) {
      magnitude = 0;
    } else {
      if (count > ns.digits) return false;
      const int64_t m = digits * kPow10i[ns.digits - count];  // normalize to P digits
      const int q = exp - (ns.digits - count);
      if (q < kMinExp10 || q > kMaxExp10) return false;
      magnitude = (q - kMinExp10) * ClassSize(ns.digits) + (m - kPow10i[ns.digits - 1]) + 1;
    }
  } else if (ns.system == System::kFixed) {
    if (-exp > ns.digits) return false;
    const int shift = ns.digits + exp;  // >= 0
    if (shift > 15 || digits > (int64_t{1} << 52) / kPow10i[std::min(shift, 12)]) return false;
    magnitude = digits;
    for (int i = 0; i < shift; ++i) magnitude *= 10;
    if (magnitude >= (int64_t{1} << 52)) return false;
  } else {
    return false;
  }
  *index = SignedIndex(negative, magnitude);
  float back = 0;
  if (!IndexToFloat(ns, *index, &back)) return false;
  return std::memcmp(&back, &value, 4) == 0;
}

bool DecimalReadsAs(int64_t digits, int exp, bool negative, float* value) {
  if (!NormalDecimal(digits, exp, negative).finite) return false;
  char text[48];
  const int n = std::snprintf(text, sizeof(text), "%s%llde%d", negative ? "-" : "",
                              static_cast<long long>(digits), exp);
  return n > 0 && std::from_chars(text, text + n, *value).ec == std::errc();
}

bool ChooseNumberSystem(std::span<const float> values, size_t stride, uint32_t frames,
                        const std::vector<Decimal>& decimals, bool use_decimals, bool decimal_only,
                        NumberSystem* ns, std::vector<int64_t>* index) {
  const auto v = [&](uint32_t f) { return values[size_t{f} * stride]; };
  int max_count = 0, max_decimals = 0;
  for (uint32_t f = 0; f < frames; ++f) {
    max_count = std::max<int>(max_count, decimals[f].count);
    max_decimals = std::max<int>(max_decimals, -decimals[f].exp);
  }
  std::vector<NumberSystem> candidates;
  if (!decimal_only) {
    candidates.push_back({System::kFloatBits, 0});
    for (int code = 1; code <= kNormalizedCodes; ++code) {
      candidates.push_back({System::kNormalized, static_cast<uint8_t>(code)});
    }
  }
  if (use_decimals) {
    if (max_count <= kMaxGeneralDigits) {
      candidates.push_back({System::kGeneral, static_cast<uint8_t>(std::max(max_count, 1))});
    }
    if (max_decimals >= 0 && max_decimals <= kMaxFixedDecimals) {
      candidates.push_back({System::kFixed, static_cast<uint8_t>(max_decimals)});
    }
  }
  std::vector<int64_t> ix(frames);
  double best_cost = 0;
  index->clear();
  for (const NumberSystem& candidate : candidates) {
    bool exact = true;
    for (uint32_t f = 0; f < frames && exact; ++f)
      exact = ExactIndex(candidate, v(f), decimals[f], &ix[f]);
    if (!exact) continue;
    double cost = 0;
    for (uint32_t f = 2; f < frames; ++f)
      cost += BitLength(ZigZag(ix[f] - 2 * ix[f - 1] + ix[f - 2]));
    if (index->empty() || cost < best_cost) best_cost = cost, *index = ix, *ns = candidate;
  }
  return !index->empty();
}

double StepNear(NumberSystem ns, float value) {
  if (ns.system == System::kFixed) return 1.0 / kPow10[ns.digits];
  if (ns.system == System::kNormalized) return 1.0 / double(kNormalizedDivisors[ns.digits]);
  const double a = std::fabs(static_cast<double>(value));
  if (ns.system == System::kGeneral) {
    if (a == 0) return Pow10(kMinExp10);
    int e2 = 0;
    std::frexp(a, &e2);
    const int e10 = ((e2 - 1) * 78913) >> 18;
    return Pow10(e10 - (ns.digits - 1));
  }
  if (a == 0 || !std::isfinite(a)) return std::numeric_limits<float>::denorm_min();
  int e2 = 0;
  std::frexp(a, &e2);
  return std::ldexp(1.0, std::max(e2 - 24, -149));
}

}  // namespace mocapdb::runtime::codec
