#include "mocapdb/runtime/database_format.h"

#include <algorithm>

#include "mocapdb/runtime/database.h"

namespace mocapdb::runtime::dbformat {

void WriteParameters(ByteWriter& w, const DatabaseParameters& p) {
  w.Put<double>(p.acc_threshold);
  w.Put<double>(p.join_threshold);
  w.Put<double>(p.simplify_ratio);
  w.Put<uint8_t>(static_cast<uint8_t>(p.codec.mode));
  w.Put<uint16_t>(static_cast<uint16_t>(p.codec.cluster_frames));
  w.Put<uint16_t>(static_cast<uint16_t>(p.codec.restart_clusters));
}

bool ReadParameters(ByteReader& r, DatabaseParameters* p) {
  p->acc_threshold = r.Get<double>();
  p->join_threshold = r.Get<double>();
  p->simplify_ratio = r.Get<double>();
  p->codec.mode = static_cast<CodecMode>(r.Get<uint8_t>());
  p->codec.cluster_frames = r.Get<uint16_t>();
  p->codec.restart_clusters = r.Get<uint16_t>();
  // Thresholds and the ratio are fractions; anything else (NaN included) is damage.
  const auto fraction = [](double v) { return v >= 0.0 && v <= 1.0; };
  return r.ok() && fraction(p->acc_threshold) && fraction(p->join_threshold) &&
         fraction(p->simplify_ratio) && uint8_t(p->codec.mode) <= uint8_t(CodecMode::kPaper) &&
         p->codec.sizes_valid();
}

void WriteSkeleton(ByteWriter& w, const Skeleton& s) {
  w.Put<uint32_t>(static_cast<uint32_t>(s.joint_count()));
  for (int j = 0; j < s.joint_count(); ++j) {
    w.PutString(s.joint_names[j]);
    w.Put<int32_t>(s.parents[j]);
    w.Put<uint8_t>(s.joint_flags[j]);
    w.PutFloats({s.rest_translations[j].data(), 3});
    w.PutFloats({s.rest_rotations[j].coeffs().data(), 4});  // x, y, z, w
    w.PutFloats({s.rest_scales[j].data(), 3});
    const auto channels = s.joint_channels(j);
    w.Put<uint8_t>(static_cast<uint8_t>(channels.size()));
    for (ChannelType t : channels) w.Put<uint8_t>(static_cast<uint8_t>(t));
  }
}

bool ReadSkeleton(ByteReader& r, Skeleton* s) {
  *s = Skeleton();
  const uint32_t joints = r.Get<uint32_t>();
  if (!r.ok() || joints > kMaxSkeletonJoints) return false;
  std::vector<float> t, q, sc;
  for (uint32_t j = 0; j < joints && r.ok(); ++j) {
    std::string name = r.GetString();
    const int32_t parent = r.Get<int32_t>();
    const uint8_t flags = r.Get<uint8_t>();
    if (!r.GetFloats(3, &t) || !r.GetFloats(4, &q) || !r.GetFloats(3, &sc)) return false;
    const uint8_t count = r.Get<uint8_t>();
    std::vector<ChannelType> channels;
    for (uint8_t k = 0; k < count; ++k) {
      const uint8_t type = r.Get<uint8_t>();
      if (type >= static_cast<uint8_t>(ChannelType::kCount)) return false;
      channels.push_back(static_cast<ChannelType>(type));
    }
    s->AddJoint(std::move(name), parent, Eigen::Vector3f(t[0], t[1], t[2]), channels, flags);
    s->rest_rotations.back() = Eigen::Quaternionf(q[3], q[0], q[1], q[2]);
    s->rest_scales.back() = Eigen::Vector3f(sc[0], sc[1], sc[2]);
  }
  return r.ok() && s->Validate().ok();
}

void WriteFeatureJoints(ByteWriter& w, const FeatureJoints& f) {
  for (int e : f.effectors) w.Put<int32_t>(f.indexed() ? e : -1);
  w.Put<int32_t>(f.indexed() ? f.root : -1);
  w.Put<int32_t>(f.indexed() ? f.left_hip : -1);
  w.Put<int32_t>(f.indexed() ? f.right_hip : -1);
  w.Put<uint8_t>(uint8_t(f.up));
  w.Put<float>(f.indexed() ? f.leg_length : 0.0f);
}

bool ReadFeatureJoints(ByteReader& r, int joint_count, uint16_t version, FeatureJoints* f) {
  for (int& e : f->effectors) e = r.Get<int32_t>();
  f->root = r.Get<int32_t>();
  f->left_hip = r.Get<int32_t>();
  f->right_hip = r.Get<int32_t>();
  f->up = UpAxis::kPosY;
  if (version >= 3) {
    const uint8_t up = r.Get<uint8_t>();
    if (up >= kUpAxisCount) return false;
    f->up = UpAxis(up);
  }
  f->leg_length = 1.0f;
  if (version >= 4) f->leg_length = r.Get<float>();
  // Version 5: no feature joints at all, exactly as WriteFeatureJoints writes it.
  const auto none = [&](int j) { return j == -1; };
  if (version >= 5 && std::all_of(f->effectors.begin(), f->effectors.end(), none) &&
      none(f->root) && none(f->left_hip) && none(f->right_hip)) {
    return r.ok() && f->leg_length == 0.0f;
  }
  if (version >= 4 && !ValidLegLength(f->leg_length)) return false;  // RestLegLength gives no other
  return r.ok() && f->fits(joint_count);
}

void WriteClip(ByteWriter& w, const DatabaseClip& c) {
  w.PutString(c.name);
  w.PutString(c.source_path);
  w.Put<uint32_t>(static_cast<uint32_t>(c.labels.size()));
  for (const Label& l : c.labels) {
    w.PutString(l.key);
    w.PutString(l.value);
  }
  w.Put<uint32_t>(c.skeleton);
  w.Put<uint32_t>(c.frame_count);
  w.Put<double>(c.frame_time);
  w.Put<uint8_t>(c.source_format);
  w.Put<uint32_t>(c.group);
  w.Put<uint64_t>(c.original_bytes);
  w.Put<uint64_t>(c.data_offset);
  w.Put<uint64_t>(c.data_size);
  w.Put<uint64_t>(c.data_hash);
  w.Put<uint32_t>(c.format_template);
  w.Put<uint64_t>(c.record_offset);
  w.Put<uint64_t>(c.record_size);
  w.Put<uint64_t>(c.record_hash);
}

bool ReadClip(ByteReader& r, DatabaseClip* c) {
  c->name = r.GetString();
  c->source_path = r.GetString();
  const uint32_t labels = r.Get<uint32_t>();
  if (!r.ok() || labels > r.remaining() / 8) return false;
  c->labels.clear();
  for (uint32_t i = 0; i < labels; ++i) {
    Label l;
    l.key = r.GetString();
    l.value = r.GetString();
    c->labels.push_back(std::move(l));
  }
  c->skeleton = r.Get<uint32_t>();
  c->frame_count = r.Get<uint32_t>();
  c->frame_time = r.Get<double>();
  c->source_format = r.Get<uint8_t>();
  c->group = r.Get<uint32_t>();
  c->original_bytes = r.Get<uint64_t>();
  c->data_offset = r.Get<uint64_t>();
  c->data_size = r.Get<uint64_t>();
  c->data_hash = r.Get<uint64_t>();
  c->format_template = r.Get<uint32_t>();
  c->record_offset = r.Get<uint64_t>();
  c->record_size = r.Get<uint64_t>();
  c->record_hash = r.Get<uint64_t>();
  return r.ok() && !c->name.empty();
}

void WriteIndex(ByteWriter& w, const MotionIndex& m) {
  w.Put<uint8_t>(static_cast<uint8_t>(m.length()));
  w.PutFloats(m.eigenvalues);
  w.PutFloats(m.eigenvectors);
}

bool ReadIndex(ByteReader& r, MotionIndex* m) {
  const uint8_t length = r.Get<uint8_t>();
  if (!r.ok() || length > kFeatureDims) return false;
  return r.GetFloats(length, &m->eigenvalues) &&
         r.GetFloats(size_t(length) * kFeatureDims, &m->eigenvectors) && IsFinite(*m);
}

void WriteGroup(ByteWriter& w, const DatabaseGroup& g) {
  WriteIndex(w, g.center);
  w.Put<uint32_t>(static_cast<uint32_t>(g.members.size()));
  for (uint32_t m : g.members) w.Put<uint32_t>(m);
}

bool ReadGroup(ByteReader& r, uint32_t clip_count, DatabaseGroup* g) {
  if (!ReadIndex(r, &g->center)) return false;
  const uint32_t members = r.Get<uint32_t>();
  if (!r.ok() || members > clip_count) return false;
  g->members.resize(members);
  for (uint32_t& m : g->members) {
    m = r.Get<uint32_t>();
    if (m >= clip_count) return false;
  }
  return r.ok();
}

}  // namespace mocapdb::runtime::dbformat
