// Synthetic sets for benchmarks and tests: long takes made from short clips (studio libraries
// often hold minutes-long takes, where a short query matches a part of each), and clips at a
// higher frame rate (many studios capture at 120 Hz).
#pragma once

#include <string>
#include <vector>

#include "mocapdb/runtime/status.h"

namespace mocapdb::baker {

// The BVH clips of `inputs` (files or folders, in the order FindMotionFiles gives) joined
// `per_take` at a time into takes of one skeleton and frame time each (the frames one after the
// other; a take is closed when it holds `per_take` clips, the rest when the inputs end), written
// to `dir` as take_0000.bvh, ... with a fresh format (MakeBvhFormat). Other files are skipped.
runtime::Status WriteJoinedTakes(const std::vector<std::string>& inputs, int per_take,
                                 const std::string& dir, size_t* written);

// The BVH clips of `inputs` at `multiple` times their frame rate (a benchmark's stand-in for a
// capture at that rate), written to `dir` under their own file names with a fresh format; the
// source frames are kept bit for bit, between them translations go linearly and each joint's
// rotation by slerp, written as the Euler angles nearest the shorter arc of each channel (so a
// channel may leave +-180). Other files are skipped.
runtime::Status WriteFasterClips(const std::vector<std::string>& inputs, int multiple,
                                 const std::string& dir, size_t* written);

}  // namespace mocapdb::baker
