#include "shaders.h"

#include <string_view>

#include "stimuli/gl/shading_formula_glsl.h"

namespace relief::stimuli::gl::internal {

namespace {

std::string_view SurfaceName(Surface s) {
  switch (s) {
    case Surface::kPlaneContract:
      return "plane-contract";
    case Surface::kPlane:
      return "plane";
    case Surface::kCylinder:
      return "cylinder";
    case Surface::kSphere:
      return "sphere";
    case Surface::kTorus:
      return "torus";
    case Surface::kMesh:
      return "mesh";
  }
  return "?";
}

std::string_view SurfaceDefine(Surface s) {
  switch (s) {
    case Surface::kPlaneContract:
      return "RELIEF_SURFACE_PLANE_CONTRACT";
    case Surface::kPlane:
      return "RELIEF_SURFACE_PLANE";
    case Surface::kCylinder:
      return "RELIEF_SURFACE_CYLINDER";
    case Surface::kSphere:
      return "RELIEF_SURFACE_SPHERE";
    case Surface::kTorus:
      return "RELIEF_SURFACE_TORUS";
    case Surface::kMesh:
      return "RELIEF_SURFACE_MESH";
  }
  return "RELIEF_SURFACE_UNKNOWN";
}

std::string_view ModeDefine(Mode m) {
  switch (m) {
    case Mode::kWarp:
      return "RELIEF_MODE_WARP";
    case Mode::kDiffuse:
      return "RELIEF_MODE_DIFFUSE";
    case Mode::kBlackshot:
      return "RELIEF_MODE_BLACKSHOT";
    case Mode::k25D:
      return "RELIEF_MODE_25D";
    case Mode::kPhysical:
      break;
  }
  return "RELIEF_MODE_UNKNOWN";
}

// Full-view triangle for the ray-cast surfaces; object-space vertices for
// meshes, projected like stimuli/internal/geometry.cc's rasterizer (the
// orthographic view spans y in [-1, 1]; perspective from z = distance).
constexpr char kVertexFullView[] = R"glsl(#version 330 core
void main() {
  vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);
  gl_Position = vec4(p, 0.0, 1.0);
}
)glsl";

constexpr char kVertexMesh[] = R"glsl(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
uniform mat3 u_rot;
uniform float u_aspect;
uniform int u_perspective;
uniform float u_distance;
uniform vec4 u_tile;  // the full view's clip x, y scaled and offset onto a tile
out vec3 v_position;
out vec3 v_normal;
out vec2 v_uv;
void main() {
  vec3 w = u_rot * a_position;
  v_position = a_position;
  v_normal = a_normal;
  v_uv = a_uv;
  if (u_perspective == 0) {
    // Depth along -z; every object lies within |z| < 4 after rotation.
    gl_Position = vec4(w.x / u_aspect, w.y, -w.z / 4.0, 1.0);
  } else {
    float depth = u_distance - w.z;  // distance along the view axis
    float n = 0.01, f = u_distance + 4.0;
    gl_Position = vec4(w.x * u_distance / u_aspect, w.y * u_distance,
                       ((f + n) * depth - 2.0 * f * n) / (f - n), depth);
  }
  gl_Position.xy = gl_Position.xy * u_tile.xy + u_tile.zw * gl_Position.w;
}
)glsl";

// Everything after the formula file. Geometry follows
// stimuli/internal/geometry.cc step by step, in float, with two changes for
// precision: orthographic rays start on the plane z = 0 instead of z = 10
// (hits need t > -10 instead of t > 0), and the torus is sphere-traced to
// 2e-6 and then polished with Newton steps instead of tracing to 1e-10.
constexpr char kFragmentBody[] = R"glsl(
uniform vec4 u_viewport;  // target origin in window pixels; size in samples
uniform float u_aspect;
uniform int u_perspective;
uniform float u_distance;
uniform mat3 u_rot;      // object to world
uniform mat3 u_inv_rot;  // world to object
uniform vec3 u_light;    // unit direction to the light, world
uniform float u_skip_cos;
uniform int u_mapping;  // 0 orthographic projection along z, 1 UVs
uniform float u_per_unit;
uniform float u_scale;
uniform ivec2 u_tex_size;
uniform vec2 u_offset_frac;  // fractional part of the offset, in [0, 1)
uniform ivec2 u_offset_int;  // integer part, wrapped into [0, size)

uniform sampler2D u_t;
uniform sampler2D u_ab;
uniform sampler2D u_black;
uniform sampler2D u_gain;
uniform sampler2D u_t_rgb;
uniform sampler2D u_a_rgb;
uniform sampler2D u_b_rgb;
// Unrotated axes of an orthographic view with the orthographic mapping: the
// texel column of each sample column (x) and the texel row of each sample
// row (y) were computed on the CPU in double, exactly as the CPU renderer
// does, so that coordinates that fall exactly on a texel edge are decided
// the same way (with "nice" sizes whole columns do).
uniform ivec2 u_axis_texels;
uniform isampler2D u_col_texel;
uniform isampler2D u_row_texel;

#ifdef RELIEF_SURFACE_MESH
in vec3 v_position;
in vec3 v_normal;
in vec2 v_uv;
#endif

out vec4 o_color;

const float kPi = 3.14159265358979323846;
const float kCylinderRadius = 0.8;
const float kCylinderHalfHeight = 0.9;
const float kSphereRadius = 0.9;
const float kTorusMajor = 0.6;
const float kTorusMinor = 0.3;

// This fragment's sample position: x right, y down from the top row.
vec2 SamplePosition() {
  return vec2(gl_FragCoord.x - u_viewport.x,
              u_viewport.w - (gl_FragCoord.y - u_viewport.y));
}

vec2 PlanePoint(vec2 s) {
  return vec2((s.x / u_viewport.z * 2.0 - 1.0) * u_aspect,
              1.0 - s.y / u_viewport.w * 2.0);
}

void WorldRay(vec2 s, out vec3 o, out vec3 d) {
  vec2 q = PlanePoint(s);
  if (u_perspective == 0) {
    o = vec3(q, 0.0);
    d = vec3(0.0, 0.0, -1.0);
  } else {
    o = vec3(0.0, 0.0, u_distance);
    d = normalize(vec3(q, -u_distance));
  }
}

float RayStart() { return u_perspective == 0 ? -10.0 : 0.0; }

float Wrap01(float a) { return a / (2.0 * kPi) + 0.5; }

// atan2 to a few float ulps. GLSL's atan and asin are approximations of
// unspecified accuracy (Mesa's asin is off by up to 4e-4 rad, 0.07 texels
// of a 512-texel UV map), which would move texels away from the CPU's.
float AtanUnit(float z) {  // |z| <= tan(pi / 8): the series to z^15
  float z2 = z * z;
  float p = -1.0 / 15.0;
  p = p * z2 + 1.0 / 13.0;
  p = p * z2 - 1.0 / 11.0;
  p = p * z2 + 1.0 / 9.0;
  p = p * z2 - 1.0 / 7.0;
  p = p * z2 + 1.0 / 5.0;
  p = p * z2 - 1.0 / 3.0;
  return z + z * z2 * p;
}
float Atan2(float y, float x) {
  float ax = abs(x), ay = abs(y);
  float hi = max(ax, ay), lo = min(ax, ay);
  if (hi == 0.0) return 0.0;
  float a = lo / hi;  // in [0, 1]
  float r = a > 0.41421356 ? 0.25 * kPi + AtanUnit((a - 1.0) / (a + 1.0))
                           : AtanUnit(a);
  if (ay > ax) r = 0.5 * kPi - r;
  if (x < 0.0) r = kPi - r;
  return y < 0.0 ? -r : r;
}

// The parametric UVs (v up) of a point of part `part` of the object.
vec2 ObjectUv(vec3 p, int part) {
#if defined(RELIEF_SURFACE_PLANE)
  return vec2((p.x + 2.0) / 4.0, (p.y + 1.0) / 2.0);
#elif defined(RELIEF_SURFACE_SPHERE)
  // asin(n.y) of n = p / |p|, as an arctangent without cancellation.
  return vec2(Wrap01(Atan2(p.x, p.z)),
              Atan2(p.y, sqrt(p.x * p.x + p.z * p.z)) / kPi + 0.5);
#elif defined(RELIEF_SURFACE_CYLINDER)
  if (part == 0) {
    return vec2(Wrap01(Atan2(p.x, p.z)), (p.y / kCylinderHalfHeight + 1.0) / 2.0);
  }
  return vec2(0.5 + 0.5 * p.x / kCylinderRadius,
              0.5 + 0.5 * p.z / kCylinderRadius);
#elif defined(RELIEF_SURFACE_TORUS)
  float rho = sqrt(p.x * p.x + p.y * p.y);
  return vec2(Wrap01(Atan2(p.y, p.x)), Wrap01(Atan2(p.z, rho - kTorusMajor)));
#else
  return vec2(0.0);
#endif
}

#if defined(RELIEF_SURFACE_PLANE)
bool Intersect(vec3 o, vec3 d, float tmin, out vec3 p, out vec3 n, out int part) {
  part = 0;
  p = vec3(0.0);
  n = vec3(0.0, 0.0, 1.0);
  if (abs(d.z) < 1e-15) return false;
  float t = -o.z / d.z;
  if (!(t > tmin)) return false;
  p = o + t * d;
  n = vec3(0.0, 0.0, d.z < 0.0 ? 1.0 : -1.0);
  return true;
}
#elif defined(RELIEF_SURFACE_SPHERE)
bool Intersect(vec3 o, vec3 d, float tmin, out vec3 p, out vec3 n, out int part) {
  part = 0;
  p = vec3(0.0);
  n = vec3(0.0, 0.0, 1.0);
  float r = kSphereRadius;
  float a = dot(d, d), b = dot(o, d), c = dot(o, o) - r * r;
  float disc = b * b - a * c;
  if (disc < 0.0 || a == 0.0) return false;
  float sq = sqrt(disc);
  float q = b > 0.0 ? -(b + sq) : -(b - sq);
  float t0 = q / a, t1 = q != 0.0 ? c / q : t0;
  if (t0 > t1) {
    float tmp = t0;
    t0 = t1;
    t1 = tmp;
  }
  float t;
  if (t0 > tmin) {
    t = t0;
  } else if (t1 > tmin) {
    t = t1;
  } else {
    return false;
  }
  p = o + t * d;
  n = normalize(p);
  return true;
}
#elif defined(RELIEF_SURFACE_CYLINDER)
bool Intersect(vec3 o, vec3 d, float tmin, out vec3 p, out vec3 n, out int part) {
  float r = kCylinderRadius, h = kCylinderHalfHeight;
  float best = 1e30;
  part = 0;
  p = vec3(0.0);
  n = vec3(0.0, 0.0, 1.0);
  float a = d.x * d.x + d.z * d.z;
  float b = o.x * d.x + o.z * d.z;
  float c = o.x * o.x + o.z * o.z - r * r;
  float disc = b * b - a * c;
  if (a > 0.0 && disc >= 0.0) {
    float sq = sqrt(disc);
    for (int k = 0; k < 2; ++k) {
      float t = (-b + (k == 0 ? -sq : sq)) / a;
      if (t > tmin && t < best && abs(o.y + t * d.y) <= h) {
        best = t;
        p = o + t * d;
        n = normalize(vec3(p.x, 0.0, p.z));
        part = 0;
      }
    }
  }
  if (abs(d.y) > 1e-15) {
    for (int k = 0; k < 2; ++k) {
      float side = k == 0 ? 1.0 : -1.0;
      float t = (side * h - o.y) / d.y;
      if (!(t > tmin && t < best)) continue;
      vec3 q = o + t * d;
      if (q.x * q.x + q.z * q.z > r * r) continue;
      best = t;
      p = q;
      n = vec3(0.0, side, 0.0);
      part = 1;
    }
  }
  return best < 1e30;
}
#elif defined(RELIEF_SURFACE_TORUS)
float TorusDistance(vec3 p) {
  float q = sqrt(p.x * p.x + p.y * p.y) - kTorusMajor;
  return sqrt(q * q + p.z * p.z) - kTorusMinor;
}
vec3 TorusNormal(vec3 p) {
  float rho = sqrt(p.x * p.x + p.y * p.y);
  vec3 ring = rho > 0.0 ? vec3(p.x / rho, p.y / rho, 0.0) : vec3(1.0, 0.0, 0.0);
  return normalize(p - kTorusMajor * ring);
}
bool Intersect(vec3 o, vec3 d_in, float tmin, out vec3 p, out vec3 n, out int part) {
  part = 0;
  p = vec3(0.0);
  n = vec3(0.0, 0.0, 1.0);
  vec3 d = normalize(d_in);
  float bound = kTorusMajor + kTorusMinor + 1e-6;
  float b = dot(o, d);
  float c = dot(o, o) - bound * bound;
  float disc = b * b - c;
  if (disc < 0.0) return false;
  float sq = sqrt(disc);
  float t = max(-b - sq, tmin);
  float t_end = -b + sq;
  bool hit = false;
  for (int i = 0; i < 400 && t <= t_end; ++i) {
    float dist = TorusDistance(o + t * d);
    if (dist < 2e-6) {
      hit = true;
      break;
    }
    t += dist;
  }
  if (!hit) return false;
  for (int i = 0; i < 2; ++i) {  // Newton steps onto the surface
    vec3 q = o + t * d;
    float slope = dot(TorusNormal(q), d);
    if (slope < -0.05) t -= TorusDistance(q) / slope;
  }
  p = o + t * d;
  n = TorusNormal(p);
  return true;
}
#endif

// A unit world normal facing the viewer; degenerate normals face the ray.
vec3 FacingNormal(vec3 n, vec3 ray_dir) {
  float len = length(n);
  if (!(len > 1e-20) || isinf(len) || isnan(len)) return -ray_dir;
  n /= len;
  if (dot(n, ray_dir) > 0.0) n = -n;
  return n;
}

// The continuous texel coordinate of a surface point (file order: y down),
// with the fractional part of the offset.
vec2 MapCoord(vec3 p, vec2 uv) {
  if (u_mapping == 0) {
    return vec2((p.x + u_aspect) * u_per_unit, (1.0 - p.y) * u_per_unit) +
           u_offset_frac;
  }
  return vec2(uv.x * float(u_tex_size.x) / u_scale,
              (1.0 - uv.y) * float(u_tex_size.y) / u_scale) + u_offset_frac;
}

int WrapIndex(int i, int n) {
  int m = i >= 0 ? i % n : (n - 1) - ((-i - 1) % n);
  return clamp(m, 0, n - 1);
}

// The texel whose cell holds `coord` (floor, then wrap), as the CPU does.
ivec2 TexelOf(vec2 coord) {
  ivec2 i = ivec2(floor(clamp(coord, vec2(-1e9), vec2(1e9))));
  return ivec2(WrapIndex(i.x + u_offset_int.x, u_tex_size.x),
               WrapIndex(i.y + u_offset_int.y, u_tex_size.y));
}

int AxisTexel(isampler2D table, int i) {
  i = clamp(i, 0, 4096 * textureSize(table, 0).y - 1);
  return texelFetch(table, ivec2(i & 4095, i >> 12), 0).r;
}

#if defined(RELIEF_MIPMAP) && !defined(RELIEF_SURFACE_MESH) && \
    !defined(RELIEF_SURFACE_PLANE_CONTRACT)
// The change of the texel coordinate toward the neighbouring sample `delta`,
// from the neighbour's ray on the tangent plane at p (ray differentials).
vec2 CoordDelta(vec2 s, vec2 delta, vec3 p, vec3 n_obj, int part) {
  vec3 o2, d2;
  WorldRay(s + delta, o2, d2);
  o2 = u_inv_rot * o2;
  d2 = u_inv_rot * d2;
  float denom = dot(d2, n_obj);
  float huge = 4.0 * float(max(u_tex_size.x, u_tex_size.y));
  if (abs(denom) < 1e-6) return vec2(huge);
  vec3 p2 = o2 + (dot(p - o2, n_obj) / denom) * d2;
  vec2 dc;
  if (u_mapping == 0) {
    dc = vec2(p2.x - p.x, p.y - p2.y) * u_per_unit;
  } else {
    vec2 duv = ObjectUv(p2, part) - ObjectUv(p, part);
    duv -= round(duv);  // across the seam of a periodic coordinate
    dc = vec2(duv.x * float(u_tex_size.x), -duv.y * float(u_tex_size.y)) /
         u_scale;
  }
  return clamp(dc, vec2(-huge), vec2(huge));
}
#endif

void main() {
  vec2 s = SamplePosition();
  vec3 ray_o, ray_d;
  WorldRay(s, ray_o, ray_d);
  vec3 n_world;
  ivec2 texel;
#ifdef RELIEF_MIPMAP
  vec2 coord = vec2(0.0), grad_x = vec2(0.0), grad_y = vec2(0.0);
#endif

#if defined(RELIEF_SURFACE_PLANE_CONTRACT)
  // Pixel (x, y) takes texel (x, y) exactly; theta is the light's angle.
  texel = ivec2(WrapIndex(int(floor(s.x)) + u_offset_int.x, u_tex_size.x),
                WrapIndex(int(floor(s.y)) + u_offset_int.y, u_tex_size.y));
  n_world = vec3(0.0, 0.0, 1.0);
#elif defined(RELIEF_SURFACE_MESH)
  n_world = FacingNormal(u_rot * v_normal, ray_d);
  vec2 mapped = MapCoord(v_position, v_uv);
  texel = TexelOf(mapped);
#ifdef RELIEF_MIPMAP
  coord = mapped;
  grad_x = dFdx(mapped);
  grad_y = dFdy(mapped);
#endif
#else
  vec3 p, n_obj;
  int part;
  if (!Intersect(u_inv_rot * ray_o, u_inv_rot * ray_d, RayStart(), p, n_obj,
                 part)) {
    discard;
  }
  n_world = FacingNormal(u_rot * n_obj, ray_d);
  vec2 mapped = MapCoord(p, ObjectUv(p, part));
  texel = TexelOf(mapped);
  if (u_axis_texels.x != 0) texel.x = AxisTexel(u_col_texel, int(s.x));
  if (u_axis_texels.y != 0) texel.y = AxisTexel(u_row_texel, int(s.y));
#ifdef RELIEF_MIPMAP
  coord = mapped;
  grad_x = CoordDelta(s, vec2(1.0, 0.0), p, n_obj, part);
  grad_y = CoordDelta(s, vec2(0.0, 1.0), p, n_obj, part);
#endif
#endif

  float c = clamp(dot(n_world, u_light), -1.0, 1.0);

#ifdef RELIEF_MIPMAP
  // Footprints over more than one texel take the mip-mapped tables; the
  // rest take the texel exactly, as without filtering.
  bool filtered = max(length(grad_x), length(grad_y)) > 1.0;
  vec2 size = vec2(u_tex_size);
  vec2 uv_t = (coord + vec2(u_offset_int)) / size;
  vec2 gx = grad_x / size, gy = grad_y / size;
#endif

  vec3 rgb = vec3(0.0);
#if defined(RELIEF_MODE_WARP)
  float g = texelFetch(u_t, texel, 0).r;
#ifdef RELIEF_MIPMAP
  if (filtered) {
#ifdef RELIEF_COLOR
    rgb = textureGrad(u_t_rgb, uv_t, gx, gy).rgb;
#else
    g = textureGrad(u_t, uv_t, gx, gy).r;
#endif
  }
#endif
#else
  float g = 0.0;
#ifdef RELIEF_MIPMAP
  bool filtered_rgb = false;
#endif
  if (c > u_skip_cos) {
#if defined(RELIEF_MODE_DIFFUSE)
#ifdef RELIEF_MIPMAP
    if (filtered) {
#ifdef RELIEF_COLOR
      vec3 t3 = textureGrad(u_t_rgb, uv_t, gx, gy).rgb;
      rgb = vec3(ReliefDiffuse(t3.r, c), ReliefDiffuse(t3.g, c),
                 ReliefDiffuse(t3.b, c));
      filtered_rgb = true;
#else
      g = ReliefDiffuse(textureGrad(u_t, uv_t, gx, gy).r, c);
#endif
    } else
#endif
    {
      g = ReliefDiffuse(texelFetch(u_t, texel, 0).r, c);
    }
#elif defined(RELIEF_MODE_BLACKSHOT)
    g = ReliefBlackshot(texelFetch(u_t, texel, 0).r,
                        texelFetch(u_black, texel, 0).r, c);
#elif defined(RELIEF_MODE_25D)
#ifdef RELIEF_MIPMAP
    if (filtered) {
#ifdef RELIEF_COLOR
      vec3 a3 = textureGrad(u_a_rgb, uv_t, gx, gy).rgb;
      vec3 b3 = textureGrad(u_b_rgb, uv_t, gx, gy).rgb;
      rgb = vec3(Relief25D(a3.r, b3.r, c), Relief25D(a3.g, b3.g, c),
                 Relief25D(a3.b, b3.b, c));
      filtered_rgb = true;
#else
      vec2 ab = textureGrad(u_ab, uv_t, gx, gy).rg;
      g = Relief25D(ab.x, ab.y, c);
#endif
    } else
#endif
    {
      vec2 ab = texelFetch(u_ab, texel, 0).rg;
      g = Relief25D(ab.x, ab.y, c);
    }
#endif
  }
#endif

#ifdef RELIEF_COLOR
#if defined(RELIEF_MIPMAP) && defined(RELIEF_MODE_WARP)
  if (!filtered) rgb = texelFetch(u_gain, texel, 0).rgb * g;
#elif defined(RELIEF_MIPMAP) && !defined(RELIEF_MODE_BLACKSHOT)
  if (!filtered_rgb) rgb = texelFetch(u_gain, texel, 0).rgb * g;
#else
  rgb = texelFetch(u_gain, texel, 0).rgb * g;
#endif
  // c t'/t <= c <= 1 exactly, but the float gain times a t' rounded above
  // t (binary16 A, float t) can exceed 1 by a few ulps for saturated
  // colours: clamped, as the CPU's internal::ColorizeRun does.
  rgb = min(rgb, vec3(1.0));
#else
  rgb = vec3(g);
#endif
  o_color = vec4(rgb, 1.0);
}
)glsl";

}  // namespace

std::string ProgramName(const ProgramKey& key) {
  return std::string(ModeName(key.mode)) + "/" +
         std::string(SurfaceName(key.surface)) + "/" +
         (key.mipmap ? "mipmap" : "nearest") + "/" +
         (key.color ? "color" : "gray");
}

std::string VertexSource(const ProgramKey& key) {
  return key.surface == Surface::kMesh ? kVertexMesh : kVertexFullView;
}

std::string FragmentSource(const ProgramKey& key) {
  std::string src = "#version 330 core\n";
  src += "#define RELIEF_FN\n#define RELIEF_FLOAT float\n";
  src +=
      "#line 1 1\n";  // source string 1: stimuli/internal/shading_formula.inc
  src += kShadingFormulaSource;
  src += "\n#line 1 2\n";  // source string 2: the program's body
  src += "#define " + std::string(ModeDefine(key.mode)) + "\n";
  src += "#define " + std::string(SurfaceDefine(key.surface)) + "\n";
  if (key.mipmap) src += "#define RELIEF_MIPMAP\n";
  if (key.color) src += "#define RELIEF_COLOR\n";
  src += kFragmentBody;
  return src;
}

}  // namespace relief::stimuli::gl::internal
