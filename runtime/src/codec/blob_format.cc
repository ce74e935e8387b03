#include "blob_format.h"

#include <algorithm>

#include "mocapdb/runtime/database_format.h"

#define XXH_INLINE_ALL  // header-only use: the runtime links nothing but the standard library
#include <xxhash.h>

namespace mocapdb::runtime::codec {

uint64_t BlobHash(std::span<const uint8_t> bytes) {
  return XXH3_64bits(bytes.data(), bytes.size());
}

}  // namespace mocapdb::runtime::codec

// The database's checksums use the same hash (defined here, beside the header-only include).
namespace mocapdb::runtime::dbformat {
uint64_t Hash64(std::span<const uint8_t> bytes) { return XXH3_64bits(bytes.data(), bytes.size()); }
}  // namespace mocapdb::runtime::dbformat

namespace mocapdb::runtime::codec {

void WriteChannelHeader(const ChannelHeader& h, int channel, std::vector<uint8_t>* out) {
  out->push_back(static_cast<uint8_t>(static_cast<uint8_t>(h.ns.system) | (h.ns.digits << 2)));
  if (h.ns.system == System::kConstant) {
    PutLE<uint32_t>(out, static_cast<uint32_t>(h.ref));
    return;
  }
  PutVarint(out, h.parent < 0 ? 0 : static_cast<uint64_t>(channel - h.parent));
  PutVarint(out, h.sibling < 0 ? 0 : static_cast<uint64_t>(channel - h.sibling));
  PutVarint(out, ZigZag(h.ref));
  // Predictor id (5 bits), start length (7 bits) and the flag's nibble in two bytes; then the
  // range [lo, hi] of length symbols with a weight, and the escape's nibble and theirs.
  const uint32_t packed = h.default_choice | (h.start_length << 5) | (h.nibbles[0] << 12);
  PutLE<uint16_t>(out, static_cast<uint16_t>(packed));
  const uint8_t* length = h.nibbles + 1;
  int lo = 0, hi = kLengthEscape - 1;
  while (lo <= hi && length[lo] == 0) ++lo;
  while (hi >= lo && length[hi] == 0) --hi;
  if (lo > hi) lo = 15, hi = 0;  // no weights
  out->push_back(static_cast<uint8_t>(lo | (hi << 4)));
  std::vector<uint8_t> nibbles = {length[kLengthEscape]};
  for (int i = lo; i <= hi; ++i) nibbles.push_back(length[i]);
  for (size_t k = 0; k < nibbles.size(); k += 2) {
    const uint8_t second = k + 1 < nibbles.size() ? nibbles[k + 1] : 0;
    out->push_back(static_cast<uint8_t>(nibbles[k] | (second << 4)));
  }
}

bool ReadChannelHeader(const uint8_t** p, const uint8_t* end, int channel, ChannelHeader* h) {
  if (*p >= end) return false;
  const uint8_t tag = *(*p)++;
  h->ns.system = static_cast<System>(tag & 3);
  h->ns.digits = static_cast<uint8_t>(tag >> 2);
  switch (h->ns.system) {
    case System::kConstant:
      if (end - *p < 4) return false;
      h->ref = GetLE<uint32_t>(*p);
      *p += 4;
      h->parent = h->sibling = -1;
      return true;
    case System::kGeneral:
      if (h->ns.digits < 1 || h->ns.digits > kMaxGeneralDigits) return false;
      break;
    case System::kFixed:
      if (h->ns.digits > kMaxFixedDecimals) return false;
      break;
    case System::kFloatBits:
      break;
  }
  uint64_t parent = 0, sibling = 0, ref = 0;
  if (!GetVarint(p, end, &parent) || !GetVarint(p, end, &sibling) || !GetVarint(p, end, &ref)) {
    return false;
  }
  if (parent > static_cast<uint64_t>(channel) || sibling > static_cast<uint64_t>(channel)) {
    return false;  // links point to earlier channels only
  }
  h->parent = parent == 0 ? -1 : channel - static_cast<int32_t>(parent);
  h->sibling = sibling == 0 ? -1 : channel - static_cast<int32_t>(sibling);
  h->ref = UnZigZag(ref);
  if (end - *p < 3) return false;
  const uint32_t packed = GetLE<uint16_t>(*p);
  *p += 2;
  h->default_choice = static_cast<uint8_t>(packed & 31);
  h->start_length = static_cast<uint8_t>((packed >> 5) & 127);
  if (h->default_choice >= kPredCount || h->start_length > 64) return false;
  const uint8_t range = *(*p)++;
  int lo = range & 15, hi = range >> 4;
  if (lo == 15 && hi == 0) {
    lo = 0, hi = -1;
  } else if (lo > hi || hi >= kLengthEscape) {
    return false;
  }
  const size_t count = static_cast<size_t>(hi - lo + 2);  // the escape and [lo, hi]
  if (static_cast<size_t>(end - *p) < (count + 1) / 2) return false;
  std::fill(std::begin(h->nibbles), std::end(h->nibbles), uint8_t{0});
  h->nibbles[0] = static_cast<uint8_t>(packed >> 12);
  for (size_t k = 0; k < count; ++k) {
    const uint8_t b = (*p)[k / 2];
    const uint8_t q = k % 2 ? b >> 4 : b & 15;
    h->nibbles[1 + (k == 0 ? kLengthEscape : lo + static_cast<int>(k) - 1)] = q;
  }
  *p += (count + 1) / 2;
  BuildModels(h->nibbles, &h->models);
  return true;
}

Status ParseLayout(std::span<const uint8_t> blob, BlobLayout* layout) {
  if (blob.size() < kFixedHeaderBytes + kAlphaCount * 4 + kHashBytes) {
    return Status::Error("compressed clip: " + std::to_string(blob.size()) +
                         " bytes is shorter than a header");
  }
  const uint8_t* b = blob.data();
  if (GetLE<uint32_t>(b) != kTag) return Status::Error("compressed clip: wrong tag");
  const uint16_t version = GetLE<uint16_t>(b + 4);
  if (version != kVersion) {
    return Status::Error("compressed clip: format version " + std::to_string(version) +
                         ", this build reads version " + std::to_string(kVersion));
  }
  CodecInfo& info = layout->info;
  if (b[6] > 1) return Status::Error("compressed clip: unknown mode");
  info.mode = static_cast<CodecMode>(b[6]);
  info.frame_count = GetLE<uint32_t>(b + 8);
  info.channel_count = GetLE<uint32_t>(b + 12);
  layout->cluster_frames = GetLE<uint16_t>(b + 16);
  info.block_frames = GetLE<uint16_t>(b + 18);
  info.block_count = GetLE<uint32_t>(b + 20);
  const uint32_t table_bytes = GetLE<uint32_t>(b + 24);
  if (info.frame_count > kMaxFrames || info.channel_count > kMaxChannels ||
      layout->cluster_frames == 0 || info.block_frames == 0 ||
      info.block_frames % layout->cluster_frames != 0 ||
      info.block_count != (info.frame_count + info.block_frames - 1) / info.block_frames) {
    return Status::Error("compressed clip: inconsistent header");
  }
  for (int a = 0; a < kAlphaCount; ++a) {
    layout->alphas[a] = GetLE<float>(b + kFixedHeaderBytes + 4 * a);
    if (!(std::abs(layout->alphas[a]) <= 16.0f)) return Status::Error("compressed clip: bad alpha");
  }
  const size_t body = blob.size() - kHashBytes;
  size_t pos = kFixedHeaderBytes + kAlphaCount * 4;
  const size_t index_bytes = (2 * size_t{info.block_count} + 1) * 4;
  if (table_bytes > body - pos || index_bytes > body - pos - table_bytes) {
    return Status::Error("compressed clip: tables run past the end");
  }
  layout->channel_table = b + pos;
  layout->table_bytes = table_bytes;
  pos += table_bytes;
  layout->block_index = b + pos;
  pos += index_bytes;
  layout->data = b + pos;
  layout->data_size = body - pos;
  // A copy of the channel table behind a ParsedTable stamp (the decoder's cache of it), channel
  // headers, the channel order (varying, then constant) and one block of frames (the partial
  // blocks at a window's ends), plus alignment slack.
  const size_t block_frames = std::min(info.block_frames, info.frame_count);
  info.scratch_bytes = sizeof(ParsedTable) + layout->table_bytes_padded() +
                       size_t{info.channel_count} * (sizeof(ChannelHeader) + sizeof(uint32_t) +
                                                     block_frames * sizeof(float)) +
                       alignof(ChannelHeader);
  return Status::Ok();
}

}  // namespace mocapdb::runtime::codec
