#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "bvh_text.h"
#include "mocapdb/importers/bvh.h"
#include "mocapdb/importers/file_io.h"

namespace mocapdb::importers {

using runtime::ChannelType;
using runtime::Skeleton;

namespace {

constexpr int kMaxGeneralDigits = 9;  // float32 round-trips at 9 significant digits
// A float's own binary value printed with %.Pg (exact_float): as many digits as a double shows.
constexpr int kMaxExactGeneralDigits = 20;
constexpr int kMaxFixedDecimals = 20;
constexpr int kMaxScientificDecimals = 20;  // numpy's savetxt writes %.18e
constexpr int kMaxExactDoubleDigits = 15;   // every decimal of 15 digits has a double of its own

int MaxDigits(BvhNumberFormat::Kind kind) {
  switch (kind) {
    case BvhNumberFormat::Kind::kFixed:
      return kMaxFixedDecimals;
    case BvhNumberFormat::Kind::kScientific:
      return kMaxScientificDecimals;
    default:
      return kMaxGeneralDigits;
  }
}

bool IsLayoutBlank(char c) { return c == ' ' || c == '\t'; }

// Significant digits a token shows: "-0.0148568" -> 6, "5.1072e-06" -> 5, "0" -> 1.
int SignificantDigits(std::string_view token) {
  int digits = 0;
  bool leading = true;
  for (char c : token) {
    if (c == 'e' || c == 'E') break;
    if (c < '0' || c > '9') continue;
    if (leading && c == '0') continue;
    leading = false;
    ++digits;
  }
  return std::max(digits, 1);
}

// Decimals of a plain fixed-point token, or -1 if it has an exponent or no decimal point.
int FixedDecimals(std::string_view token) {
  if (token.find_first_of("eE") != std::string_view::npos) return -1;
  const size_t dot = token.find('.');
  if (dot == std::string_view::npos) return -1;
  return static_cast<int>(token.size() - dot - 1);
}

// Decimals after the point of a token with an exponent ("9.241e+01" -> 3), or -1 without one.
int ScientificDecimals(std::string_view token) {
  const size_t e = token.find_first_of("eE");
  if (e == std::string_view::npos) return -1;
  const size_t dot = token.substr(0, e).find('.');
  return dot == std::string_view::npos ? 0 : static_cast<int>(e - dot - 1);
}

std::vector<std::string_view> SplitBlanks(std::string_view body) {
  std::vector<std::string_view> tokens;
  size_t i = 0;
  while (i < body.size()) {
    while (i < body.size() && IsLayoutBlank(body[i])) ++i;
    const size_t start = i;
    while (i < body.size() && !IsLayoutBlank(body[i])) ++i;
    if (i > start) tokens.push_back(body.substr(start, i - start));
  }
  return tokens;
}

// Candidate number formats suggested by sample tokens: fixed with each decimal count seen,
// general from the most significant digits seen up to float32's 9, then scientific with each
// count of decimals seen after a point before an exponent (last: where %g's exponents tie with
// them, %g stays the choice), repr, and general with more than 9 digits, up to the most seen and
// at most `max_general` (for formats of a float's own value, which can show up to 20).
std::vector<BvhNumberFormat> CandidateFormats(const std::vector<std::string_view>& tokens,
                                              int max_general = kMaxGeneralDigits) {
  std::vector<BvhNumberFormat> candidates;
  bool seen_decimals[kMaxFixedDecimals + 1] = {};
  bool seen_scientific[kMaxScientificDecimals + 1] = {};
  int max_digits = 1;
  // printf's '+' and 'E' flags, where most tokens that could show them do.
  size_t plus = 0, unsigned_tokens = 0, upper = 0, lower = 0;
  for (std::string_view t : tokens) {
    if (!t.empty() && t[0] != '-') ++(t[0] == '+' ? plus : unsigned_tokens);
    upper += t.find('E') != std::string_view::npos;
    lower += t.find('e') != std::string_view::npos;
    const int decimals = FixedDecimals(t);
    if (decimals >= 0 && decimals <= kMaxFixedDecimals) seen_decimals[decimals] = true;
    const int after_point = ScientificDecimals(t);
    if (after_point >= 0 && after_point <= kMaxScientificDecimals) {
      seen_scientific[after_point] = true;
    }
    max_digits = std::max(max_digits, SignificantDigits(t));
  }
  for (int d = 0; d <= kMaxFixedDecimals; ++d) {
    if (seen_decimals[d])
      candidates.push_back({BvhNumberFormat::Kind::kFixed, static_cast<uint8_t>(d)});
  }
  for (int p = std::min(max_digits, kMaxGeneralDigits); p <= kMaxGeneralDigits; ++p) {
    candidates.push_back({BvhNumberFormat::Kind::kGeneral, static_cast<uint8_t>(p)});
  }
  for (int d = 0; d <= kMaxScientificDecimals; ++d) {
    if (seen_scientific[d])
      candidates.push_back({BvhNumberFormat::Kind::kScientific, static_cast<uint8_t>(d)});
  }
  candidates.push_back({BvhNumberFormat::Kind::kRepr, 0});
  for (int p = kMaxGeneralDigits + 1; p <= std::min(max_digits, max_general); ++p) {
    candidates.push_back({BvhNumberFormat::Kind::kGeneral, static_cast<uint8_t>(p)});
  }
  for (BvhNumberFormat& c : candidates) {
    c.plus = plus > unsigned_tokens;
    c.upper = upper > lower;
  }
  return candidates;
}

// printf's field width (%10.4f, or %9.3f and a blank): the blanks before a value vary with
// its length, by what pads it to the width. Found on the sampled lines (`channels` tokens each,
// pointing into the text; `line_starts` where each line begins): a separator of s blanks, the
// start of the narrowest gap between two values, and a width of the narrowest field (gap and
// value) less s, for the least s that explains every sampled gap and one prefix for every line.
// (The least: where no value seen fills its field, a wider field and a shorter separator explain
// the same text, and also the longer values that later lines may have.) 0 where the gaps are
// even (no width) or nothing explains them; the scan of every line checks the result.
int32_t FieldWidth(const std::vector<std::string_view>& sample,
                   const std::vector<const char*>& line_starts, size_t channels,
                   std::string* separator, std::string* prefix) {
  const auto gap_before = [&](size_t i) {
    return static_cast<size_t>(sample[i].data() - sample[i - 1].data()) - sample[i - 1].size();
  };
  size_t min_gap = SIZE_MAX, min_field = SIZE_MAX;
  const char* narrowest = nullptr;
  bool even = true;
  for (size_t i = 1; i < sample.size(); ++i) {
    if (i % channels == 0) continue;  // a line's first value
    const size_t gap = gap_before(i);
    even = even && gap == gap_before(1);
    if (gap < min_gap) min_gap = gap, narrowest = sample[i].data() - gap;
    min_field = std::min(min_field, gap + sample[i].size());
  }
  if (even) return 0;
  const auto pad_of = [](size_t width, std::string_view token) {
    return token.size() < width ? width - token.size() : 0;
  };
  const auto spaces = [](const char* p, size_t n) {
    return std::all_of(p, p + n, [](char c) { return c == ' '; });
  };
  for (size_t s = 0; s <= min_gap && s < min_field; ++s) {
    const size_t width = min_field - s;
    if (width > static_cast<size_t>(BvhFormat::kMaxFieldWidth)) continue;
    bool fits = true;
    size_t prefix_size = SIZE_MAX;
    for (size_t line = 0; fits && line < line_starts.size(); ++line) {
      const std::string_view first = sample[line * channels];
      const size_t lead = static_cast<size_t>(first.data() - line_starts[line]);
      const size_t pad = pad_of(width, first);
      fits = lead >= pad && (prefix_size == SIZE_MAX || lead - pad == prefix_size) &&
             std::equal(line_starts[line], line_starts[line] + (lead - pad), line_starts[0]) &&
             spaces(first.data() - pad, pad);
      prefix_size = lead - pad;
      for (size_t c = 1; fits && c < channels; ++c) {
        const size_t i = line * channels + c;
        const char* gap = sample[i].data() - gap_before(i);
        fits = gap_before(i) == s + pad_of(width, sample[i]) &&
               std::equal(gap, gap + s, narrowest) && spaces(gap + s, gap_before(i) - s);
      }
    }
    if (fits) {
      separator->assign(narrowest, s);
      prefix->assign(line_starts[0], prefix_size);
      return static_cast<int32_t>(width);
    }
  }
  return 0;
}

void MarkVerbatim(std::string_view motion, BvhFormat* format) {
  format->motion_verbatim = true;
  format->motion_text = std::string(motion);
  format->field_width = 0;
  format->exceptions.clear();
  format->trailer.clear();
}

Status CheckFits(const Clip& clip, const BvhFormat& format) {
  if (Status s = clip.Validate(); !s.ok()) return s;
  if (format.header_frames != clip.frame_count || format.header_channels != clip.channel_count()) {
    return Status::Error(
        "clip '" + clip.name + "' has " + std::to_string(clip.frame_count) + " frames x " +
        std::to_string(clip.channel_count()) + " channels, its BVH header was written for " +
        std::to_string(format.header_frames) + " x " + std::to_string(format.header_channels));
  }
  if (!format.channel_numbers.empty() &&
      format.channel_numbers.size() != size_t(clip.channel_count())) {
    return Status::Error("BVH format has number formats for " +
                         std::to_string(format.channel_numbers.size()) + " channels, clip '" +
                         clip.name + "' has " + std::to_string(clip.channel_count()));
  }
  return Status::Ok();
}

void AppendNumber(std::string* out, double v) {
  char buffer[kNumberBuffer];
  const auto r = std::to_chars(buffer, buffer + sizeof(buffer), v);  // shortest exact form
  out->append(buffer, r.ptr);
}

void AppendIndent(std::string* out, int depth) { out->append(static_cast<size_t>(depth), '\t'); }

}  // namespace

void AppendFrameLine(std::span<const float> frame, uint64_t first_index, const BvhFormat& format,
                     size_t* next_exception, std::string* out) {
  char buffer[kNumberBuffer];
  out->append(format.line_prefix);
  const auto& exceptions = format.exceptions;
  const size_t width = static_cast<size_t>(std::max(format.field_width, 0));
  for (size_t c = 0; c < frame.size(); ++c) {
    if (c > 0) out->append(format.separator);
    size_t& e = *next_exception;
    while (e < exceptions.size() && exceptions[e].index < first_index + c) ++e;
    if (e < exceptions.size() && exceptions[e].index == first_index + c) {
      float parsed = 0;
      const std::string& text = exceptions[e].text;
      // The exception stands for the value it was read as; an edited value is printed afresh.
      if (ParseBvhFloat(text, &parsed).ok() &&
          std::memcmp(&parsed, &frame[c], sizeof(float)) == 0) {
        if (text.size() < width) out->append(width - text.size(), ' ');
        out->append(text);
        continue;
      }
    }
    const size_t n = FormatBvhNumber(frame[c], format.NumberOf(first_index + c), buffer);
    if (n < width) out->append(width - n, ' ');
    out->append(buffer, n);
  }
  out->append(format.line_suffix);
}

namespace {

// A token the format does not print that a database still keeps out of the record's text: the
// format's layout of its decimal (the clip carries it, codec.md idea 6) or its printing of a
// double near its float (a code in the record).
bool CarriedOrCoded(std::string_view token, float value, BvhNumberFormat number) {
  runtime::ValueDecimal decimal;
  return TokenDecimal(token, number, &decimal) || HasBvhDigitCode(token, value, number);
}

// Channels printed otherwise than the rest (positions "%.4f" beside rotations "%.6f") take the
// candidate that leaves the fewest of their sampled tokens as text (neither printed by the
// format nor CarriedOrCoded), where that is fewer than the file's format leaves.
void ChooseChannelFormats(const std::vector<std::string_view>& sample, const Clip& clip,
                          size_t channels, BvhFormat* format) {
  char buffer[kNumberBuffer];
  std::vector<BvhNumberFormat> numbers(channels, format->number);
  bool differ = false;
  std::vector<std::string_view> tokens;
  for (size_t c = 0; c < channels; ++c) {
    const auto text_of = [&](BvhNumberFormat number, size_t stop) {
      size_t text = 0;
      for (size_t i = c; i < sample.size() && text <= stop; i += channels) {
        text += !TokenMatches(sample[i], clip.values[i], number, buffer) &&
                !CarriedOrCoded(sample[i], clip.values[i], number);
      }
      return text;
    };
    size_t best = text_of(format->number, SIZE_MAX);
    if (best == 0) continue;
    tokens.clear();
    for (size_t i = c; i < sample.size(); i += channels) tokens.push_back(sample[i]);
    for (const bool exact : {false, true}) {
      for (BvhNumberFormat candidate :
           CandidateFormats(tokens, exact ? kMaxExactGeneralDigits : kMaxGeneralDigits)) {
        candidate.exact_float = exact;
        if (const size_t text = text_of(candidate, best - 1); text < best) {
          best = text, numbers[c] = candidate;
        }
      }
    }
    differ = differ || !(numbers[c] == format->number);
  }
  if (differ) format->channel_numbers = std::move(numbers);
}

}  // namespace

void DetectMotionLayout(std::string_view motion, const Clip& clip, BvhFormat* format) {
  format->motion_verbatim = false;
  format->channel_numbers.clear();
  format->motion_text.clear();
  format->exceptions.clear();
  format->trailer.clear();
  format->field_width = 0;
  if (clip.frame_count == 0) {
    format->trailer = std::string(motion);
    return;
  }
  // The first frame line gives the layout and the candidate number formats.
  std::string_view line = motion.substr(0, motion.find('\n'));
  format->line_end = "\n";
  if (!line.empty() && line.back() == '\r') {
    format->line_end = "\r\n";
    line.remove_suffix(1);
  }
  size_t body_begin = 0, body_end = line.size();
  while (body_begin < body_end && IsLayoutBlank(line[body_begin])) ++body_begin;
  while (body_end > body_begin && IsLayoutBlank(line[body_end - 1])) --body_end;
  const std::string_view body = line.substr(body_begin, body_end - body_begin);
  const std::vector<std::string_view> tokens = SplitBlanks(body);
  const size_t channels = static_cast<size_t>(clip.channel_count());
  if (tokens.size() != channels) return MarkVerbatim(motion, format);
  format->line_prefix = std::string(line.substr(0, body_begin));
  format->line_suffix = std::string(line.substr(body_end));
  format->separator = " ";
  if (tokens.size() > 1) {
    const size_t gap = static_cast<size_t>(tokens[0].data() + tokens[0].size() - body.data());
    const size_t next = static_cast<size_t>(tokens[1].data() - body.data());
    format->separator = std::string(body.substr(gap, next - gap));
  }
  // Score the candidate formats on the first lines (a short first line can hide digits).
  constexpr int kSampleLines = 64;
  std::vector<std::string_view> sample = tokens;
  std::vector<const char*> line_starts = {motion.data()};
  size_t line_start = line.size() + format->line_end.size();
  for (int f = 1; f < std::min(clip.frame_count, kSampleLines) && line_start < motion.size(); ++f) {
    const size_t line_stop = std::min(motion.find('\n', line_start), motion.size());
    std::string_view next = motion.substr(line_start, line_stop - line_start);
    if (!next.empty() && next.back() == '\r') next.remove_suffix(1);
    const std::vector<std::string_view> more = SplitBlanks(next);
    if (more.size() != channels) break;  // an irregular line: the scan below decides
    sample.insert(sample.end(), more.begin(), more.end());
    line_starts.push_back(motion.data() + line_start);
    line_start = line_stop + 1;
  }
  format->field_width =
      FieldWidth(sample, line_starts, channels, &format->separator, &format->line_prefix);
  // The format is the first candidate with the fewest misses on the sample. Counted in order,
  // each candidate ran until it passed the best count so far, and most of a file's matching went
  // to candidates that miss half the tokens; the one with the fewest misses on the first line is
  // counted first instead, so that the others stop after a few misses (the same choice).
  char buffer[kNumberBuffer];
  const std::vector<BvhNumberFormat> candidates = CandidateFormats(sample);
  // Misses of a format on the first `count` sample tokens, counted until they pass `stop`.
  const auto misses_of = [&](BvhNumberFormat number, size_t count, size_t stop) {
    size_t misses = 0;
    for (size_t i = 0; i < count && misses <= stop; ++i) {
      misses += !TokenMatches(sample[i], clip.values[i], number, buffer);
    }
    return misses;
  };
  size_t best = 0, best_misses = SIZE_MAX;
  for (size_t c = 0; c < candidates.size() && best_misses > 0; ++c) {
    const size_t misses = misses_of(candidates[c], tokens.size(), best_misses - 1);
    if (misses < best_misses) best = c, best_misses = misses;
  }
  best_misses = misses_of(candidates[best], sample.size(), SIZE_MAX);
  for (size_t c = 0; c < candidates.size(); ++c) {
    // An earlier candidate wins a tie, a later one must do better.
    if (c == best || (c > best && best_misses == 0)) continue;
    const size_t stop = c < best ? best_misses : best_misses - 1;
    const size_t misses = misses_of(candidates[c], sample.size(), stop);
    if (misses <= stop) best = c, best_misses = misses;
  }
  format->number = candidates[best];
  // Text written from float32 variables: the same candidates printing the float's own value,
  // tried only when the shortest decimals miss (they cost a conversion per token), and taken
  // only when they cost less. A database's codec carries a token that is the format's layout of
  // a decimal other than its float's shortest (text printed from doubles: codec.md idea 6) at
  // next to no cost; any other miss costs a record entry. So the format with the fewest misses
  // of the other kind wins, then the one with the fewest misses: every miss of the shortest
  // decimals' format is carried where it is a layout, an exact format's only where the
  // shortest's would miss too (text mixing floats printed as floats with doubles, as Blender's
  // exporter writes positions and rotations, takes the shortest decimals).
  if (best_misses > 0) {
    const BvhNumberFormat shortest = format->number;
    const size_t uncarried_cost = sample.size() + 1;
    runtime::ValueDecimal decimal;
    // A token of more digits than a double keeps exactly (15) is carried only as a code of the
    // double it prints (a database's record: "%.17g" of doubles), which only the formats that
    // print that double give back (not repr, which prints the double's shortest digits).
    const auto cost_of = [&](BvhNumberFormat number, size_t count, size_t stop) {
      size_t cost = 0;
      for (size_t i = 0; i < count && cost <= stop; ++i) {
        const float value = clip.values[i];
        if (TokenMatches(sample[i], value, number, buffer)) continue;
        bool carried = TokenDecimal(sample[i], number, &decimal) &&
                       (!number.exact_float || !TokenMatches(sample[i], value, shortest, buffer));
        if (carried && SignificantDigits(sample[i]) > kMaxExactDoubleDigits) {
          carried = HasBvhDigitCode(sample[i], value, number);
        }
        cost += carried ? 1 : uncarried_cost;
      }
      return cost;
    };
    const size_t shortest_cost = cost_of(shortest, sample.size(), SIZE_MAX);
    // A float printed with more than 9 significant digits (%.17g of a float32 variable) shows
    // digits of its binary value: %.Pg up to the most the tokens show (for the shortest decimal
    // only up to 9, which it never exceeds).
    const std::vector<BvhNumberFormat> exact_candidates =
        CandidateFormats(sample, kMaxExactGeneralDigits);
    const auto exact_of = [&](size_t c) {
      BvhNumberFormat exact = exact_candidates[c];
      exact.exact_float = true;
      return exact;
    };
    // The earliest of the cheapest that costs less than the shortest decimals. The one cheapest
    // on the first line is counted first, so that the others stop after a few misses (counted in
    // order, each ran to the end until a good one came, a conversion per token).
    size_t lead = 0, lead_cost = SIZE_MAX;
    for (size_t c = 0; c < exact_candidates.size() && lead_cost > 0; ++c) {
      const size_t cost = cost_of(exact_of(c), tokens.size(), lead_cost - 1);
      if (cost < lead_cost) lead = c, lead_cost = cost;
    }
    size_t chosen = SIZE_MAX, chosen_cost = shortest_cost;
    if (const size_t cost = cost_of(exact_of(lead), sample.size(), shortest_cost - 1);
        cost < shortest_cost) {
      chosen = lead, chosen_cost = cost;
    }
    for (size_t c = 0; c < exact_candidates.size(); ++c) {
      if (c == lead) continue;
      if (chosen != SIZE_MAX && chosen_cost == 0 && c > chosen) break;
      // An earlier candidate wins a tie, a later one must do better.
      const size_t stop = chosen != SIZE_MAX && c < chosen ? chosen_cost : chosen_cost - 1;
      const size_t cost = cost_of(exact_of(c), sample.size(), stop);
      if (cost <= stop) chosen = c, chosen_cost = cost;
    }
    if (chosen != SIZE_MAX) format->number = exact_of(chosen);
    ChooseChannelFormats(sample, clip, channels, format);
  }

  // Every line must follow the layout; tokens the format misses become exceptions. Past a
  // quarter of the tokens the text is kept verbatim, unless they are tokens of the format with
  // more digits than float32 keeps (the format's layout of their own decimal, or its printing of
  // a double near their float), which a database stores in the compressed clip or as codes in
  // its record: text written from doubles ("%.6f" of 123.456789, "%.18e") is mostly such tokens.
  const size_t max_exceptions = clip.values.size() / 4;
  size_t other_exceptions = 0;
  auto starts_with = [&](size_t pos, std::string_view s) {
    return motion.compare(pos, s.size(), s) == 0;
  };
  size_t pos = 0;
  format->last_line_terminated = true;
  const size_t width = static_cast<size_t>(format->field_width);
  for (int f = 0; f < clip.frame_count; ++f) {
    if (!starts_with(pos, format->line_prefix)) return MarkVerbatim(motion, format);
    pos += format->line_prefix.size();
    const std::span<const float> frame = clip.frame(f);
    for (size_t c = 0; c < channels; ++c) {
      if (c > 0) {
        if (!starts_with(pos, format->separator)) return MarkVerbatim(motion, format);
        pos += format->separator.size();
      }
      const size_t field = pos;
      while (width > 0 && pos < motion.size() && motion[pos] == ' ') ++pos;
      size_t end = pos;
      // A token ends at any blank the reader splits on; \v or \f there break the layout.
      while (end < motion.size() && !IsLayoutBlank(motion[end]) && motion[end] != '\r' &&
             motion[end] != '\n' && motion[end] != '\v' && motion[end] != '\f') {
        ++end;
      }
      const std::string_view token = motion.substr(pos, end - pos);
      if (token.empty()) return MarkVerbatim(motion, format);
      if (pos - field != (token.size() < width ? width - token.size() : 0)) {
        return MarkVerbatim(motion, format);  // padded otherwise than to the field width
      }
      const BvhNumberFormat& number = format->NumberOf(c);
      if (!TokenMatches(token, frame[c], number, buffer)) {
        if (!CarriedOrCoded(token, frame[c], number) && ++other_exceptions > max_exceptions) {
          return MarkVerbatim(motion, format);
        }
        format->exceptions.push_back({static_cast<uint64_t>(f) * channels + c, std::string(token)});
      }
      pos = end;
    }
    if (!starts_with(pos, format->line_suffix)) return MarkVerbatim(motion, format);
    pos += format->line_suffix.size();
    if (starts_with(pos, format->line_end)) {
      pos += format->line_end.size();
    } else if (f + 1 == clip.frame_count && pos == motion.size()) {
      format->last_line_terminated = false;
    } else {
      return MarkVerbatim(motion, format);
    }
  }
  format->trailer = std::string(motion.substr(pos));
}

Status WriteBvh(const Clip& clip, const BvhFormat& format, std::string* out) {
  if (Status s = CheckFits(clip, format); !s.ok()) return s;
  if (format.exceptions_in_clip) {
    return Status::Error("clip '" + clip.name +
                         "': its BVH format still lacks the exceptions its compressed clip "
                         "carries (RestoreCarriedExceptions)");
  }
  out->clear();
  if (format.motion_verbatim) {
    // Verbatim text only stands for the values it was parsed to: refuse to write stale text.
    const std::string source = format.header + format.motion_text;
    Clip parsed;
    if (Status s = ReadBvh(source, clip.source_path, &parsed); !s.ok()) return s;
    if (!runtime::SameBits(parsed.values, clip.values)) {
      return Status::Error("clip '" + clip.name +
                           "': values differ from the verbatim source text; write it with a "
                           "format from MakeBvhFormat");
    }
    *out = source;
    return Status::Ok();
  }
  out->reserve(format.header.size() + clip.values.size() * 10 + format.trailer.size());
  out->append(format.header);
  size_t next_exception = 0;
  for (int f = 0; f < clip.frame_count; ++f) {
    AppendFrameLine(clip.frame(f), static_cast<uint64_t>(f) * clip.channel_count(), format,
                    &next_exception, out);
    if (f + 1 < clip.frame_count || format.last_line_terminated) out->append(format.line_end);
  }
  out->append(format.trailer);
  return Status::Ok();
}

Status WriteBvhFile(const Clip& clip, const BvhFormat& format, const std::string& path) {
  std::string text;
  if (Status s = WriteBvh(clip, format, &text); !s.ok()) return s.Prefixed(path);
  return WriteFileAtomic(path, text);
}

Status MakeBvhFormat(const Clip& clip, BvhNumberFormat number, BvhFormat* format) {
  if (Status s = clip.Validate(); !s.ok()) return s;
  const Skeleton& sk = clip.skeleton;
  if (sk.joint_count() == 0) return Status::Error("clip '" + clip.name + "': no joints");
  for (int j = 0; j < sk.joint_count(); ++j) {
    for (ChannelType t : sk.joint_channels(j)) {
      if (!runtime::IsTranslation(t) && !runtime::IsEulerRotation(t)) {
        return Status::Error("clip '" + clip.name + "': joint '" + sk.joint_names[j] + "' has a " +
                             runtime::ChannelTypeName(t) + " channel, which BVH cannot express");
      }
    }
    if (!sk.rest_rotations[j].coeffs().isApprox(Eigen::Quaternionf::Identity().coeffs(), 0) ||
        sk.rest_scales[j] != Eigen::Vector3f::Ones()) {
      return Status::Error("clip '" + clip.name + "': joint '" + sk.joint_names[j] +
                           "' has a rest rotation or scale, which BVH cannot express");
    }
    const bool end_site = sk.joint_flags[j] & runtime::kJointEndSite;
    const bool under_end_site =
        sk.parents[j] >= 0 && (sk.joint_flags[sk.parents[j]] & runtime::kJointEndSite);
    if (under_end_site || (end_site && (sk.parents[j] < 0 || !sk.joint_channels(j).empty()))) {
      return Status::Error("clip '" + clip.name + "': end site '" + sk.joint_names[j] +
                           "' must be a leaf with a parent and no channels");
    }
  }
  if (number.digits > MaxDigits(number.kind)) {
    return Status::Error("number format asks for too many digits");
  }

  std::string h = "HIERARCHY\n";
  std::vector<int> open;
  auto close_until = [&](int parent) {
    while (!open.empty() && open.back() != parent) {
      open.pop_back();
      AppendIndent(&h, static_cast<int>(open.size()));
      h += "}\n";
    }
  };
  for (int j = 0; j < sk.joint_count(); ++j) {
    const int parent = sk.parents[j];
    close_until(parent);
    const int depth = static_cast<int>(open.size());
    AppendIndent(&h, depth);
    if (sk.joint_flags[j] & runtime::kJointEndSite) {
      h += "End Site\n";
    } else {
      h += parent < 0 ? "ROOT " : "JOINT ";
      h += sk.joint_names[j] + "\n";
    }
    AppendIndent(&h, depth);
    h += "{\n";
    AppendIndent(&h, depth + 1);
    h += "OFFSET";
    for (int k = 0; k < 3; ++k) {
      h += ' ';
      AppendNumber(&h, sk.rest_translations[j][k]);
    }
    h += '\n';
    if (!(sk.joint_flags[j] & runtime::kJointEndSite)) {
      AppendIndent(&h, depth + 1);
      h += "CHANNELS " + std::to_string(sk.joint_channels(j).size());
      for (ChannelType t : sk.joint_channels(j))
        h += std::string(" ") + runtime::ChannelTypeName(t);
      h += '\n';
    }
    open.push_back(j);
  }
  close_until(-1);
  h += "MOTION\nFrames: " + std::to_string(clip.frame_count) + "\nFrame Time: ";
  AppendNumber(&h, clip.frame_time);
  h += '\n';

  *format = BvhFormat();
  format->header = std::move(h);
  format->header_frames = clip.frame_count;
  format->header_channels = clip.channel_count();
  format->number = number;
  return Status::Ok();
}

}  // namespace mocapdb::importers
