/* The plugin's ABI, pinned: the size, alignment and field offsets of every public struct and the
 * slot of every function in mocapdb_api, for 64-bit hosts (what engines load). A binary built
 * against an earlier 0.x header keeps working only while these hold: a new field or function goes
 * at the end of a struct that callers size (struct_size) or that the library hands out
 * (mocapdb_api), which changes that struct's size line and adds a line here; no offset ever
 * changes (that would be a new major version). Checked when this file compiles; the test that
 * runs it only says so. */
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "mocapdb/mocapdb.h"

#define PIN_SIZE(T, size, align) \
  _Static_assert(sizeof(T) == (size) && _Alignof(T) == (align), #T ": size or alignment changed")
#define PIN(T, field, offset) _Static_assert(offsetof(T, field) == (offset), #T "." #field " moved")

#if UINTPTR_MAX == UINT64_MAX

PIN_SIZE(mocapdb_allocator, 24, 8);
PIN(mocapdb_allocator, alloc, 0);
PIN(mocapdb_allocator, free, 8);
PIN(mocapdb_allocator, user, 16);

PIN_SIZE(mocapdb_open_options, 8, 8);
PIN(mocapdb_open_options, cache_bytes, 0);

PIN_SIZE(mocapdb_reader, 32, 8);
PIN(mocapdb_reader, size, 0);
PIN(mocapdb_reader, read, 8);
PIN(mocapdb_reader, release, 16);
PIN(mocapdb_reader, user, 24);

PIN_SIZE(mocapdb_label, 16, 8);
PIN(mocapdb_label, key, 0);
PIN(mocapdb_label, value, 8);

PIN_SIZE(mocapdb_clip_info, 48, 8);
PIN(mocapdb_clip_info, name, 0);
PIN(mocapdb_clip_info, skeleton, 8);
PIN(mocapdb_clip_info, frame_count, 12);
PIN(mocapdb_clip_info, frame_time, 16);
PIN(mocapdb_clip_info, duration, 24);
PIN(mocapdb_clip_info, label_count, 32);
PIN(mocapdb_clip_info, labels, 40);

PIN_SIZE(mocapdb_joint_info, 40, 8);
PIN(mocapdb_joint_info, name, 0);
PIN(mocapdb_joint_info, parent, 8);
PIN(mocapdb_joint_info, rest_translation, 12);
PIN(mocapdb_joint_info, rest_rotation, 24);

PIN_SIZE(mocapdb_feature_joints, 40, 4);
PIN(mocapdb_feature_joints, joints, 0);
PIN(mocapdb_feature_joints, up_axis, 32);
PIN(mocapdb_feature_joints, leg_length, 36);

PIN_SIZE(mocapdb_transform, 28, 4);
PIN(mocapdb_transform, translation, 0);
PIN(mocapdb_transform, rotation, 12);

PIN_SIZE(mocapdb_root_motion, 12, 4);
PIN(mocapdb_root_motion, forward, 0);
PIN(mocapdb_root_motion, left, 4);
PIN(mocapdb_root_motion, turn, 8);

PIN_SIZE(mocapdb_search_options, 96, 8);
PIN(mocapdb_search_options, struct_size, 0);
PIN(mocapdb_search_options, method, 4);
PIN(mocapdb_search_options, group_threshold, 8);
PIN(mocapdb_search_options, clip_threshold, 16);
PIN(mocapdb_search_options, top_k, 24);
PIN(mocapdb_search_options, band, 32);
PIN(mocapdb_search_options, exclude_clip, 40);
PIN(mocapdb_search_options, reserved, 44);
PIN(mocapdb_search_options, max_candidates, 48);
PIN(mocapdb_search_options, dtw_step, 52);
PIN(mocapdb_search_options, flags, 56);
PIN(mocapdb_search_options, max_cost, 64);
PIN(mocapdb_search_options, cost_factor, 72);
PIN(mocapdb_search_options, eligible, 80);
PIN(mocapdb_search_options, eligible_count, 88);

PIN_SIZE(mocapdb_search_hit, 32, 8);
PIN(mocapdb_search_hit, clip, 0);
PIN(mocapdb_search_hit, score, 8);
PIN(mocapdb_search_hit, dtw, 16);
PIN(mocapdb_search_hit, start_frame, 24);
PIN(mocapdb_search_hit, end_frame, 28);

PIN_SIZE(mocapdb_search_stats, 56, 8);
PIN(mocapdb_search_stats, group_filter_ms, 0);
PIN(mocapdb_search_stats, clip_filter_ms, 8);
PIN(mocapdb_search_stats, decode_ms, 16);
PIN(mocapdb_search_stats, dtw_ms, 24);
PIN(mocapdb_search_stats, total_ms, 32);
PIN(mocapdb_search_stats, groups, 40);
PIN(mocapdb_search_stats, groups_passed, 44);
PIN(mocapdb_search_stats, clips_passed, 48);
PIN(mocapdb_search_stats, clips_matched, 52);

PIN_SIZE(mocapdb_search_details, 88, 8);
PIN(mocapdb_search_details, struct_size, 0);
PIN(mocapdb_search_details, groups, 4);
PIN(mocapdb_search_details, groups_passed, 8);
PIN(mocapdb_search_details, clips_scored, 12);
PIN(mocapdb_search_details, clips_passed, 16);
PIN(mocapdb_search_details, clips_matched, 20);
PIN(mocapdb_search_details, clips_bounded, 24);
PIN(mocapdb_search_details, clips_partial, 28);
PIN(mocapdb_search_details, group_filter_ms, 32);
PIN(mocapdb_search_details, clip_filter_ms, 40);
PIN(mocapdb_search_details, bounds_ms, 48);
PIN(mocapdb_search_details, decode_ms, 56);
PIN(mocapdb_search_details, features_ms, 64);
PIN(mocapdb_search_details, dtw_ms, 72);
PIN(mocapdb_search_details, total_ms, 80);

PIN_SIZE(mocapdb_matcher_options, 144, 8);
PIN(mocapdb_matcher_options, struct_size, 0);
PIN(mocapdb_matcher_options, skeleton, 4);
PIN(mocapdb_matcher_options, window_seconds, 8);
PIN(mocapdb_matcher_options, interval_frames, 16);
PIN(mocapdb_matcher_options, use_worker, 20);
PIN(mocapdb_matcher_options, current_clip_bias, 24);
PIN(mocapdb_matcher_options, label_key, 32);
PIN(mocapdb_matcher_options, label_value, 40);
PIN(mocapdb_matcher_options, search, 48);

PIN_SIZE(mocapdb_match, 40, 8);
PIN(mocapdb_match, found, 0);
PIN(mocapdb_match, clip, 4);
PIN(mocapdb_match, frame, 8);
PIN(mocapdb_match, cost, 16);
PIN(mocapdb_match, search_ms, 24);
PIN(mocapdb_match, sequence, 32);

PIN_SIZE(mocapdb_database_stats, 96, 8);
PIN(mocapdb_database_stats, struct_size, 0);
PIN(mocapdb_database_stats, reserved, 4);
PIN(mocapdb_database_stats, reads, 8);
PIN(mocapdb_database_stats, bytes_read, 16);
PIN(mocapdb_database_stats, decodes, 24);
PIN(mocapdb_database_stats, values_decoded, 32);
PIN(mocapdb_database_stats, cache_hits, 40);
PIN(mocapdb_database_stats, evictions, 48);
PIN(mocapdb_database_stats, cache_bytes, 56);
PIN(mocapdb_database_stats, cache_entries, 64);
PIN(mocapdb_database_stats, cache_budget, 72);
PIN(mocapdb_database_stats, feature_bytes, 80);
PIN(mocapdb_database_stats, scratch_bytes, 88);

PIN_SIZE(mocapdb_api, 320, 8);
PIN(mocapdb_api, version, 0);
PIN(mocapdb_api, version_fn, 8);
PIN(mocapdb_api, last_error, 16);
PIN(mocapdb_api, set_allocator, 24);
PIN(mocapdb_api, default_search_options, 32);
PIN(mocapdb_api, default_matcher_options, 40);
PIN(mocapdb_api, open, 48);
PIN(mocapdb_api, close, 56);
PIN(mocapdb_api, clip_count, 64);
PIN(mocapdb_api, clip_info, 72);
PIN(mocapdb_api, find_clip, 80);
PIN(mocapdb_api, skeleton_count, 88);
PIN(mocapdb_api, joint_count, 96);
PIN(mocapdb_api, joint_info, 104);
PIN(mocapdb_api, sample_clip, 112);
PIN(mocapdb_api, prefetch, 120);
PIN(mocapdb_api, search_clip, 128);
PIN(mocapdb_api, search_file, 136);
PIN(mocapdb_api, search_poses, 144);
PIN(mocapdb_api, matcher_create, 152);
PIN(mocapdb_api, matcher_destroy, 160);
PIN(mocapdb_api, matcher_push_pose, 168);
PIN(mocapdb_api, matcher_set_current, 176);
PIN(mocapdb_api, matcher_lookup, 184);
PIN(mocapdb_api, matcher_request, 192);
PIN(mocapdb_api, matcher_result, 200);
PIN(mocapdb_api, feature_joints, 208);
PIN(mocapdb_api, matcher_push_points, 216);
PIN(mocapdb_api, open_memory, 224);
PIN(mocapdb_api, open_reader, 232);
PIN(mocapdb_api, get_stats, 240);
PIN(mocapdb_api, trim_cache, 248);
PIN(mocapdb_api, last_search_details, 256);
PIN(mocapdb_api, matcher_set_eligible, 264);
PIN(mocapdb_api, sample_root_motion, 272);
PIN(mocapdb_api, sample_clip_in_place, 280);
PIN(mocapdb_api, matcher_lookup_candidates, 288);
PIN(mocapdb_api, matcher_request_candidates, 296);
PIN(mocapdb_api, matcher_candidates, 304);
PIN(mocapdb_api, matcher_set_interval, 312);
#endif

int main(void) {
  printf("mocapdb %d.%d ABI: %s\n", MOCAPDB_VERSION_MAJOR, MOCAPDB_VERSION_MINOR,
         UINTPTR_MAX == UINT64_MAX ? "layouts as pinned" : "not pinned on this host (32-bit)");
  return 0;
}
