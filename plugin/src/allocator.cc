// Every C++ allocation inside the plugin goes through the engine's allocator: operator new and
// delete are replaced here. The library links libstdc++ statically and exports only mocapdb_
// symbols, so these replacements bind the plugin's own code (and its copy of libstdc++) and never
// the host's.

#include <atomic>
#include <cstdlib>
#include <new>

#include "allocator.h"

namespace mocapdb::plugin {

namespace {

void* DefaultAlloc(void*, size_t size, size_t alignment) {
  void* p = nullptr;
  if (posix_memalign(&p, alignment < sizeof(void*) ? sizeof(void*) : alignment,
                     size == 0 ? 1 : size) != 0) {
    return nullptr;
  }
  return p;
}
void DefaultFree(void*, void* p) { std::free(p); }

mocapdb_allocator g_allocator = {DefaultAlloc, DefaultFree, nullptr};
std::atomic<int64_t> g_live{0};

void* Allocate(size_t size, size_t alignment) {
  void* p = g_allocator.alloc(g_allocator.user, size, alignment);
  if (p == nullptr) throw std::bad_alloc();
  g_live.fetch_add(1, std::memory_order_relaxed);
  return p;
}

void Release(void* p) {
  if (p == nullptr) return;
  g_live.fetch_sub(1, std::memory_order_relaxed);
  g_allocator.free(g_allocator.user, p);
}

}  // namespace

bool SetAllocator(const mocapdb_allocator& allocator) {
  // Memory must go back to the allocator it came from: only while nothing is allocated.
  if (g_live.load() != 0) return false;
  g_allocator = allocator;
  return true;
}

int64_t LiveAllocations() { return g_live.load(); }

}  // namespace mocapdb::plugin

using mocapdb::plugin::Allocate;
using mocapdb::plugin::Release;

void* operator new(size_t size) { return Allocate(size, __STDCPP_DEFAULT_NEW_ALIGNMENT__); }
void* operator new[](size_t size) { return Allocate(size, __STDCPP_DEFAULT_NEW_ALIGNMENT__); }
void* operator new(size_t size, std::align_val_t a) { return Allocate(size, size_t(a)); }
void* operator new[](size_t size, std::align_val_t a) { return Allocate(size, size_t(a)); }
void* operator new(size_t size, const std::nothrow_t&) noexcept {
  try {
    return Allocate(size, __STDCPP_DEFAULT_NEW_ALIGNMENT__);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](size_t size, const std::nothrow_t& t) noexcept {
  return operator new(size, t);
}
void operator delete(void* p) noexcept { Release(p); }
void operator delete[](void* p) noexcept { Release(p); }
void operator delete(void* p, size_t) noexcept { Release(p); }
void operator delete[](void* p, size_t) noexcept { Release(p); }
void operator delete(void* p, std::align_val_t) noexcept { Release(p); }
void operator delete[](void* p, std::align_val_t) noexcept { Release(p); }
void operator delete(void* p, size_t, std::align_val_t) noexcept { Release(p); }
void operator delete[](void* p, size_t, std::align_val_t) noexcept { Release(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { Release(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { Release(p); }
