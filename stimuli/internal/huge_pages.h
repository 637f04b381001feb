// Large buffers that are about to be filled: asking the kernel for
// transparent huge pages before the first touch turns 512 page faults into
// one (a first render at 4096 x 4096 writes 150 MB of fresh memory).
#ifndef RELIEF_STIMULI_INTERNAL_HUGE_PAGES_H_
#define RELIEF_STIMULI_INTERNAL_HUGE_PAGES_H_

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace relief::stimuli::internal {

/// Makes room for n elements in `v` (its contents are kept) and, when that
/// allocates at least 4 MiB, advises huge pages for the whole 2 MiB pages
/// inside it. Advice only: an error changes nothing but the speed.
template <typename T>
void ReserveHuge(std::vector<T>* v, size_t n) {
  if (v->capacity() >= n) return;
  v->reserve(n);
  constexpr size_t kHuge = size_t{2} << 20;
  const size_t bytes = n * sizeof(T);
  if (bytes < 2 * kHuge) return;
  const uintptr_t begin = reinterpret_cast<uintptr_t>(v->data());
  const uintptr_t first = (begin + kHuge - 1) / kHuge * kHuge;
  const uintptr_t last = (begin + bytes) / kHuge * kHuge;
  if (last > first) {
    ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
  }
}

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_HUGE_PAGES_H_
