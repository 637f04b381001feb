#include "relief/base/stage_timer.h"

#include <time.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>

namespace relief {

namespace {

int64_t Nanoseconds(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return int64_t{ts.tv_sec} * 1000000000 + ts.tv_nsec;
}

struct Stage {
  std::atomic<const char*> name{nullptr};
  std::atomic<int64_t> calls{0}, wall_ns{0}, cpu_ns{0};
};

// The stages in order of first use, and the report at exit. Constructed
// during static initialisation, which is when start-up ends.
class Registry {
 public:
  Registry()
      : enabled_([] {
          const char* v = std::getenv("RELIEF_TIMING");
          return v && *v && std::strcmp(v, "0") != 0;
        }()),
        startup_cpu_ns_(Nanoseconds(CLOCK_PROCESS_CPUTIME_ID)),
        origin_wall_ns_(Nanoseconds(CLOCK_MONOTONIC)) {}

  ~Registry() {
    if (!enabled_) return;
    const int64_t wall = Nanoseconds(CLOCK_MONOTONIC) - origin_wall_ns_;
    const int64_t cpu = Nanoseconds(CLOCK_PROCESS_CPUTIME_ID) - startup_cpu_ns_;
    std::fprintf(stderr, "relief-timing\tstartup\t1\t-\t%.3f\n",
                 startup_cpu_ns_ * 1e-6);
    for (const Stage& s : stages_) {
      const char* name = s.name.load();
      if (!name) break;
      std::fprintf(stderr, "relief-timing\t%s\t%lld\t%.3f\t%.3f\n", name,
                   static_cast<long long>(s.calls.load()), s.wall_ns * 1e-6,
                   s.cpu_ns * 1e-6);
    }
    std::fprintf(stderr, "relief-timing\ttotal\t1\t%.3f\t%.3f\n", wall * 1e-6,
                 cpu * 1e-6);
  }

  bool enabled() const { return enabled_; }

  Stage* Find(const char* name) {
    for (Stage& s : stages_) {
      const char* n = s.name.load(std::memory_order_acquire);
      if (!n) break;
      if (n == name || std::strcmp(n, name) == 0) return &s;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    for (Stage& s : stages_) {
      const char* n = s.name.load();
      if (!n) {
        s.name.store(name, std::memory_order_release);
        return &s;
      }
      if (n == name || std::strcmp(n, name) == 0) return &s;
    }
    return nullptr;  // more than 32 stages: not timed
  }

 private:
  const bool enabled_;
  const int64_t startup_cpu_ns_;
  const int64_t origin_wall_ns_;
  std::mutex mutex_;
  std::array<Stage, 32> stages_;
};

Registry registry;

}  // namespace

bool StageTimingEnabled() { return registry.enabled(); }

ScopedStage::ScopedStage(const char* name) {
  if (!registry.enabled()) return;
  name_ = name;
  wall_ns_ = Nanoseconds(CLOCK_MONOTONIC);
  cpu_ns_ = Nanoseconds(CLOCK_PROCESS_CPUTIME_ID);
}

ScopedStage::~ScopedStage() {
  if (!name_) return;
  Stage* s = registry.Find(name_);
  if (!s) return;
  s->calls += 1;
  s->wall_ns += Nanoseconds(CLOCK_MONOTONIC) - wall_ns_;
  s->cpu_ns += Nanoseconds(CLOCK_PROCESS_CPUTIME_ID) - cpu_ns_;
}

}  // namespace relief
