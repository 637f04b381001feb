// The geometry pass on a chosen instruction set, and the comparison of two
// passes of one scene bit for bit: shared by tests/stimuli/geometry_test.cc
// and tests/fuzz/obj_fuzzer.cc (the vector code against the scalar code,
// docs/PERFORMANCE.md "Geometry at kernel speed"). Header-only: the fuzz
// targets link no test library.
#ifndef RELIEF_TESTS_STIMULI_GBUFFER_COMPARE_H_
#define RELIEF_TESTS_STIMULI_GBUFFER_COMPARE_H_

#include <cstring>
#include <memory>
#include <string>

#include "relief/stimuli/mesh.h"
#include "relief/stimuli/scene.h"
#include "stimuli/internal/geometry.h"
#include "stimuli/internal/kernels.h"

namespace relief::testing {

/// BuildGBuffer of `scene` at its own size, for a texture of tw x th, with
/// `isa` active; the best instruction set is active again after.
inline std::shared_ptr<const stimuli::internal::GBuffer> BuildOn(
    stimuli::internal::Isa isa, const stimuli::SceneOptions& scene, int tw,
    int th, const stimuli::Mesh* mesh) {
  stimuli::internal::SetActiveIsa(isa);
  auto g = stimuli::internal::BuildGBuffer(scene, scene.width, scene.height, tw,
                                           th, mesh);
  stimuli::internal::SetActiveIsa(stimuli::internal::BestIsa());
  return g;
}

/// The first difference between a and b, or "" where they are the same:
/// the spans, every hit sample's texel and normal bits, and the coverage.
inline std::string GBufferDifference(const stimuli::internal::GBuffer& a,
                                     const stimuli::internal::GBuffer& b) {
  if (a.spans.size() != b.spans.size()) return "the number of spans";
  for (size_t k = 0; k < a.spans.size(); ++k) {
    const stimuli::internal::Span& s = a.spans[k];
    const stimuli::internal::Span& t = b.spans[k];
    if (s.row != t.row || s.x0 != t.x0 || s.count != t.count ||
        s.first != t.first) {
      return "span " + std::to_string(k);
    }
    for (size_t i = s.first; i < s.first + size_t(s.count); ++i) {
      if (a.texel[i] != b.texel[i])
        return "the texel of sample " + std::to_string(i);
      if (std::memcmp(&a.nx[i], &b.nx[i], 4) != 0 ||
          std::memcmp(&a.ny[i], &b.ny[i], 4) != 0 ||
          std::memcmp(&a.nz[i], &b.nz[i], 4) != 0) {
        return "the normal of sample " + std::to_string(i);
      }
    }
  }
  if (a.coverage->fraction() != b.coverage->fraction()) {
    return "the coverage fractions";
  }
  if (a.coverage->mask() != b.coverage->mask()) return "the coverage mask";
  if (a.coverage->object_pixels != b.coverage->object_pixels) {
    return "the object's pixel count";
  }
  return "";
}

}  // namespace relief::testing

#endif  // RELIEF_TESTS_STIMULI_GBUFFER_COMPARE_H_
