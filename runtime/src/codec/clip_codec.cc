// The parts of clip_codec.h that belong to neither direction: channel links from a skeleton,
// statistics, and the clip-level entry point of the encoder.

#include "mocapdb/runtime/clip_codec.h"

namespace mocapdb::runtime {

ChannelLinks ChannelLinks::FromSkeleton(const Skeleton& sk) {
  ChannelLinks links;
  links.parent.assign(sk.channel_count(), -1);
  links.sibling.assign(sk.channel_count(), -1);
  auto group = [](ChannelType t) {
    return IsTranslation(t) ? 0 : IsEulerRotation(t) ? 1 : IsQuaternion(t) ? 2 : 3;
  };
  for (int j = 0; j < sk.joint_count(); ++j) {
    const int parent = sk.parents[j];
    int previous = -1;
    for (uint32_t c = sk.channel_begin[j]; c < sk.channel_begin[j + 1]; ++c) {
      const ChannelType t = sk.channels[c];
      if (parent >= 0) {
        // The parent's channel of the same kind (its Zrotation for a Zrotation); a parent
        // without that kind leaves the channel to the time predictors.
        for (uint32_t pc = sk.channel_begin[parent]; pc < sk.channel_begin[parent + 1]; ++pc) {
          if (sk.channels[pc] == t) links.parent[c] = static_cast<int32_t>(pc);
        }
      }
      if (previous >= 0 && group(sk.channels[previous]) == group(t)) links.sibling[c] = previous;
      previous = static_cast<int>(c);
    }
  }
  return links;
}

void CodecStats::Add(const CodecStats& o) {
  header_bytes += o.header_bytes;
  entropy_coded_bytes += o.entropy_coded_bytes;
  mantissa_bits += o.mantissa_bits;
  restart_bits += o.restart_bits;
  choice_bits += o.choice_bits;
  constant_channels += o.constant_channels;
  float_channels += o.float_channels;
  general_channels += o.general_channels;
  fixed_channels += o.fixed_channels;
  normalized_channels += o.normalized_channels;
  shared_length_channels += o.shared_length_channels;
}

Status EncodeClip(const Clip& clip, const CodecOptions& options, std::vector<uint8_t>* blob,
                  CodecStats* stats, std::span<const uint8_t> lead,
                  std::span<const ValueDecimal> decimals, std::vector<uint64_t>* carried) {
  if (Status s = clip.Validate(); !s.ok()) return s;
  ChannelLinks links = ChannelLinks::FromSkeleton(clip.skeleton);
  links.lead.assign(lead.begin(), lead.end());
  return EncodeClipValues(clip.values, static_cast<uint32_t>(clip.frame_count), links, options,
                          blob, stats, decimals, carried);
}

}  // namespace mocapdb::runtime
