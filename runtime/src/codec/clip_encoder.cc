// Clip encoder: chooses each channel's number system, each cluster's predictor, trains the
// initial probabilities, then codes restart blocks. Offline speed matters less than the
// decoder's, but it stays a few linear passes over the values.

#include <algorithm>
#include <cmath>
#include <cstring>

#include "blob_format.h"
#include "mocapdb/runtime/clip_codec.h"

namespace mocapdb::runtime {

using namespace codec;  // NOLINT: internal namespace of this module

namespace {

// Estimated bits a parent or sibling predictor must save over a cluster to be chosen over the
// time predictors. The estimate (residual bit lengths) is rough, and small gains did not survive
// coding: on bandai1 and bandai2-normal 6 to 10 gave the smallest files (0.15% and 0.2% smaller
// than 0), 40 and more the time predictors' size.
constexpr int kLinkedPredictorPenalty = 10;

struct Encoder {
  std::span<const float> values;
  uint32_t frames = 0;
  uint32_t channels = 0;
  const ChannelLinks* links = nullptr;
  CodecOptions options;
  uint32_t block_frames = 0;
  float alphas[kAlphaCount] = {};

  std::span<const ValueDecimal> text_decimals;  // the caller's, sorted by value
  std::vector<std::vector<uint32_t>> text_of;   // per channel: its entries of text_decimals
  std::vector<uint64_t> carried;                // values whose text decimals the blob codes

  std::vector<ChannelHeader> headers;
  std::vector<int64_t> index;     // frames x channels: exact index of every value
  std::vector<float> inv_step;    // frames x channels: 1 / precision step (cost estimates)
  std::vector<uint8_t> choice;    // clusters x channels
  std::vector<int64_t> residual;  // frames x channels
  ClipModels clip_models;         // the restart model and the shared length model
  StaticModel restart_model;
  std::vector<bool> uses_shared;  // per channel: codes its lengths with the shared model
  std::vector<uint8_t> lead;      // per channel: in the lead part (empty: no split)
  std::vector<uint32_t> order;    // varying channels as each block codes them: lead ones first
  RansEncoder rc;                 // reused by every block
  CodecStats stats;

  float v(uint32_t f, uint32_t c) const { return values[size_t{f} * channels + c]; }
  bool varying(uint32_t c) const { return headers[c].ns.system != System::kConstant; }
  uint32_t clusters() const {
    return (frames + options.cluster_frames - 1) / static_cast<uint32_t>(options.cluster_frames);
  }

  // Values around (f, c) as the decoder will see them, with the restart rules: the second frame
  // of a block sees its first frame as both previous frames.
  Neighbourhood Around(uint32_t f, uint32_t c) const {
    const uint32_t t = f % block_frames;
    const uint32_t f1 = f - 1, f2 = t >= 2 ? f - 2 : f - 1;
    Neighbourhood h{v(f1, c), v(f2, c), 0, 0, 0, 0, 0};
    if (const int p = links->parent[c]; p >= 0) {
      h.p0 = v(f, p), h.p1 = v(f1, p), h.p2 = v(f2, p);
    }
    if (const int s = links->sibling[c]; s >= 0) h.s0 = v(f, s), h.s1 = v(f1, s);
    return h;
  }

  void ChooseSystem(uint32_t c) {
    ChannelHeader& h = headers[c];
    h.parent = links->parent[c];
    h.sibling = links->sibling[c];
    bool constant = true;
    for (uint32_t f = 1; f < frames && constant; ++f) {
      constant = std::memcmp(&values[size_t{f} * channels + c], &values[c], 4) == 0;
    }
    // A constant whose text has digits its float lacks is coded as varying, to carry them: a
    // residual of 0 per frame costs a fraction of a bit, the digits as text ten bytes a frame.
    for (size_t k = 0; k < text_of[c].size() && constant && options.decimal_values; ++k) {
      const ValueDecimal& t = text_decimals[text_of[c][k]];
      constant =
          SameDecimal(NormalDecimal(t.digits, t.exp, t.negative), ShortestDecimal(values[t.value]));
    }
    if (constant) {
      h.ns.system = System::kConstant;
      uint32_t bits;
      std::memcpy(&bits, &values[c], 4);
      h.ref = bits;
      return;
    }
    std::vector<Decimal> decimals(frames);
    for (uint32_t f = 0; f < frames; ++f) {
      decimals[f] = options.decimal_values ? ShortestDecimal(v(f, c)) : Decimal{};
    }
    // The text's decimals where given: kept if a decimal system codes them, else the channel is
    // chosen again without them (their digits then stay the caller's to keep).
    if (options.decimal_values && !text_of[c].empty()) {
      std::vector<Decimal> text = decimals;
      for (const uint32_t i : text_of[c]) {
        const ValueDecimal& t = text_decimals[i];
        text[t.value / channels] = NormalDecimal(t.digits, t.exp, t.negative);
      }
      if (ChooseDecimals(c, text, /*decimal_only=*/true)) {
        for (const uint32_t i : text_of[c]) {
          const uint64_t value = text_decimals[i].value;
          if (!SameDecimal(text[value / channels], decimals[value / channels])) {
            carried.push_back(value);
          }
        }
        return;
      }
    }
    ChooseDecimals(c, decimals, false);
  }

  // Picks channel c's system for these decimals of its values and fills its indices; true if a
  // decimal system took them. `decimal_only`: not float bits, even where its steps are coarser
  // (values in [16, 32) at 6 decimals), since they would lose the text's digits.
  bool ChooseDecimals(uint32_t c, const std::vector<Decimal>& decimals, bool decimal_only) {
    ChannelHeader& h = headers[c];
    std::vector<int64_t> ix;
    if (!ChooseNumberSystem(values.subspan(c), channels, frames, decimals, options.decimal_values,
                            decimal_only, &h.ns, &ix)) {
      return false;
    }
    for (uint32_t f = 0; f < frames; ++f) {
      index[size_t{f} * channels + c] = ix[f];
      inv_step[size_t{f} * channels + c] = static_cast<float>(1.0 / StepNear(h.ns, v(f, c)));
    }
    h.ref = ix[0];
    return h.ns.system == System::kGeneral || h.ns.system == System::kFixed;
  }

  std::vector<int> Candidates(uint32_t c) const {
    std::vector<int> out;
    const bool parent = links->parent[c] >= 0, sibling = links->sibling[c] >= 0;
    if (options.mode == CodecMode::kPaper) return {kPredPrevious};  // alpha chosen separately
    if (options.time_predictors) out = {kPredPrevious, kPredLinear};
    for (int a = 0; a < kAlphaCount; ++a) {
      if (parent && options.parent_predictors) out.push_back(kPredParent + a);
      if (parent && options.parent_predictors && options.time_predictors)
        out.push_back(kPredParentLinear + a);
      if (sibling && options.sibling_predictors) out.push_back(kPredSibling + a);
    }
    if (out.empty()) out.push_back(kPredPrevious);
    return out;
  }

  // The paper's choice: least-squares alpha of eq. 5 over the cluster, snapped to the table.
  int PaperChoice(uint32_t c, uint32_t f0, uint32_t f1) const {
    if (links->parent[c] < 0) return kPredPrevious;
    double num = 0, den = 0;
    for (uint32_t f = f0; f < f1; ++f) {
      if (f % block_frames == 0) continue;
      const Neighbourhood h = Around(f, c);
      const double dp = double(h.p0) - h.p1, dc = double(v(f, c)) - h.x1;
      num += dp * dc;
      den += dp * dp;
    }
    const double alpha = den > 0 ? num / den : 0.0;
    int best = 0;
    for (int a = 1; a < kAlphaCount; ++a) {
      if (std::fabs(alphas[a] - alpha) < std::fabs(alphas[best] - alpha)) best = a;
    }
    return kPredParent + best;
  }

  void ChoosePredictors() {
    choice.assign(size_t{clusters()} * channels, kPredPrevious);
    const uint32_t t = static_cast<uint32_t>(options.cluster_frames);
    for (uint32_t c = 0; c < channels; ++c) {
      if (!varying(c)) continue;
      const std::vector<int> candidates = Candidates(c);
      int last = kPredPrevious;
      for (uint32_t k = 0; k < clusters(); ++k) {
        const uint32_t f0 = k * t, f1 = std::min(frames, f0 + t);
        if (f0 % block_frames == 0) last = kPredPrevious;
        int best = candidates.front();
        if (options.mode == CodecMode::kPaper) {
          best = PaperChoice(c, f0, f1);
        } else if (candidates.size() > 1) {
          // Estimated bits of each candidate over the cluster: the length of its residual in
          // precision steps, with a bonus for keeping the previous cluster's predictor.
          int costs[kPredCount] = {};
          for (uint32_t f = f0; f < f1; ++f) {
            if (f % block_frames == 0) continue;
            const Neighbourhood h = Around(f, c);
            const double x = v(f, c), inv = inv_step[size_t{f} * channels + c];
            for (int cand : candidates) {
              const double r = std::fabs(x - Predict(cand, h, alphas)) * inv;
              costs[cand] += r < 4.6e18 ? BitLength(static_cast<uint64_t>(r)) : 63;
            }
          }
          int best_cost = 1 << 30;
          for (int cand : candidates) {
            const int cost =
                costs[cand] - (cand == last || cand == SwapTarget(last) ? 3 : 0) +
                (NeedsParent(cand) || NeedsSibling(cand) ? kLinkedPredictorPenalty : 0);
            if (cost < best_cost) best_cost = cost, best = cand;
          }
        }
        choice[size_t{k} * channels + c] = static_cast<uint8_t>(best);
        last = best;
      }
    }
  }

  void ComputeResiduals() {
    residual.assign(index.size(), 0);
    std::vector<int64_t> cls(index.size(), 0);  // IndexClass of every value, as the decoder has it
    for (uint32_t c = 0; c < channels; ++c) {
      if (!varying(c)) continue;
      for (uint32_t f = 0; f < frames; ++f) {
        const size_t i = size_t{f} * channels + c;
        cls[i] = IndexClass(headers[c].ns, index[i]);
      }
    }
    const uint32_t t = static_cast<uint32_t>(options.cluster_frames);
    std::vector<ClassRange> bounds(channels);
    for (uint32_t f = 0; f < frames; ++f) {
      for (uint32_t c = 0; c < channels; ++c) {
        if (!varying(c)) continue;
        const size_t i = size_t{f} * channels + c;
        if (f % block_frames == 0) {
          residual[i] = index[i] - headers[c].ref;
          continue;
        }
        const int ch = choice[size_t{f / t} * channels + c];
        const NumberSystem ns = headers[c].ns;
        // The second frame of a block sees its first frame as both previous frames.
        const size_t i2 = f % block_frames >= 2 ? i - 2 * channels : i - channels;
        int64_t predicted;
        if (!IndexPrediction(ns, ch, index[i - channels], index[i2], cls[i - channels], cls[i2],
                             &bounds[c], &predicted)) {
          predicted = PredictionIndex(ns, Predict(ch, Around(f, c), alphas), index[i - channels]);
        }
        residual[i] = index[i] - predicted;
      }
    }
  }

  // Counts the symbols each channel's models will code, to store their distributions, and the
  // most common predictor and residual length of each channel.
  void TrainModels() {
    std::vector<uint32_t> choice_counts(size_t{channels} * kPredCount, 0);
    std::vector<uint32_t> length_counts(size_t{channels} * 65, 0);
    const uint32_t t = static_cast<uint32_t>(options.cluster_frames);
    for (uint32_t c = 0; c < channels; ++c) {
      if (!varying(c)) continue;
      for (uint32_t k = 0; k < clusters(); ++k)
        ++choice_counts[c * kPredCount + choice[size_t{k} * channels + c]];
      for (uint32_t f = 0; f < frames; ++f) {
        if (f % block_frames != 0)
          ++length_counts[c * 65 + BitLength(ZigZag(residual[size_t{f} * channels + c]))];
      }
      ChannelHeader& h = headers[c];
      uint32_t seen = 0, half = 0;
      for (uint32_t f = 0; f < frames; ++f) half += f % block_frames != 0;
      for (int n = 0; n <= 64; ++n) {
        seen += length_counts[c * 65 + n];
        if (2 * seen >= half) {
          h.start_length = static_cast<uint8_t>(n);
          break;
        }
      }
      // The time predictor more clusters use (the stored default is one of the two).
      h.default_choice = choice_counts[c * kPredCount + kPredLinear] >
                                 choice_counts[c * kPredCount + kPredPrevious]
                             ? kPredLinear
                             : kPredPrevious;
    }
    // Replay the block coding decisions (without output) to count the symbols of each model.
    std::vector<uint32_t> length_symbols(size_t{channels} * kLengthSymbols, 0);
    // Clip-wide counts in 64 bits: clusters or blocks times channels may pass 2^32.
    uint64_t restart_counts[kRestartSymbols] = {};
    uint64_t flag_counts[3] = {};  // kFlagSame, kFlagSwap, kFlagOther
    for (uint32_t c = 0; c < channels; ++c) {
      if (!varying(c)) continue;
      uint32_t* counts = &length_symbols[size_t{c} * kLengthSymbols];
      int32_t avg = 0;
      int last = 0;
      for (uint32_t f = 0; f < frames; ++f) {
        const uint32_t tb = f % block_frames;
        if (tb == 0) avg = headers[c].start_length << 4, last = headers[c].default_choice;
        if (f % t == 0) {
          const int ch = choice[size_t{f / t} * channels + c];
          ++flag_counts[PredictorFlag(ch, last)];
          last = ch;
        }
        const int len = BitLength(ZigZag(residual[size_t{f} * channels + c]));
        if (tb == 0) {
          if (f > 0) ++restart_counts[RestartSymbol(len, headers[c].start_length)];
          continue;
        }
        ++counts[LengthSymbol(len, avg)];
        avg = UpdateAverage(avg, len);
      }
      NibblesFromCounts(counts, kLengthSymbols, headers[c].nibbles + 1);
    }
    const uint64_t same = flag_counts[kFlagSame], swaps = flag_counts[kFlagSwap];
    const uint64_t changes = swaps + flag_counts[kFlagOther], flags = same + changes;
    clip_models.swap =
        NibbleFromProb(changes ? (double(swaps) + 0.5) / (double(changes) + 1.0) : 0.5);
    clip_models.same = NibbleFromProb(flags ? (double(same) + 0.5) / (double(flags) + 1.0) : 0.5);
    for (uint32_t c = 0; c < channels; ++c) {
      if (!varying(c)) continue;
      headers[c].nibbles[0] = clip_models.same;
      BuildModels(headers[c].nibbles, clip_models.swap, &headers[c].models);
    }
    NibblesFromCounts(restart_counts, kRestartSymbols, clip_models.restart);
    BuildModelFromNibbles(clip_models.restart, kRestartSymbols, &restart_model);
    ShareLengthModels(length_symbols);
  }

  template <typename Count>
  static void NibblesFromCounts(const Count* counts, int count, uint8_t* nibbles) {
    const Count most = *std::max_element(counts, counts + count);
    for (int i = 0; i < count; ++i) {
      nibbles[i] = most ? NibbleFromShare(double(counts[i]) / double(most)) : 0;
    }
  }

  // Bits of coding `counts` with model m (infinite if m cannot code one of the symbols).
  static double CodedBits(const uint32_t* counts, const StaticModel& m) {
    double bits = 0;
    for (int i = 0; i < kLengthSymbols; ++i) {
      if (counts[i] == 0) continue;
      if (m.freq[i] == 0) return 1e300;
      bits += counts[i] * std::log2(double(kScale) / m.freq[i]);
    }
    return bits;
  }

  // Residual lengths are distributed much alike on every channel of a clip (d is the length
  // relative to the channel's own running average), so a channel whose own distribution would
  // save less than its bytes in the table takes the clip's shared one. The shared distribution
  // is fitted to the channels that take it (twice: first to all of them).
  void ShareLengthModels(const std::vector<uint32_t>& counts) {
    uses_shared.assign(channels, false);
    std::vector<bool> fit(channels, true);
    for (int pass = 0; pass < 2; ++pass) {
      uint64_t sum[kLengthSymbols] = {};
      for (uint32_t c = 0; c < channels; ++c) {
        if (!varying(c) || !fit[c]) continue;
        for (int i = 0; i < kLengthSymbols; ++i) sum[i] += counts[size_t{c} * kLengthSymbols + i];
      }
      NibblesFromCounts(sum, kLengthSymbols, clip_models.shared_length);
      StaticModel shared;
      BuildModelFromNibbles(clip_models.shared_length, kLengthSymbols, &shared);
      for (uint32_t c = 0; c < channels; ++c) {
        if (!varying(c)) continue;
        const uint32_t* n = &counts[size_t{c} * kLengthSymbols];
        const ChannelHeader& h = headers[c];
        const double own = CodedBits(n, h.models.length) +
                           8.0 * double(WeightBytes(h.nibbles + 1, kLengthSymbols));
        fit[c] = CodedBits(n, shared) + 8.0 < own;
      }
    }
    for (uint32_t c = 0; c < channels; ++c) {
      if (!varying(c) || !fit[c]) continue;
      uses_shared[c] = true;
      std::copy(std::begin(clip_models.shared_length), std::end(clip_models.shared_length),
                headers[c].nibbles + 1);
      BuildModels(headers[c].nibbles, clip_models.swap, &headers[c].models);
    }
  }

  static int LengthSymbol(int n, int32_t avg) {
    const int d = n - RefLength(avg);
    return d >= -kLengthReach && d <= kLengthReach ? d + kLengthReach : kLengthEscape;
  }

  void EncodeResidual(BitWriter& bits, const ChannelHeader& h, int32_t& avg, int64_t r) {
    const uint64_t z = ZigZag(r);
    const int n = BitLength(z);
    const int symbol = LengthSymbol(n, avg);
    rc.Put(h.models.length, symbol);
    if (symbol == kLengthEscape) bits.Write(static_cast<uint64_t>(n), 7), stats.mantissa_bits += 7;
    WriteMantissa(bits, z, n);
    stats.mantissa_bits += n > 1 ? n - 1 : 0;
    avg = UpdateAverage(avg, n);
  }

  static void WriteMantissa(BitWriter& bits, uint64_t z, int n) {
    if (n < 2) return;
    const int count = n - 1;  // the bits below the leading one
    if (count > 32) {
      bits.Write(z, 32);
      bits.Write(z >> 32, count - 32);
    } else {
      bits.Write(z, count);
    }
  }

  // The lead part: the requested channels and, as the decoder must have them first, every
  // varying channel their predictions may read (links point to lower channels, so one pass from
  // the top closes the set). Constants are outside the blocks: each is marked as the channel
  // before it, to extend that channel's run in the table.
  void SplitLead() {
    order.clear();
    if (!links->lead.empty()) {
      lead.assign(links->lead.begin(), links->lead.end());
      for (uint32_t c = channels; c-- > 0;) {
        if (!lead[c] || !varying(c)) continue;
        for (const int32_t link : {links->parent[c], links->sibling[c]}) {
          if (link >= 0) lead[size_t(link)] = 1;
        }
      }
      for (uint32_t c = 0; c < channels; ++c) {
        if (!varying(c)) lead[c] = c > 0 ? lead[c - 1] : 1;
      }
      for (uint32_t c = 0; c < channels; ++c) {
        if (varying(c) && lead[c]) order.push_back(c);
      }
    }
    for (uint32_t c = 0; c < channels; ++c) {
      if (varying(c) && (lead.empty() || !lead[c])) order.push_back(c);
    }
  }

  void EncodeBlock(uint32_t b, std::vector<uint8_t>* rans_bytes, std::vector<uint8_t>* raw_bytes) {
    BitWriter bits(raw_bytes);
    std::vector<int32_t> avg(channels, 0);
    std::vector<int> last(channels, 0);
    for (uint32_t c = 0; c < channels; ++c) {
      avg[c] = headers[c].start_length << 4;
      last[c] = headers[c].default_choice;
    }
    const uint32_t t = static_cast<uint32_t>(options.cluster_frames);
    const uint32_t f_end = std::min(frames, (b + 1) * block_frames);
    // Channel-major: each channel's frames of the block in one run, as the decoder reads them.
    for (const uint32_t c : order) {
      for (uint32_t f = b * block_frames; f < f_end; ++f) {
        if (f % t == 0) {
          const int ch = choice[size_t{f / t} * channels + c];
          if (options.mode == CodecMode::kPaper) {
            // As published: the alpha table index, 3 bits, for channels with a parent.
            if (links->parent[c] >= 0) {
              bits.Write(static_cast<uint64_t>(ch - kPredParent), 3);
              stats.choice_bits += 3;
            }
          } else {
            const int flag = PredictorFlag(ch, last[c]);
            rc.Put(headers[c].models.flag, flag);
            if (flag == kFlagOther) {
              bits.Write(static_cast<uint64_t>(ch), kChoiceBits);
              stats.choice_bits += kChoiceBits;
            }
          }
          last[c] = ch;
        }
        const int64_t r = residual[size_t{f} * channels + c];
        if (f == 0) {
          // The clip's first frame is the channel's reference index: nothing to code.
        } else if (f % block_frames == 0) {  // restart frame: from the channel's reference
          const uint64_t z = ZigZag(r);
          const int n = BitLength(z);
          const int symbol = RestartSymbol(n, headers[c].start_length);
          rc.Put(restart_model, symbol);
          if (symbol == kRestartEscape) bits.Write(static_cast<uint64_t>(n), 7);
          WriteMantissa(bits, z, n);
          stats.restart_bits += (symbol == kRestartEscape ? 7 : 0) + (n > 1 ? n - 1 : 0);
        } else {
          EncodeResidual(bits, headers[c], avg[c], r);
        }
      }
    }
    rc.Finish(rans_bytes);
    bits.Flush();
  }
};

}  // namespace

Status EncodeClipValues(std::span<const float> values, uint32_t frame_count,
                        const ChannelLinks& links, const CodecOptions& options,
                        std::vector<uint8_t>* blob, CodecStats* stats,
                        std::span<const ValueDecimal> decimals, std::vector<uint64_t>* carried) {
  const size_t channels = links.parent.size();
  if (links.sibling.size() != channels || (!links.lead.empty() && links.lead.size() != channels)) {
    return Status::Error("codec: link arrays differ in size");
  }
  if (channels > kMaxChannels || frame_count > kMaxFrames) {
    return Status::Error("codec: " + std::to_string(frame_count) + " frames x " +
                         std::to_string(channels) + " channels is over the limits");
  }
  if (values.size() != size_t{frame_count} * channels) {
    return Status::Error("codec: " + std::to_string(values.size()) + " values for " +
                         std::to_string(frame_count) + " x " + std::to_string(channels));
  }
  if (!options.sizes_valid()) {
    return Status::Error(
        "codec: cluster and restart sizes must be positive, blocks < 65536 frames");
  }
  for (size_t c = 0; c < channels; ++c) {
    if (links.parent[c] >= static_cast<int32_t>(c) || links.sibling[c] >= static_cast<int32_t>(c)) {
      return Status::Error("codec: channel links must point to earlier channels");
    }
  }
  for (size_t i = 0; i < decimals.size(); ++i) {
    const ValueDecimal& d = decimals[i];
    float value = 0;
    if (d.value >= values.size() || (i > 0 && d.value <= decimals[i - 1].value)) {
      return Status::Error("codec: text decimals must name values in increasing order (value " +
                           std::to_string(d.value) + ")");
    }
    if (!DecimalReadsAs(d.digits, d.exp, d.negative, &value) ||
        std::memcmp(&value, &values[d.value], 4) != 0) {
      return Status::Error("codec: the text decimal of value " + std::to_string(d.value) + " (" +
                           (d.negative ? "-" : "") + std::to_string(d.digits) + "e" +
                           std::to_string(d.exp) + ") does not read back as the value");
    }
  }
  Encoder e;
  e.text_decimals = decimals;
  e.text_of.resize(channels);
  for (size_t i = 0; i < decimals.size(); ++i) {
    e.text_of[decimals[i].value % channels].push_back(static_cast<uint32_t>(i));
  }
  e.values = values;
  e.frames = frame_count;
  e.channels = static_cast<uint32_t>(channels);
  e.links = &links;
  e.options = options;
  e.block_frames = options.block_frames();
  std::copy(std::begin(kPaperAlphas), std::end(kPaperAlphas), e.alphas);
  e.headers.resize(channels);
  e.index.assign(values.size(), 0);
  e.inv_step.assign(values.size(), 0.0f);
  if (frame_count > 0) {
    for (uint32_t c = 0; c < e.channels; ++c) e.ChooseSystem(c);
  } else {
    for (uint32_t c = 0; c < e.channels; ++c) e.headers[c].ns.system = System::kConstant;
  }
  e.ChoosePredictors();
  e.ComputeResiduals();
  e.TrainModels();
  e.SplitLead();

  const uint32_t blocks = (frame_count + e.block_frames - 1) / e.block_frames;
  std::vector<uint8_t> table, data;
  WriteClipModels(e.clip_models, &table);
  TableCursor cursor;
  for (uint32_t c = 0; c < e.channels; ++c)
    WriteChannelHeader(e.headers[c], e.uses_shared[c], static_cast<int>(c), &cursor, &table);
  WriteLeadRuns(e.lead, &table);
  std::vector<uint32_t> rans_offsets, raw_offsets;
  std::vector<uint8_t> raw;
  for (uint32_t b = 0; b < blocks; ++b) {
    rans_offsets.push_back(static_cast<uint32_t>(data.size()));
    raw.clear();
    e.EncodeBlock(b, &data, &raw);
    e.stats.entropy_coded_bytes += data.size() - rans_offsets.back();
    raw_offsets.push_back(static_cast<uint32_t>(data.size()));
    data.insert(data.end(), raw.begin(), raw.end());
  }
  rans_offsets.push_back(static_cast<uint32_t>(data.size()));
  if (data.size() > 0xFFFFFFF0u) return Status::Error("codec: clip too large for one blob");

  blob->clear();
  PutLE<uint32_t>(blob, kTag);
  // Version 6 unless a channel needs 7's normalized system: such blobs stay byte for byte what
  // they were, and readable by version 6 decoders.
  bool normalized = false;
  for (const ChannelHeader& h : e.headers) normalized |= h.ns.system == System::kNormalized;
  PutLE<uint16_t>(blob, normalized ? kVersion : kOldestVersion);
  // Block index entries in 2 bytes where every offset fits (most clips), else 4.
  const uint8_t index_width = data.size() <= 0xFFFF ? 2 : 4;
  blob->push_back(static_cast<uint8_t>(options.mode));
  blob->push_back(index_width);
  PutLE<uint32_t>(blob, frame_count);
  PutLE<uint32_t>(blob, e.channels);
  PutLE<uint16_t>(blob, static_cast<uint16_t>(options.cluster_frames));
  PutLE<uint16_t>(blob, static_cast<uint16_t>(e.block_frames));
  PutLE<uint32_t>(blob, blocks);
  PutLE<uint32_t>(blob, static_cast<uint32_t>(table.size()));
  blob->insert(blob->end(), table.begin(), table.end());
  for (const std::vector<uint32_t>* offsets : {&rans_offsets, &raw_offsets}) {
    for (uint32_t o : *offsets) {
      if (index_width == 2) {
        PutLE<uint16_t>(blob, static_cast<uint16_t>(o));
      } else {
        PutLE<uint32_t>(blob, o);
      }
    }
  }
  blob->insert(blob->end(), data.begin(), data.end());
  PutLE<uint64_t>(blob, BlobHash(*blob));
  if (stats != nullptr) {
    e.stats.header_bytes = blob->size() - data.size();
    for (const ChannelHeader& h : e.headers) {
      e.stats.constant_channels += h.ns.system == System::kConstant;
      e.stats.float_channels += h.ns.system == System::kFloatBits;
      e.stats.general_channels += h.ns.system == System::kGeneral;
      e.stats.fixed_channels += h.ns.system == System::kFixed;
      e.stats.normalized_channels += h.ns.system == System::kNormalized;
    }
    for (bool shared : e.uses_shared) e.stats.shared_length_channels += shared;
    *stats = e.stats;
  }
  if (carried != nullptr) {
    std::sort(e.carried.begin(), e.carried.end());
    *carried = std::move(e.carried);
  }
  return Status::Ok();
}

}  // namespace mocapdb::runtime
