// Asking the memory for what a popped cell's updates will read, all at once.
//
// A popped cell's updates read the cells around it in seven rows; fetched one by one as the
// updates need them, each row's first read waits for memory.  Prefetching them together lets
// those reads overlap.  A hint only: nothing read or written changes.
#pragma once

#include <cstdint>

namespace anisonav::eikonal {

inline constexpr int64_t kCacheLine = 64;

// One line.  GCC drops __builtin_prefetch from loops it can prove do nothing else, so on
// x86-64 the instruction is written out.
inline void prefetch_line(const char* p) {
#if defined(__x86_64__) && defined(__GNUC__)
    asm volatile("prefetcht0 %0" : : "m"(*p));
#elif defined(__GNUC__)
    __builtin_prefetch(p);
#else
    (void)p;
#endif
}

inline void prefetch_span(const void* begin, const void* end) {
    const char* p = static_cast<const char*>(begin);
    const char* last = static_cast<const char*>(end);
    for (; p < last; p += kCacheLine) prefetch_line(p);
    prefetch_line(last - 1);
}

template <class T>
void prefetch_cells(const T* row, int64_t first, int64_t last) {
    prefetch_span(row + first, row + last + 1);
}

}  // namespace anisonav::eikonal
