// Counting heap allocations in a test executable: malloc and its kin are interposed (forwarded
// to glibc's __libc_* entry points) and counted while g_counting is on; with g_keep_sites on, the
// call stacks of the first allocations counted are kept too (allocation_site_in tells whose
// they are; the executable must export its symbols, ENABLE_EXPORTS). Include in exactly one
// source file of an executable. Sanitizer builds interpose malloc themselves: there nothing is
// interposed and SLUICE_COUNT_MALLOC is 0 (a test then only runs what it would count).
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdio>
#include <string>
#include <string_view>

#include <dlfcn.h>
#include <execinfo.h>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SLUICE_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define SLUICE_COUNT_MALLOC 0
#endif
#endif
#ifndef SLUICE_COUNT_MALLOC
#define SLUICE_COUNT_MALLOC 1
#endif

namespace sluice::testing {

/// The innermost frames of one allocation's call stack.
struct AllocationSite {
  std::array<void*, 12> frame{};
  int frames = 0;
};

inline std::atomic<long> g_allocations{0};
inline std::atomic<bool> g_counting{false};
inline std::atomic<bool> g_keep_sites{false};
inline std::array<AllocationSite, 4096> g_sites;   // of the allocations numbered 0, 1, ... since g_allocations = 0

inline void count_allocation() {
  if (!g_counting.load(std::memory_order_relaxed)) return;
  const long k = g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (g_keep_sites.load(std::memory_order_relaxed) && k < static_cast<long>(g_sites.size())) {
    // backtrace() allocates on its first call only: call it once before counting.
    static thread_local bool inside = false;
    if (inside) return;
    inside = true;
    AllocationSite& s = g_sites[static_cast<std::size_t>(k)];
    s.frames = backtrace(s.frame.data(), static_cast<int>(s.frame.size()));
    inside = false;
  }
}

/// A site's frames, one a line: the exported (mangled) name ("?" where unknown) and the address
/// relative to its module (what addr2line takes).
inline std::string allocation_site_names(const AllocationSite& s) {
  std::string out;
  for (int f = 0; f < s.frames; ++f) {
    const void* a = s.frame[static_cast<std::size_t>(f)];
    Dl_info info{};
    const bool found = dladdr(a, &info) != 0;
    char at[32];
    std::snprintf(at, sizeof at, " +0x%zx",
                  found ? static_cast<std::size_t>(static_cast<const char*>(a) - static_cast<const char*>(info.dli_fbase)) : 0);
    out.append("  ").append(found && info.dli_sname ? info.dli_sname : "?").append(at).push_back('\n');
  }
  return out;
}

/// Whether one of a site's frames lies in a function whose exported (mangled) name contains `what`.
inline bool allocation_site_in(const AllocationSite& s, std::string_view what) {
  for (int f = 0; f < s.frames; ++f) {
    Dl_info info{};
    if (dladdr(s.frame[static_cast<std::size_t>(f)], &info) != 0 && info.dli_sname != nullptr &&
        std::string_view(info.dli_sname).find(what) != std::string_view::npos)
      return true;
  }
  return false;
}

}  // namespace sluice::testing

#if SLUICE_COUNT_MALLOC
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void* malloc(std::size_t n) {
  sluice::testing::count_allocation();
  return __libc_malloc(n);
}
void* calloc(std::size_t m, std::size_t n) {
  sluice::testing::count_allocation();
  return __libc_calloc(m, n);
}
void* realloc(void* p, std::size_t n) {
  sluice::testing::count_allocation();
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  sluice::testing::count_allocation();
  return __libc_memalign(a, n);
}
int posix_memalign(void** p, std::size_t a, std::size_t n) {
  sluice::testing::count_allocation();
  *p = __libc_memalign(a, n);
  return *p ? 0 : 12;   // ENOMEM
}
}
#endif
