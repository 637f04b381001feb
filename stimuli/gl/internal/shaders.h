// The GLSL programs of the GL renderer, one per (mode, object, filter,
// colour) actually used, generated from the shared shading formulas
// (stimuli/internal/shading_formula.inc, embedded at build time) and the
// geometry of stimuli/internal/geometry.cc written again for the fragment
// shader.
#ifndef RELIEF_STIMULI_GL_INTERNAL_SHADERS_H_
#define RELIEF_STIMULI_GL_INTERNAL_SHADERS_H_

#include <string>
#include <tuple>

#include "relief/stimuli/shading.h"

namespace relief::stimuli::gl::internal {

/// How a program finds its surface samples.
enum class Surface {
  kPlaneContract,  // pixel (x, y) takes texel (x, y), normal +z
  kPlane,          // the analytic objects, ray cast per fragment
  kCylinder,
  kSphere,
  kTorus,
  kMesh,  // rasterized triangles (OBJ files, tessellations)
};

struct ProgramKey {
  Mode mode = Mode::k25D;
  Surface surface = Surface::kPlaneContract;
  bool mipmap = false;  // Filter::kMipmap (never for blackshot)
  bool color = false;   // colour texture: RGB output
  bool operator<(const ProgramKey& o) const {
    return std::tie(mode, surface, mipmap, color) <
           std::tie(o.mode, o.surface, o.mipmap, o.color);
  }
};

/// A readable name for logs and errors, e.g. "2.5d/sphere/mipmap/gray".
std::string ProgramName(const ProgramKey& key);

/// The vertex shader: a full-view triangle (ray casting) or mesh vertices.
std::string VertexSource(const ProgramKey& key);
/// The fragment shader: `#version 330 core`, RELIEF_FN and RELIEF_FLOAT
/// defined, the shared formula file, then the program's geometry and mode.
std::string FragmentSource(const ProgramKey& key);

/// Texture units of the samplers, fixed for every program.
enum TextureUnit : int {
  kUnitT = 0,         // R32F t (mip-mapped for kMipmap)
  kUnitAB = 1,        // RG32F A, B
  kUnitBlack = 2,     // R32F blackshot threshold cosine
  kUnitGain = 3,      // RGB32F colour gains c / t
  kUnitTRgb = 4,      // RGB32F gain * t, mip-mapped (colour, kMipmap)
  kUnitARgb = 5,      // RGB32F gain * A, mip-mapped (colour 2.5d, kMipmap)
  kUnitBRgb = 6,      // RGB32F gain * B, mip-mapped (colour 2.5d, kMipmap)
  kUnitColTexel = 7,  // R32I texel column per sample column
  kUnitRowTexel = 8,  // R32I texel row per sample row
};

}  // namespace relief::stimuli::gl::internal

#endif  // RELIEF_STIMULI_GL_INTERNAL_SHADERS_H_
