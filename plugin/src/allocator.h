#pragma once

#include <cstdint>

#include "mocapdb/mocapdb.h"

namespace mocapdb::plugin {

// Replaces the allocator; refused (false) while any allocation made through the old one lives.
bool SetAllocator(const mocapdb_allocator& allocator);
int64_t LiveAllocations();

}  // namespace mocapdb::plugin
