// Long takes made from short clips, for benchmarks and tests of search on long clips: studio
// libraries often hold minutes-long takes, where a short query matches a part of each.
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

}  // namespace mocapdb::baker
