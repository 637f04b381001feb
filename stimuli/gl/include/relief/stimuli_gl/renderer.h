// The OpenGL 3.3 core renderer: the scenes of relief/stimuli/scene.h in the
// four shading modes, on the GPU, through the same per-texel tables
// (relief/stimuli/tables.h, computed once in double on the CPU and uploaded as
// float textures) and the same shading formulas
// (stimuli/internal/shading_formula.inc, prepended to every fragment shader) as
// the CPU renderer.
//
//   geometry   analytic objects are ray cast per fragment (the CPU's
//              geometry in float) or, optionally, rasterized from a
//              tessellation; meshes (OBJ) are rasterized, as on the CPU
//   texels     Filter::kNearest fetches the texel of the mapped coordinate
//              exactly (floor, wrap), as the CPU does; the plane contract
//              fetches texel (x, y) for pixel (x, y). Filter::kMipmap adds
//              trilinear lookups of mip-mapped t or A/B tables where a
//              pixel covers more than one texel
//   programs   one per (mode, object, filter, colour) in use, compiled on
//              first use
//   textures   each texture's t (and colour gains) uploaded once; its A/B
//              and blackshot tables re-uploaded only when s, the profile,
//              the fiducial or the roughness change
//
// Every call needs the GL context the renderer was created in to be
// current on the calling thread (relief/stimuli_gl/context.h, or a window's).
// Failures (GL errors, shader logs, sizes beyond the GL's limits, bad
// meshes) come back as false with a one-line message.
#ifndef RELIEF_STIMULI_GL_RENDERER_H_
#define RELIEF_STIMULI_GL_RENDERER_H_

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "relief/stimuli/mesh.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/texture.h"

namespace relief::stimuli::gl {

/// How texels are looked up.
enum class Filter {
  /// The texel whose cell holds the mapped coordinate, fetched exactly
  /// (texelFetch): what the CPU renderer does. The default.
  kNearest,
  /// Where a pixel's footprint spans more than one texel, trilinear
  /// lookups of mip-mapped tables (each level the exact area average of
  /// the texels below it): t for warp and diffuse, A and B for 2.5d, which
  /// filters the unclamped 2.5d value exactly wherever theta is constant
  /// over the footprint. Elsewhere exactly kNearest. Blackshot's clip is
  /// not linear in the texels: it stays kNearest.
  kMipmap,
};
std::string_view FilterName(Filter filter);
/// "nearest" or "mipmap".
std::optional<Filter> ParseFilter(std::string_view name);

/// How analytic objects (plane, cylinder, sphere, torus) are drawn.
enum class Geometry {
  /// Ray cast per fragment: exact normals, the CPU's UVs and projection.
  kRayCast,
  /// A tessellation of `tessellation_segments` (relief/stimuli/mesh.h),
  /// rasterized: interpolated normals and UVs.
  kTessellated,
};

struct GlRenderOptions {
  Filter filter = Filter::kNearest;
  /// Filter::kMipmap: anisotropic filtering up to this ratio, in [1, 64]
  /// (clamped to what the GL offers; 1 = off, the default). The driver's
  /// anisotropic filter need not be a box (Mesa's is not), so it is not
  /// the exact area average of the tables that trilinear filtering is.
  float max_anisotropy = 1.0f;
  Geometry geometry = Geometry::kRayCast;
  /// Subdivisions of Geometry::kTessellated, in [3, 4096].
  int tessellation_segments = 512;
  /// For ObjectKind::kMesh: this mesh instead of loading scene.mesh_path
  /// (e.g. a mesh the caller generated). Kept alive while it is cached.
  std::shared_ptr<const Mesh> mesh;

  bool IsValid(std::string* why) const;
};

/// Pixel storage of a GlTarget.
enum class TargetFormat {
  kFloat32,  // RGBA32F: unquantised values, for read-back and statistics
  kUnorm8,   // RGBA8: what a window shows
};

/// An offscreen framebuffer: colour (RGBA; alpha 1 on the object, 0 on the
/// background) and depth. Not copyable.
class GlTarget {
 public:
  /// Returns nullptr and `error` for sizes outside [1, GL_MAX_RENDERBUFFER_
  /// SIZE] or an incomplete framebuffer.
  static std::unique_ptr<GlTarget> Create(int width, int height,
                                          TargetFormat format,
                                          std::string* error);
  ~GlTarget();
  GlTarget(const GlTarget&) = delete;
  GlTarget& operator=(const GlTarget&) = delete;

  int width() const;
  int height() const;
  TargetFormat format() const;
  /// The GL name of the framebuffer object (to blit it to a window).
  unsigned framebuffer() const;

  /// Reads the pixels back: width x height x 4 floats, rows top-down (row 0
  /// is the image's first row, unlike GL's bottom-up framebuffer).
  bool ReadRgba(std::vector<float>* rgba, std::string* error) const;

 private:
  struct Impl;
  explicit GlTarget(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  friend class GlRenderer;
};

/// What the renderer has done so far (to prove that work is not repeated).
struct GlCounters {
  int programs_compiled = 0;
  int texture_uploads = 0;  // t and colour-gain textures: once per texture
  int table_uploads = 0;    // A/B and blackshot tables: per s / fiducial /
                            // profile / roughness change
  int mipmap_uploads = 0;   // mip chains (Filter::kMipmap), per table
  int mesh_uploads = 0;
};

class GlRenderer {
 public:
  /// Checks that an OpenGL 3.3 core context is current and makes the
  /// renderer's fixed objects. Returns nullptr and `error` otherwise.
  /// Shading tables and meshes come from `caches` (not owned; must outlive
  /// the renderer; nullptr: Caches::Default(), relief/stimuli/caches.h).
  static std::unique_ptr<GlRenderer> Create(std::string* error,
                                            Caches* caches = nullptr);
  ~GlRenderer();
  GlRenderer(const GlRenderer&) = delete;
  GlRenderer& operator=(const GlRenderer&) = delete;

  /// Checks, without drawing, what Render and Draw reject as the caller's
  /// input: invalid options, more than 2^28 samples, a texture larger than
  /// GL_MAX_TEXTURE_SIZE, an unreadable or invalid mesh. Returns false and a
  /// one-line `error`; any later failure of Render is the GL's.
  bool CheckInput(const TexturePtr& texture, const RenderOptions& options,
                  const GlRenderOptions& gl_options, std::string* error);

  /// Renders like stimuli::Renderer::Render, offscreen, and reads the
  /// result back: same size rules (the plane contract's texture size,
  /// 512 x 512, or the given size), same channels and sample format,
  /// coverage and mask from the object samples, box-filtered supersampling.
  /// Returns false and a one-line `error` for invalid options, an
  /// unreadable mesh, sizes beyond the GL's limits or a GL failure.
  bool Render(const TexturePtr& texture, const RenderOptions& options,
              const GlRenderOptions& gl_options, RenderResult* result,
              std::string* error);

  /// Draws the scene into `target` without reading it back: the target's
  /// size is the sample grid (output size times options.scene.supersample;
  /// scene.width and scene.height are not used), the background is
  /// cleared to options.scene.background with alpha 0. The plane contract
  /// applies when the scene is the plane contract, supersample is 1 and
  /// the target has the texture's size. For viewers and benchmarks.
  bool Draw(const TexturePtr& texture, const RenderOptions& options,
            const GlRenderOptions& gl_options, GlTarget* target,
            std::string* error);

  const GlCounters& counters() const;

 private:
  struct Impl;
  explicit GlRenderer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace relief::stimuli::gl

#endif  // RELIEF_STIMULI_GL_RENDERER_H_
