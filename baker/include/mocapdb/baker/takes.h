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

// The BVH clips of `inputs` at `multiple` times their frame rate, each channel linearly between
// two frames (angles too, also across +-180: a benchmark's stand-in for a capture at that rate),
// written to `dir` under their own file names with a fresh format. Other files are skipped.
runtime::Status WriteFasterClips(const std::vector<std::string>& inputs, int multiple,
                                 const std::string& dir, size_t* written);

}  // namespace mocapdb::baker
