// GPU time of GL work through timer queries (GL_TIME_ELAPSED, core since
// 3.3): the time the GL took to execute the commands between Begin and End,
// independent of the CPU and of vsync.
#ifndef RELIEF_STIMULI_GL_TIMER_H_
#define RELIEF_STIMULI_GL_TIMER_H_

#include <memory>
#include <optional>
#include <string>

namespace relief::stimuli::gl {

/// A ring of timer queries, so that results can be read a few frames
/// later without stalling. Needs its context current for every call.
class GpuTimer {
 public:
  /// `depth` queries in flight at most (>= 1). Returns nullptr and `error`
  /// if the GL cannot make queries.
  static std::unique_ptr<GpuTimer> Create(int depth, std::string* error);
  ~GpuTimer();
  GpuTimer(const GpuTimer&) = delete;
  GpuTimer& operator=(const GpuTimer&) = delete;

  /// Starts timing (no other GL_TIME_ELAPSED query may be active). When
  /// every query of the ring is still pending, waits for the oldest.
  void Begin();
  /// Ends the interval started by Begin.
  void End();
  /// The newest finished interval, in seconds, without waiting; nullopt
  /// when none has finished since the last call.
  std::optional<double> Poll();
  /// Waits for the interval last ended and returns it, in seconds.
  double Wait();

 private:
  struct Impl;
  explicit GpuTimer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace relief::stimuli::gl

#endif  // RELIEF_STIMULI_GL_TIMER_H_
