// How many threads the parallel work of one call may use: the `threads`
// option of the renderer, the reference and the normal-map generator.
#ifndef RELIEF_STIMULI_INTERNAL_THREADS_H_
#define RELIEF_STIMULI_INTERNAL_THREADS_H_

#include <tbb/task_arena.h>

namespace relief::stimuli::internal {

/// Runs f() with its oneTBB work on at most `threads` threads (1: the
/// calling thread alone), or in the caller's arena where threads is 0.
template <typename F>
void RunWithThreads(int threads, F&& f) {
  if (threads > 0) {
    tbb::task_arena arena(threads);
    arena.execute(f);
  } else {
    f();
  }
}

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_THREADS_H_
