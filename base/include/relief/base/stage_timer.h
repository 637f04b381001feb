// Stage timings for performance work (docs/PERFORMANCE.md, "Whole jobs").
//
// With the environment variable RELIEF_TIMING set to anything but "" or
// "0", a process that links this library prints, when it exits, one line
// per stage to stderr:
//
//   relief-timing <TAB> STAGE <TAB> CALLS <TAB> WALL_MS <TAB> CPU_MS
//
// WALL_MS is the wall time spent inside the stage, summed over its calls
// (concurrent calls, as in `relief stimuli`, each count); CPU_MS is the
// process's CPU time (every thread) over the same intervals, meaningful
// where a stage runs alone. Two more lines: `startup` (CPU_MS: the CPU time
// the process used before its static initialisation, mostly the dynamic
// loader; WALL_MS "-", not measured) and `total` (from then to the report).
// Without the variable a stage costs one branch.
#ifndef RELIEF_BASE_STAGE_TIMER_H_
#define RELIEF_BASE_STAGE_TIMER_H_

#include <cstdint>

namespace relief {

/// True when RELIEF_TIMING asks for stage timings.
bool StageTimingEnabled();

/// Adds the time from construction to destruction to the stage `name`
/// (a string literal: stages are told apart by their text; at most 32).
class ScopedStage {
 public:
  explicit ScopedStage(const char* name);
  ~ScopedStage();
  ScopedStage(const ScopedStage&) = delete;
  ScopedStage& operator=(const ScopedStage&) = delete;

 private:
  const char* name_ = nullptr;  // null when timing is off
  int64_t wall_ns_ = 0;
  int64_t cpu_ns_ = 0;
};

}  // namespace relief

#endif  // RELIEF_BASE_STAGE_TIMER_H_
