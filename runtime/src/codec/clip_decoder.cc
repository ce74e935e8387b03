// Clip decoder: restart block by restart block, channel by channel (parents before children, as
// the predictors need), each channel's frames of the block in one run. No allocation: all state
// lives in caller scratch.

#include <algorithm>
#include <cstring>
#include <vector>

#include "blob_format.h"
#include "mocapdb/runtime/clip_codec.h"

namespace mocapdb::runtime {

using namespace codec;  // NOLINT: internal namespace of this module

namespace {

Status Corrupt(const char* what, uint32_t frame) {
  return Status::Error(std::string("compressed clip is damaged: ") + what + " at frame " +
                       std::to_string(frame));
}

// The zigzag value of bit length n: its leading one and the n - 1 raw bits below it. Without a
// branch on n, which is data (0 and 1 are common).
[[gnu::always_inline]] inline uint64_t ReadMantissa(BitReader& bits, int n) {
  const int count = n > 0 ? n - 1 : 0;
  const uint64_t lead = uint64_t{n > 0} << count;
  if (count > 32) [[unlikely]] {
    return lead | bits.Read(32) | (bits.Read(count - 32) << 32);
  }
  return lead | bits.Read(count);
}

// Returns the residual length n, or -1 for a length outside 0..64 (damaged data).
[[gnu::always_inline]] inline int DecodeLength(RansDecoder& rc, BitReader& bits,
                                               const StaticModel& model, int32_t& avg) {
  const int d = rc.Decode(model);
  const int n =
      d == kLengthEscape ? static_cast<int>(bits.Read(7)) : RefLength(avg) + d - kLengthReach;
  if (n < 0 || n > 64) return -1;
  avg = UpdateAverage(avg, n);
  return n;
}

// Where one block is decoded: frames [first, first + count) at `base`, `stride` floats apart.
// Frames from `value_end` on are past the window: their symbols are read (the next channel's
// follow them in the streams), their values are not computed.
struct BlockFrames {
  float* base;
  size_t stride;
  uint32_t first, count, value_end;
  int64_t* indices;  // DecodeClipDecimals: each value's index, laid out as base (else null)
  float& at(uint32_t f, uint32_t c) const { return base[size_t{f - first} * stride + c]; }
  int64_t& index_at(uint32_t f, uint32_t c) const {
    return indices[size_t{f - first} * stride + c];
  }
};

// What DecodeClipDecimals wants besides the floats: every value's index and each channel's
// number system.
struct IndexSink {
  std::vector<int64_t> indices;
  std::vector<NumberSystem> systems;
};

// One varying channel through one block: its stream is contiguous (channel-major), its parent
// and sibling, lower channels, are already decoded.
template <bool kIndices>
Status DecodeChannel(const BlobLayout& L, const ChannelHeader& h, const StaticModel& restart,
                     uint32_t c, const BlockFrames& out, RansDecoder& rc_io, BitReader& bits_io) {
  // Local copies keep the coder states in registers (the stores into `out` would otherwise make
  // the compiler reload them); written back at the end, errors end the decode anyway.
  RansDecoder rc = rc_io;
  BitReader bits = bits_io;
  int32_t avg = h.start_length << 4;
  int choice = h.default_choice;
  const bool paper = L.info.mode == CodecMode::kPaper;
  const uint32_t t = L.cluster_frames;
  int64_t i1 = 0, i2 = 0, k1 = 0, k2 = 0;  // the two previous indices and their classes
  ClassRange bounds;
  GeneralClassCache floats;
  // Blocks start at a multiple of t, so each pass of the outer loop is one cluster.
  const uint32_t end = out.first + out.count;
  for (uint32_t f = out.first; f < end;) {
    if (paper) {
      choice = h.parent >= 0 ? kPredParent + static_cast<int>(bits.Read(3)) : kPredPrevious;
    } else if (const int flag = rc.Decode(h.models.flag); flag == kFlagSwap) {
      choice = SwapTarget(choice);
    } else if (flag == kFlagOther) {
      choice = static_cast<int>(bits.Read(kChoiceBits));
    }
    if (choice >= kPredCount || (NeedsParent(choice) && h.parent < 0) ||
        (NeedsSibling(choice) && h.sibling < 0)) {
      return Corrupt("predictor choice", f);
    }
    const uint32_t cluster_end = std::min(end, f + t);
    const uint32_t value_end = std::min(cluster_end, out.value_end);
    if (f == out.first) {  // the block's first frame: from the channel's frame-0 index
      i1 = h.ref;
      if (f > 0) {
        const int d = rc.Decode(restart);
        const int n =
            d == kRestartEscape ? static_cast<int>(bits.Read(7)) : h.start_length + d + kRestartLow;
        if (n < 0 || n > 64) return Corrupt("restart value", f);
        i1 = static_cast<int64_t>(static_cast<uint64_t>(i1) +
                                  static_cast<uint64_t>(UnZigZag(ReadMantissa(bits, n))));
      }
      if (!IndexToFloat(h.ns, i1, &floats, &out.at(f, c), &k1)) {
        return Corrupt("value out of range", f);
      }
      if constexpr (kIndices) out.index_at(f, c) = i1;
      i2 = i1, k2 = k1;  // the second frame sees the first as both previous frames
      ++f;
    }
    for (; f < value_end; ++f) {
      int64_t predicted;
      if (!IndexPrediction(h.ns, choice, i1, i2, k1, k2, &bounds, &predicted)) {
        const uint32_t f2 = f - out.first >= 2 ? f - 2 : f - 1;
        Neighbourhood nb{out.at(f - 1, c), out.at(f2, c), 0, 0, 0, 0, 0};
        if (h.parent >= 0) {
          const uint32_t p = uint32_t(h.parent);
          nb.p0 = out.at(f, p), nb.p1 = out.at(f - 1, p), nb.p2 = out.at(f2, p);
        }
        if (h.sibling >= 0) {
          nb.s0 = out.at(f, uint32_t(h.sibling)), nb.s1 = out.at(f - 1, uint32_t(h.sibling));
        }
        predicted = PredictionIndex(h.ns, Predict(choice, nb, kPaperAlphas), i1);
      }
      const int n = DecodeLength(rc, bits, h.models.length, avg);
      if (n < 0) return Corrupt("residual length", f);
      const int64_t index =
          static_cast<int64_t>(static_cast<uint64_t>(predicted) +
                               static_cast<uint64_t>(UnZigZag(ReadMantissa(bits, n))));
      int64_t k;
      if (!IndexToFloat(h.ns, index, &floats, &out.at(f, c), &k)) {
        return Corrupt("value out of range", f);
      }
      if constexpr (kIndices) out.index_at(f, c) = index;
      i2 = i1, k2 = k1, i1 = index, k1 = k;
    }
    for (; f < cluster_end; ++f) {
      const int n = DecodeLength(rc, bits, h.models.length, avg);
      if (n < 0) return Corrupt("residual length", f);
      (void)ReadMantissa(bits, n);
    }
  }
  rc_io = rc;
  bits_io = bits;
  return Status::Ok();
}

Status ParseChannelTable(const BlobLayout& L, ParsedTable* parsed, uint8_t* table_copy,
                         ChannelHeader* headers, uint32_t* order) {
  parsed->magic = 0;  // stays 0 if the table is damaged
  const uint32_t C = L.info.channel_count;
  const uint8_t* p = L.channel_table;
  const uint8_t* table_end = L.channel_table + L.table_bytes;
  ClipModels clip;
  if (!ReadClipModels(&p, table_end, &clip)) {
    return Status::Error("compressed clip is damaged: clip models of the channel table");
  }
  BuildModelFromNibbles(clip.restart, kRestartSymbols, &parsed->restart);
  TableCursor cursor;
  for (uint32_t c = 0; c < C; ++c) {
    if (!ReadChannelHeader(&p, table_end, static_cast<int>(c), clip, L.version, &cursor,
                           &headers[c])) {
      return Status::Error("compressed clip is damaged: channel table entry " + std::to_string(c));
    }
  }
  if (!ReadLeadRuns(&p, table_end, C, headers)) {
    return Status::Error("compressed clip is damaged: lead channels of the channel table");
  }
  // Varying lead channels, the other varying ones, then the constants (from the end). A lead
  // channel's prediction may only read lead channels or constants: the lead part decodes alone.
  uint32_t lead_count = 0, varying_count = 0, constant_count = 0;
  for (uint32_t c = 0; c < C; ++c) {
    const ChannelHeader& h = headers[c];
    if (h.ns.system == System::kConstant) continue;
    for (const int32_t link : {h.parent, h.sibling}) {
      if (h.lead && link >= 0 && !headers[link].lead &&
          headers[link].ns.system != System::kConstant) {
        return Status::Error("compressed clip is damaged: lead channel " + std::to_string(c) +
                             " links to channel " + std::to_string(link) + " outside the lead");
      }
    }
    lead_count += h.lead;
  }
  for (uint32_t c = 0, lead_at = 0, other_at = lead_count; c < C; ++c) {
    if (headers[c].ns.system == System::kConstant) {
      order[C - 1 - constant_count++] = c;
    } else {
      order[headers[c].lead ? lead_at++ : other_at++] = c;
      ++varying_count;
    }
  }
  if (p != table_end) return Status::Error("compressed clip is damaged: channel table size");
  std::memcpy(table_copy, L.channel_table, L.table_bytes);
  parsed->channel_count = C;
  parsed->table_bytes = L.table_bytes;
  parsed->varying_count = varying_count;
  parsed->lead_count = lead_count;
  parsed->magic = ParsedTable::Magic(L.version);
  return Status::Ok();
}

// DecodeFramesJob::Run, and with kIndices the indices too, into `sink` (whole clips only: every
// block is then decoded in place). One instantiation per caller, each with one DecodeChannel:
// with both in one function the compiler inlined neither, nor IndexToFloat in them (under
// callgrind, 3000 random 1-second windows of bandai1 took 2.09 billion instructions against
// 1.90 before the indices existed; 1.93 now, with IndexToFloat's class cache always inlined).
template <bool kIndices>
Status RunDecode(const DecodeFramesJob& job, IndexSink* sink) {
  const auto& [blob, first_frame, frame_count, output, scratch, lead_only] = job;
  BlobLayout L;
  if (Status s = ParseLayout(blob, &L); !s.ok()) return s;
  const uint32_t C = L.info.channel_count, F = L.info.frame_count, B = L.info.block_frames;
  if (first_frame > F || frame_count > F - first_frame) {
    return Status::Error("decode: frames [" + std::to_string(first_frame) + ", " +
                         std::to_string(uint64_t{first_frame} + frame_count) +
                         ") outside the clip's " + std::to_string(F));
  }
  if (output.size() < size_t{frame_count} * C) return Status::Error("decode: output too small");
  if (scratch.size() < L.info.scratch_bytes) return Status::Error("decode: scratch too small");
  if (frame_count == 0 || C == 0) return Status::Ok();  // nothing to write (output may be empty)
  if (kIndices && (first_frame != 0 || frame_count != F || lead_only)) {
    return Status::Error("decode: indices only for whole clips");
  }

  // Carve the scratch memory: what it was last parsed from, headers, channel order (varying
  // first, then constant), one block.
  uint8_t* base = scratch.data();
  base += (alignof(ChannelHeader) - reinterpret_cast<uintptr_t>(base) % alignof(ChannelHeader)) %
          alignof(ChannelHeader);
  ParsedTable* parsed = reinterpret_cast<ParsedTable*>(base);
  uint8_t* table_copy = base + sizeof(ParsedTable);
  ChannelHeader* headers = reinterpret_cast<ChannelHeader*>(table_copy + L.table_bytes_padded());
  uint32_t* order = reinterpret_cast<uint32_t*>(headers + C);
  float* block = reinterpret_cast<float*>(order + C);
  if (!parsed->Holds(L)) {
    if (Status s = ParseChannelTable(L, parsed, table_copy, headers, order); !s.ok()) return s;
  }
  if constexpr (kIndices) {
    sink->indices.assign(size_t{F} * C, 0);
    sink->systems.resize(C);
    for (uint32_t c = 0; c < C; ++c) sink->systems[c] = headers[c].ns;
  }
  const uint32_t varying_count = parsed->varying_count;
  const uint32_t constant_count = C - varying_count;
  const uint32_t decoded_count = lead_only ? parsed->lead_count : varying_count;

  const uint32_t last = first_frame + frame_count;
  for (uint32_t b = first_frame / B; b * B < last; ++b) {
    const uint32_t r0 = L.IndexEntry(b), r1 = L.IndexEntry(b + 1);
    const uint32_t raw = L.IndexEntry(L.info.block_count + 1 + b);
    if (!(r0 <= raw && raw <= r1 && r1 <= L.data_size)) return Corrupt("block index", b * B);
    RansDecoder rc(L.data + r0, raw - r0);
    BitReader bits(L.data + raw, r1 - raw);
    // A block inside the window is decoded in place; one that sticks out goes through scratch.
    const uint32_t f0 = b * B, f1 = std::min(F, f0 + B);
    const bool inside = f0 >= first_frame && f1 <= last;
    const BlockFrames frames{inside ? output.data() + size_t{f0 - first_frame} * C : block,
                             C,
                             f0,
                             f1 - f0,
                             std::min(f1, last),
                             kIndices ? sink->indices.data() + size_t{f0} * C : nullptr};
    for (uint32_t i = 0; i < constant_count; ++i) {
      const uint32_t c = order[C - 1 - i];
      const uint32_t bits_of_value = static_cast<uint32_t>(headers[c].ref);
      for (uint32_t f = f0; f < f1; ++f) std::memcpy(&frames.at(f, c), &bits_of_value, 4);
    }
    // The lead channels come first in each block's streams: a lead-only job stops after them.
    for (uint32_t i = 0; i < decoded_count; ++i) {
      const uint32_t c = order[i];
      if (Status s = DecodeChannel<kIndices>(L, headers[c], parsed->restart, c, frames, rc, bits);
          !s.ok())
        return s;
    }
    if (!inside) {
      const uint32_t from = std::max(f0, first_frame), to = std::min(f1, last);
      float* dst = output.data() + size_t{from - first_frame} * C;
      if (decoded_count == varying_count) {
        std::memcpy(dst, &frames.at(from, 0), size_t{to - from} * C * sizeof(float));
      } else {  // only what was decoded: the other channels of output stay as they were
        for (uint32_t f = from; f < to; ++f, dst += C) {
          for (uint32_t i = 0; i < decoded_count; ++i) dst[order[i]] = frames.at(f, order[i]);
          for (uint32_t i = C - constant_count; i < C; ++i) dst[order[i]] = frames.at(f, order[i]);
        }
      }
    }
  }
  return Status::Ok();
}

}  // namespace

Status DecodeFramesJob::Run() const { return RunDecode<false>(*this, nullptr); }

Status ReadCodecInfo(std::span<const uint8_t> blob, CodecInfo* info) {
  BlobLayout layout;
  if (Status s = ParseLayout(blob, &layout); !s.ok()) return s;
  const uint64_t stored = GetLE<uint64_t>(blob.data() + blob.size() - kHashBytes);
  if (BlobHash(blob.first(blob.size() - kHashBytes)) != stored) {
    return Status::Error("compressed clip: hash mismatch (damaged data)");
  }
  *info = layout.info;
  return Status::Ok();
}

Status DecodeClipValues(std::span<const uint8_t> blob, std::vector<float>* values, CodecInfo* info,
                        bool lead_only) {
  CodecInfo local;
  if (Status s = ReadCodecInfo(blob, &local); !s.ok()) return s;
  std::vector<uint8_t> scratch(local.scratch_bytes);
  values->assign(size_t{local.frame_count} * local.channel_count, 0.0f);
  DecodeFramesJob job{blob, 0, local.frame_count, *values, scratch, lead_only};
  if (Status s = job.Run(); !s.ok()) return s;
  if (info != nullptr) *info = local;
  return Status::Ok();
}

Status DecodeClipDecimals(std::span<const uint8_t> blob, std::vector<float>* values,
                          std::vector<ValueDecimal>* decimals) {
  CodecInfo info;
  if (Status s = ReadCodecInfo(blob, &info); !s.ok()) return s;
  std::vector<uint8_t> scratch(info.scratch_bytes);
  values->assign(size_t{info.frame_count} * info.channel_count, 0.0f);
  IndexSink sink;
  if (Status s = RunDecode<true>({blob, 0, info.frame_count, *values, scratch, false}, &sink);
      !s.ok())
    return s;
  // A decimal channel's values are coded by their shortest decimals, except where the encoder
  // was given the text's: those are the ones that differ.
  decimals->clear();
  const uint32_t C = info.channel_count;
  for (size_t i = 0; i < values->size(); ++i) {
    const NumberSystem ns = sink.systems[i % C];
    if (ns.system != System::kGeneral && ns.system != System::kFixed) continue;
    const Decimal d = IndexDecimal(ns, sink.indices[i]);
    if (!d.finite) return Status::Error("compressed clip is damaged: a decimal out of range");
    if (SameDecimal(d, ShortestDecimal((*values)[i]))) continue;
    decimals->push_back({i, d.digits, d.exp, d.negative});
  }
  return Status::Ok();
}

}  // namespace mocapdb::runtime
