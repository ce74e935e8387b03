// Clip decoder: restart block by restart block, frame by frame, channel by channel (parents
// before children, as the predictors need). No allocation: all state lives in caller scratch.

#include <cstring>

#include "blob_format.h"
#include "mocapdb/runtime/clip_codec.h"

namespace mocapdb::runtime {

using namespace codec;  // NOLINT: internal namespace of this module

namespace {

Status Corrupt(const char* what, uint32_t frame) {
  return Status::Error(std::string("compressed clip is damaged: ") + what + " at frame " +
                       std::to_string(frame));
}

uint64_t ReadMantissa(BitReader& bits, int n) {
  if (n < 2) return static_cast<uint64_t>(n);
  const int count = n - 1;
  uint64_t low = count > 32 ? bits.Read(32) | (bits.Read(count - 32) << 32) : bits.Read(count);
  return (uint64_t{1} << count) | low;
}

// Returns the residual length n, or -1 for a length outside 0..64 (damaged data).
int DecodeLength(RangeDecoder& rc, BitReader& bits, ChannelState& s) {
  const int ref = RefLength(s.avg);
  int n = ref;
  if (rc.DecodeBit(&s.m.p[1])) {
    const int positive = rc.DecodeBit(&s.m.p[2]);
    int a = 1;
    while (a <= kUnary && rc.DecodeBit(&s.m.p[2 + a])) ++a;
    if (a > kUnary) a = kUnary + 1 + static_cast<int>(bits.Read(7));
    n = positive ? ref + a : ref - a;
  }
  if (n < 0 || n > 64) return -1;
  s.avg = UpdateAverage(s.avg, n);
  return n;
}

}  // namespace

Status DecodeFramesJob::Run() const {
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
  if (frame_count == 0) return Status::Ok();

  // Carve the scratch memory.
  uint8_t* base = scratch.data();
  base += (alignof(ChannelState) - reinterpret_cast<uintptr_t>(base) % alignof(ChannelState)) %
          alignof(ChannelState);
  ChannelState* states = reinterpret_cast<ChannelState*>(base);
  uint32_t* varying = reinterpret_cast<uint32_t*>(states + C);
  float* rows = reinterpret_cast<float*>(varying + C);

  const uint8_t* p = L.channel_table;
  const uint8_t* table_end = L.block_index;
  uint32_t varying_count = 0;
  for (uint32_t c = 0; c < C; ++c) {
    ChannelHeader& h = states[c].h;
    if (!ReadChannelHeader(&p, table_end, static_cast<int>(c), &h)) {
      return Status::Error("compressed clip is damaged: channel table entry " + std::to_string(c));
    }
    if (h.ns.system == System::kConstant) {
      const uint32_t bits = static_cast<uint32_t>(h.ref);
      for (int r = 0; r < 3; ++r) std::memcpy(&rows[r * C + c], &bits, 4);
    } else {
      varying[varying_count++] = c;
    }
  }
  if (p != table_end) return Status::Error("compressed clip is damaged: channel table size");

  const uint32_t t = L.cluster_frames;
  const bool paper = L.info.mode == CodecMode::kPaper;
  const uint32_t last = first_frame + frame_count;
  for (uint32_t b = first_frame / B; b * B < last; ++b) {
    const uint32_t r0 = GetLE<uint32_t>(L.block_index + 4 * b);
    const uint32_t r1 = GetLE<uint32_t>(L.block_index + 4 * (b + 1));
    const uint32_t raw = GetLE<uint32_t>(L.block_index + 4 * (L.info.block_count + 1 + b));
    if (!(r0 <= raw && raw <= r1 && r1 <= L.data_size)) return Corrupt("block index", b * B);
    RangeDecoder rc(L.data + r0, raw - r0);
    BitReader bits(L.data + raw, r1 - raw);
    for (uint32_t i = 0; i < varying_count; ++i) {
      ChannelState& s = states[varying[i]];
      for (int k = 0; k < kContexts; ++k) s.m.p[k] = ProbFromNibble(s.h.nibbles[k]);
      s.avg = s.h.start_length << 4;
      s.last_choice = s.h.default_choice;
    }
    const uint32_t f_end = std::min(last, (b + 1) * B);
    for (uint32_t f = b * B; f < f_end; ++f) {
      const uint32_t tb = f - b * B;
      float* row = rows + (f % 3) * C;
      const float* row1 = rows + ((f + 2) % 3) * C;
      const float* row2 = tb >= 2 ? rows + ((f + 1) % 3) * C : row1;
      if (f % t == 0) {
        for (uint32_t i = 0; i < varying_count; ++i) {
          ChannelState& s = states[varying[i]];
          int choice = s.last_choice;
          if (paper) {
            choice = s.h.parent >= 0 ? kPredParent + static_cast<int>(bits.Read(3)) : kPredPrevious;
          } else if (rc.DecodeBit(&s.m.p[0])) {
            choice = static_cast<int>(bits.Read(kChoiceBits));
          }
          if (choice >= kPredCount || (NeedsParent(choice) && s.h.parent < 0) ||
              (NeedsSibling(choice) && s.h.sibling < 0)) {
            return Corrupt("predictor choice", f);
          }
          s.last_choice = choice;
        }
      }
      for (uint32_t i = 0; i < varying_count; ++i) {
        const uint32_t c = varying[i];
        ChannelState& s = states[c];
        int64_t index;
        if (tb == 0) {
          const int n = static_cast<int>(bits.Read(7));
          if (n > 64) return Corrupt("restart value", f);
          index = static_cast<int64_t>(static_cast<uint64_t>(s.h.ref) +
                                       static_cast<uint64_t>(UnZigZag(ReadMantissa(bits, n))));
        } else {
          Neighbourhood h{row1[c], row2[c], 0, 0, 0, 0, 0};
          if (s.h.parent >= 0)
            h.p0 = row[s.h.parent], h.p1 = row1[s.h.parent], h.p2 = row2[s.h.parent];
          if (s.h.sibling >= 0) h.s0 = row[s.h.sibling], h.s1 = row1[s.h.sibling];
          const int64_t predicted =
              PredictionIndex(s.h.ns, Predict(s.last_choice, h, L.alphas), s.last_index);
          const int n = DecodeLength(rc, bits, s);
          if (n < 0) return Corrupt("residual length", f);
          index = static_cast<int64_t>(static_cast<uint64_t>(predicted) +
                                       static_cast<uint64_t>(UnZigZag(ReadMantissa(bits, n))));
        }
        if (!IndexToFloat(s.h.ns, index, &row[c])) return Corrupt("value out of range", f);
        s.last_index = index;
      }
      if (f >= first_frame)
        std::memcpy(&output[size_t{f - first_frame} * C], row, C * sizeof(float));
    }
  }
  return Status::Ok();
}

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

Status DecodeClipValues(std::span<const uint8_t> blob, std::vector<float>* values,
                        CodecInfo* info) {
  CodecInfo local;
  if (Status s = ReadCodecInfo(blob, &local); !s.ok()) return s;
  std::vector<uint8_t> scratch(local.scratch_bytes);
  values->assign(size_t{local.frame_count} * local.channel_count, 0.0f);
  DecodeFramesJob job{blob, 0, local.frame_count, *values, scratch};
  if (Status s = job.Run(); !s.ok()) return s;
  if (info != nullptr) *info = local;
  return Status::Ok();
}

}  // namespace mocapdb::runtime
