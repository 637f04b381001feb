#include "relief/stimuli_gl/timer.h"

#include <epoxy/gl.h>

#include <algorithm>
#include <vector>

#include "internal/gl_objects.h"

namespace relief::stimuli::gl {

struct GpuTimer::Impl {
  std::vector<internal::GlQuery> queries;
  std::vector<bool> pending;
  int next = 0;         // the query Begin uses next
  int last_ended = -1;  // the query End ended last
  bool active = false;

  double Collect(int i) {
    GLuint64 ns = 0;
    glGetQueryObjectui64v(queries[i].get(), GL_QUERY_RESULT, &ns);
    pending[i] = false;
    return double(ns) * 1e-9;
  }
};

GpuTimer::GpuTimer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

GpuTimer::~GpuTimer() {
  if (impl_->active) glEndQuery(GL_TIME_ELAPSED);
}

std::unique_ptr<GpuTimer> GpuTimer::Create(int depth, std::string* error) {
  auto impl = std::make_unique<Impl>();
  for (int i = 0; i < std::max(depth, 1); ++i) {
    impl->queries.push_back(internal::MakeQuery());
    impl->pending.push_back(false);
  }
  GLint bits = 0;
  glGetQueryiv(GL_TIME_ELAPSED, GL_QUERY_COUNTER_BITS, &bits);
  if (!internal::CheckGlError("creating timer queries", error)) return nullptr;
  if (bits == 0) {
    *error = "the GL's timer queries have 0 bits";
    return nullptr;
  }
  return std::unique_ptr<GpuTimer>(new GpuTimer(std::move(impl)));
}

void GpuTimer::Begin() {
  Impl& m = *impl_;
  if (m.pending[m.next]) m.Collect(m.next);  // the ring is full: drop it
  glBeginQuery(GL_TIME_ELAPSED, m.queries[m.next].get());
  m.active = true;
}

void GpuTimer::End() {
  Impl& m = *impl_;
  if (!m.active) return;
  glEndQuery(GL_TIME_ELAPSED);
  m.active = false;
  m.pending[m.next] = true;
  m.last_ended = m.next;
  m.next = (m.next + 1) % int(m.queries.size());
}

std::optional<double> GpuTimer::Poll() {
  Impl& m = *impl_;
  std::optional<double> newest;
  // Oldest first, so that the newest finished one is returned.
  const int n = int(m.queries.size());
  for (int k = 0; k < n; ++k) {
    const int i = (m.next + k) % n;
    if (!m.pending[i]) continue;
    GLint available = 0;
    glGetQueryObjectiv(m.queries[i].get(), GL_QUERY_RESULT_AVAILABLE,
                       &available);
    if (!available) break;  // later ones cannot have finished first
    newest = m.Collect(i);
  }
  return newest;
}

double GpuTimer::Wait() {
  Impl& m = *impl_;
  if (m.last_ended < 0 || !m.pending[m.last_ended]) return 0.0;
  return m.Collect(m.last_ended);
}

}  // namespace relief::stimuli::gl
