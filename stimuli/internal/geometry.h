// The geometry pass of the CPU renderer: which samples of the image see the
// object, their unit normals (world space) and their texels. It depends on
// the scene's geometry, camera and mapping only (not on the light, mode or
// background), so it is built once per such scene and reused.
#ifndef RELIEF_STIMULI_INTERNAL_GEOMETRY_H_
#define RELIEF_STIMULI_INTERNAL_GEOMETRY_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "relief/stimuli/mesh.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/scene.h"

namespace relief::stimuli::internal {

/// A run of consecutive object samples in one row of the sample grid.
struct Span {
  int row = 0;
  int x0 = 0;
  int count = 0;
  size_t first = 0;  // index of its first sample in the GBuffer arrays
};

struct GBuffer {
  int width = 0;   // sample grid: output width x supersample
  int height = 0;  // output height x supersample
  std::vector<Span> spans;
  // One entry per object sample, in span order (structure of arrays).
  std::vector<float> nx, ny, nz;
  std::vector<uint32_t> texel;  // row-major texel index, wrapped
  size_t samples() const { return texel.size(); }
  /// Per output pixel (width / supersample x height / supersample).
  std::shared_ptr<const PixelCoverage> coverage;
};

/// The geometry fields of `scene` that a GBuffer depends on, as a key.
std::string GeometryKey(const SceneOptions& scene, int width, int height,
                        int texture_width, int texture_height);

/// Builds the sample grid of `scene` at width x height output pixels
/// (times scene.supersample) for a texture of the given size. `mesh` is
/// required for ObjectKind::kMesh. Parallel over rows.
std::shared_ptr<const GBuffer> BuildGBuffer(const SceneOptions& scene,
                                            int width, int height,
                                            int texture_width,
                                            int texture_height,
                                            const Mesh* mesh);

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_GEOMETRY_H_
