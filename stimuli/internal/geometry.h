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
  /// The plane contract (a plane facing an orthographic camera, the
  /// texture's size, orthographic mapping, scale 1, integer offsets, no
  /// rotation, no supersampling), held implicitly: no spans and no
  /// per-sample arrays. Every sample sees the plane with the unit normal
  /// `normal`, and sample (x, y) takes texel
  /// ((x + shift_x) mod width, (y + shift_y) mod height), the texel grid
  /// being the sample grid.
  bool identity = false;
  float normal[3] = {0.0f, 0.0f, 1.0f};
  int shift_x = 0, shift_y = 0;  // in [0, width), [0, height)
  /// Otherwise: the runs of object samples, in row order, and per sample
  /// of the grid (row-major, width x height; only the entries inside spans
  /// are meaningful) the unit world normal and the wrapped row-major texel
  /// index.
  std::vector<Span> spans;
  float* nx = nullptr;
  float* ny = nullptr;
  float* nz = nullptr;
  uint32_t* texel = nullptr;
  /// The one allocation the four arrays live in (2 MiB aligned, with
  /// transparent huge pages asked for: a first render's page faults are a
  /// large part of its geometry time otherwise).
  std::unique_ptr<void, void (*)(void*)> storage{nullptr, [](void*) {}};
  /// Per output pixel (width / supersample x height / supersample).
  std::shared_ptr<const PixelCoverage> coverage;
};

/// The geometry fields of `scene` that a GBuffer depends on, as a key.
std::string GeometryKey(const SceneOptions& scene, int width, int height,
                        int texture_width, int texture_height);

/// Builds the sample grid of `scene` at width x height output pixels
/// (times scene.supersample) for a texture of the given size. `mesh` is
/// required for ObjectKind::kMesh. The analytic objects are intersected in
/// parallel over rows (oneTBB, in the caller's arena), the arrays allocated
/// once at their final size; the plane contract builds no arrays at all.
std::shared_ptr<const GBuffer> BuildGBuffer(const SceneOptions& scene,
                                            int width, int height,
                                            int texture_width,
                                            int texture_height,
                                            const Mesh* mesh);

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_GEOMETRY_H_
