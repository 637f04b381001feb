#include "geometry.h"

#include "geometry_simd.h"
#include "huge_pages.h"
#include "kernels.h"

#include <sys/mman.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/vec2.hpp>

namespace relief::stimuli::internal {

namespace {

using glm::dvec2;
using glm::dvec3;

constexpr double kCylinderRadius = 0.8;
constexpr double kCylinderHalfHeight = 0.9;
constexpr double kSphereRadius = 0.9;
constexpr double kTorusMajor = 0.6;
constexpr double kTorusMinor = 0.3;

struct Surface {
  dvec3 p{0.0};   // object space
  dvec3 n{0.0};   // object space, unit
  dvec2 uv{0.0};  // v up
};

double Wrap01(double a) { return a / (2 * M_PI) + 0.5; }

// The uv of each object's surface point (object space; for the sphere its
// unit normal), shared by the scalar intersections and the vector trace's
// uv mapping (TraceAnalyticSimd).
dvec2 PlaneUv(const dvec3& p) {
  return dvec2((p.x + 2.0) / 4.0, (p.y + 1.0) / 2.0);
}
dvec2 SphereUv(const dvec3& n) {
  return dvec2(Wrap01(std::atan2(n.x, n.z)),
               std::asin(std::clamp(n.y, -1.0, 1.0)) / M_PI + 0.5);
}
dvec2 CylinderSideUv(const dvec3& p) {
  return dvec2(Wrap01(std::atan2(p.x, p.z)),
               (p.y / kCylinderHalfHeight + 1.0) / 2.0);
}
dvec2 CylinderCapUv(const dvec3& p) {
  return dvec2(0.5 + 0.5 * p.x / kCylinderRadius,
               0.5 + 0.5 * p.z / kCylinderRadius);
}
// rho: the distance of p from the torus's axis, sqrt(p.x^2 + p.y^2).
dvec2 TorusUv(const dvec3& p, double rho) {
  return dvec2(Wrap01(std::atan2(p.y, p.x)),
               Wrap01(std::atan2(p.z, rho - kTorusMajor)));
}

// The intersections compute uv only when `uv` is set (the uv mapping): the
// angles of the curved objects cost more than the rest of a sample.
bool IntersectPlane(const dvec3& o, const dvec3& d, Surface* s, bool uv) {
  if (std::abs(d.z) < 1e-15) return false;
  const double t = -o.z / d.z;
  if (!(t > 0)) return false;
  s->p = o + t * d;
  s->n = dvec3(0, 0, d.z < 0 ? 1.0 : -1.0);
  if (uv) s->uv = PlaneUv(s->p);
  return true;
}

// Smallest t > 0 of a t^2 + 2 b t + c = 0, or -1.
double NearestRoot(double a, double b, double c) {
  const double disc = b * b - a * c;
  if (disc < 0 || a == 0) return -1;
  const double sq = std::sqrt(disc);
  // Numerically stable pair of roots.
  const double q = b > 0 ? -(b + sq) : -(b - sq);
  double t0 = q / a, t1 = q != 0 ? c / q : t0;
  if (t0 > t1) std::swap(t0, t1);
  if (t0 > 1e-12) return t0;
  if (t1 > 1e-12) return t1;
  return -1;
}

bool IntersectSphere(const dvec3& o, const dvec3& d, Surface* s, bool uv) {
  const double r = kSphereRadius;
  const double t =
      NearestRoot(glm::dot(d, d), glm::dot(o, d), glm::dot(o, o) - r * r);
  if (t < 0) return false;
  s->p = o + t * d;
  s->n = glm::normalize(s->p);
  if (uv) s->uv = SphereUv(s->n);
  return true;
}

bool IntersectCylinder(const dvec3& o, const dvec3& d, Surface* s, bool uv) {
  const double r = kCylinderRadius, h = kCylinderHalfHeight;
  double best = std::numeric_limits<double>::infinity();
  // Side.
  {
    const double a = d.x * d.x + d.z * d.z;
    const double b = o.x * d.x + o.z * d.z;
    const double c = o.x * o.x + o.z * o.z - r * r;
    const double disc = b * b - a * c;
    if (a > 0 && disc >= 0) {
      const double sq = std::sqrt(disc);
      for (double t : {(-b - sq) / a, (-b + sq) / a}) {
        if (t > 1e-12 && t < best && std::abs(o.y + t * d.y) <= h) {
          best = t;
          s->p = o + t * d;
          s->n = glm::normalize(dvec3(s->p.x, 0, s->p.z));
          if (uv) s->uv = CylinderSideUv(s->p);
        }
      }
    }
  }
  // Caps.
  if (std::abs(d.y) > 1e-15) {
    for (double side : {1.0, -1.0}) {
      const double t = (side * h - o.y) / d.y;
      if (!(t > 1e-12 && t < best)) continue;
      const dvec3 p = o + t * d;
      if (p.x * p.x + p.z * p.z > r * r) continue;
      best = t;
      s->p = p;
      s->n = dvec3(0, side, 0);
      if (uv) s->uv = CylinderCapUv(p);
    }
  }
  return std::isfinite(best);
}

double TorusDistance(const dvec3& p) {
  const double q = std::sqrt(p.x * p.x + p.y * p.y) - kTorusMajor;
  return std::sqrt(q * q + p.z * p.z) - kTorusMinor;
}

bool IntersectTorus(const dvec3& o, const dvec3& d_in, Surface* s, bool uv) {
  const dvec3 d = glm::normalize(d_in);
  // Enter the bounding sphere, then sphere-trace the signed distance.
  const double bound = kTorusMajor + kTorusMinor + 1e-6;
  const double b = glm::dot(o, d);
  const double c = glm::dot(o, o) - bound * bound;
  const double disc = b * b - c;
  if (disc < 0) return false;
  const double sq = std::sqrt(disc);
  double t = std::max(-b - sq, 0.0);
  const double t_end = -b + sq;
  bool hit = false;
  for (int i = 0; i < 1000 && t <= t_end; ++i) {
    const double dist = TorusDistance(o + t * d);
    if (dist < 1e-10) {
      hit = true;
      break;
    }
    t += dist;
  }
  if (!hit) return false;
  s->p = o + t * d;
  const dvec3& p = s->p;
  const double rho = std::sqrt(p.x * p.x + p.y * p.y);
  const dvec3 ring = rho > 0 ? dvec3(p.x / rho, p.y / rho, 0) : dvec3(1, 0, 0);
  s->n = glm::normalize(p - kTorusMajor * ring);
  if (uv) s->uv = TorusUv(p, rho);
  return true;
}

bool IntersectAnalytic(ObjectKind kind, const dvec3& o, const dvec3& d,
                       Surface* s, bool uv) {
  switch (kind) {
    case ObjectKind::kPlane:
      return IntersectPlane(o, d, s, uv);
    case ObjectKind::kCylinder:
      return IntersectCylinder(o, d, s, uv);
    case ObjectKind::kSphere:
      return IntersectSphere(o, d, s, uv);
    case ObjectKind::kTorus:
      return IntersectTorus(o, d, s, uv);
    case ObjectKind::kMesh:
      return false;
  }
  return false;
}

glm::dmat3 Rotation(const SceneOptions& scene) {
  const double ax = scene.rotate_x_deg * M_PI / 180.0;
  const double ay = scene.rotate_y_deg * M_PI / 180.0;
  const glm::dmat3 rx(1, 0, 0, 0, std::cos(ax), std::sin(ax), 0, -std::sin(ax),
                      std::cos(ax));
  const glm::dmat3 ry(std::cos(ay), 0, -std::sin(ay), 0, 1, 0, std::sin(ay), 0,
                      std::cos(ay));
  return ry * rx;  // object to world: first about x, then about y
}

// floor(x) for |x| < 2^52 (+0 for -0).
inline double Floor(double x) {
  const double t = double(int64_t(x));
  return t > x ? t - 1.0 : t;
}

// Maps the texture onto an object-space point: the wrapped texel index.
struct TexelMapper {
  Mapping mapping;
  double aspect;
  int tw, th;
  double per_unit;  // texels per object-space unit (orthographic mapping)
  double scale, ox, oy;

  static int64_t WrapIndex(double coord, int n) {
    // floor(coord) inline (without SSE4.1 std::floor is a call); the
    // same value as std::floor, but for the sign of a zero, which the
    // integer result below does not see.
    const double f =
        std::abs(coord) < 0x1p52 ? Floor(coord) : std::floor(coord);
    // Inside the texture, f - n floor(f / n) is f itself.
    if (f >= 0 && f < n) return static_cast<int64_t>(f);
    const double m = f - n * std::floor(f / n);
    return std::clamp<int64_t>(static_cast<int64_t>(m), 0, n - 1);
  }

  uint32_t operator()(const Surface& s) const {
    double x, y;
    if (mapping == Mapping::kOrthographic) {
      x = (s.p.x + aspect) * per_unit + ox;
      y = (1.0 - s.p.y) * per_unit + oy;
    } else {
      x = s.uv.x * tw / scale + ox;
      y = (1.0 - s.uv.y) * th / scale + oy;
    }
    return uint32_t(WrapIndex(y, th) * tw + WrapIndex(x, tw));
  }
};

constexpr uint32_t kNoHit = ~uint32_t{0};  // texel of a sample off the object

// The per-sample arrays being filled: sample i sees the object when
// texel[i] != kNoHit.
struct Frame {
  int w, h;
  float* nx;
  float* ny;
  float* nz;
  uint32_t* texel;
  void Set(size_t i, const dvec3& n_world, uint32_t t) {
    nx[i] = float(n_world.x);
    ny[i] = float(n_world.y);
    nz[i] = float(n_world.z);
    texel[i] = t;
  }
};

// Camera: world position of the sample centre on the z = 0 plane.
struct Camera {
  CameraKind kind;
  int w, h;
  double aspect, distance;
  dvec2 PlanePoint(double sx, double sy) const {
    return dvec2(((sx / w) * 2.0 - 1.0) * aspect, 1.0 - (sy / h) * 2.0);
  }
  void Ray(double sx, double sy, dvec3* o, dvec3* d) const {
    const dvec2 q = PlanePoint(sx, sy);
    if (kind == CameraKind::kOrthographic) {
      *o = dvec3(q.x, q.y, 10.0);
      *d = dvec3(0, 0, -1);
    } else {
      *o = dvec3(0, 0, distance);
      *d = glm::normalize(dvec3(q.x, q.y, -distance));
    }
  }
};

// A unit world normal that faces the viewer; degenerate or non-finite
// normals become the direction toward the viewer.
dvec3 FacingNormal(dvec3 n, const dvec3& ray_dir) {
  const double len = glm::length(n);
  if (!(len > 1e-20) || !std::isfinite(len)) return -ray_dir;
  n /= len;
  if (glm::dot(n, ray_dir) > 0) n = -n;
  return n;
}

// Rows of the sample grid a mesh is rasterized in at a time: each band
// keeps its own depth buffer and winning triangles (12 bytes a sample, in
// the caches) and is rasterized by one task.
constexpr int kMeshBandRows = 16;

// The mesh rasterized: per sample, the nearest triangle whose barycentric
// weights at the sample's centre are all non-negative (the first of equal
// depths, in the mesh's order), and its interpolated normal and texel.
// The bands of kMeshBandRows rows are rasterized in parallel, each over
// the triangles that reach it in the mesh's order, so that each sample
// sees the triangles in the same order as a whole-frame pass would. The
// attributes are computed once per sample, for its final triangle, from
// the same weights as the depth test's (docs/PERFORMANCE.md "Geometry at
// kernel speed").
void RasterizeMesh(const Mesh& mesh, const glm::dmat3& rot, const Camera& cam,
                   const TexelMapper& mapper, Frame* frame) {
  const size_t nv = mesh.positions.size();
  std::vector<double> sx(nv), sy(nv), w(nv);
  for (size_t i = 0; i < nv; ++i) {
    const dvec3 p = rot * dvec3(mesh.positions[i]);
    double x = p.x, y = p.y;
    if (cam.kind == CameraKind::kPerspective) {
      w[i] = cam.distance - p.z;  // distance along the view axis
      x = p.x * cam.distance / w[i];
      y = p.y * cam.distance / w[i];
    } else {
      w[i] = 10.0 - p.z;
    }
    sx[i] = (x / cam.aspect + 1.0) * 0.5 * cam.w;
    sy[i] = (1.0 - y) * 0.5 * cam.h;
  }
  const bool persp = cam.kind == CameraKind::kPerspective;
  // The triangles that can cover a sample, in the mesh's order, with their
  // sample bounding boxes.
  struct Box {
    int x0, x1, y0, y1;
  };
  std::vector<MeshTriangle> tris;  // corners, depths, area, vertices
  std::vector<Box> boxes;
  tris.reserve(mesh.indices.size() / 3);
  boxes.reserve(mesh.indices.size() / 3);
  for (size_t f = 0; f + 2 < mesh.indices.size(); f += 3) {
    const uint32_t i0 = mesh.indices[f], i1 = mesh.indices[f + 1],
                   i2 = mesh.indices[f + 2];
    if (persp && (w[i0] <= 1e-6 || w[i1] <= 1e-6 || w[i2] <= 1e-6)) continue;
    const double area = (sx[i1] - sx[i0]) * (sy[i2] - sy[i0]) -
                        (sx[i2] - sx[i0]) * (sy[i1] - sy[i0]);
    if (std::abs(area) < 1e-18) continue;
    const int x0 =
        std::max(0, int(std::floor(std::min({sx[i0], sx[i1], sx[i2]}))));
    const int x1 = std::min(frame->w - 1,
                            int(std::ceil(std::max({sx[i0], sx[i1], sx[i2]}))));
    const int y0 =
        std::max(0, int(std::floor(std::min({sy[i0], sy[i1], sy[i2]}))));
    const int y1 = std::min(frame->h - 1,
                            int(std::ceil(std::max({sy[i0], sy[i1], sy[i2]}))));
    if (x0 > x1 || y0 > y1) continue;
    tris.push_back({{sx[i0], sx[i1], sx[i2]},
                    {sy[i0], sy[i1], sy[i2]},
                    {w[i0], w[i1], w[i2]},
                    area,
                    {i0, i1, i2}});
    boxes.push_back({x0, x1, y0, y1});
  }
  // Each band's triangles, in order (a counting sort by band). Where the
  // triangles are large enough that these lists would hold more than 8
  // entries a triangle (a hostile mesh of screen-sized triangles), every
  // band goes through the whole list instead and skips the triangles that
  // miss its rows: the same order, in memory proportional to the mesh.
  const int bands = (frame->h + kMeshBandRows - 1) / kMeshBandRows;
  size_t pairs = 0;
  for (const Box& t : boxes) {
    pairs += size_t(t.y1 / kMeshBandRows - t.y0 / kMeshBandRows + 1);
  }
  const bool listed = pairs <= 8 * tris.size();
  std::vector<size_t> first(size_t(bands) + 1, 0);
  std::vector<uint32_t> band_tris;
  if (listed) {
    for (const Box& t : boxes) {
      for (int b = t.y0 / kMeshBandRows; b <= t.y1 / kMeshBandRows; ++b) {
        ++first[size_t(b) + 1];
      }
    }
    for (int b = 0; b < bands; ++b) first[size_t(b) + 1] += first[size_t(b)];
    band_tris.resize(pairs);
    std::vector<size_t> at(first.begin(), first.end() - 1);
    for (uint32_t k = 0; k < boxes.size(); ++k) {
      const Box& t = boxes[k];
      for (int b = t.y0 / kMeshBandRows; b <= t.y1 / kMeshBandRows; ++b) {
        band_tris[at[size_t(b)]++] = k;
      }
    }
  }
  // The barycentric weights of sample (px, py) in triangle t, perspective
  // corrected; false where the sample is outside. The depth test and the
  // attributes use this one computation.
  auto weights = [&](const MeshTriangle& t, int px, int py, double* b) {
    const double cx = px + 0.5, cy = py + 0.5;
    double b0 =
        ((t.sx[1] - cx) * (t.sy[2] - cy) - (t.sx[2] - cx) * (t.sy[1] - cy)) /
        t.area;
    double b1 =
        ((t.sx[2] - cx) * (t.sy[0] - cy) - (t.sx[0] - cx) * (t.sy[2] - cy)) /
        t.area;
    double b2 = 1.0 - b0 - b1;
    if (b0 < 0 || b1 < 0 || b2 < 0) return false;
    if (persp) {  // perspective-correct weights
      b0 /= t.w[0];
      b1 /= t.w[1];
      b2 /= t.w[2];
      const double sum = b0 + b1 + b2;
      b0 /= sum;
      b1 /= sum;
      b2 /= sum;
    }
    b[0] = b0;
    b[1] = b1;
    b[2] = b2;
    return true;
  };
  // Eight samples at a time where the CPU has AVX-512 (geometry_simd.h:
  // the same weights, depths and winners).
  const bool simd = ActiveIsa() == Isa::kAvx512;
  // The attribute pass eight samples at a time too, where the gathers'
  // 32-bit indices reach every triangle and vertex.
  static_assert(sizeof(glm::vec3) == 12 && sizeof(glm::vec2) == 8);
  const bool simd_attributes =
      simd && tris.size() < (size_t{1} << 26) && nv < (size_t{1} << 28) &&
      mesh.normals.size() == nv && mesh.uvs.size() == nv;
  MeshAttributes attributes;
  attributes.triangles = tris.data();
  attributes.positions = reinterpret_cast<const float*>(mesh.positions.data());
  attributes.normals = reinterpret_cast<const float*>(mesh.normals.data());
  attributes.uvs = reinterpret_cast<const float*>(mesh.uvs.data());
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) attributes.rot[3 * c + r] = rot[c][r];
  }
  attributes.perspective = persp;
  attributes.w = cam.w;
  attributes.h = cam.h;
  attributes.aspect = cam.aspect;
  attributes.distance = cam.distance;
  attributes.uv_mapping = mapper.mapping == Mapping::kUv;
  attributes.map_aspect = mapper.aspect;
  attributes.per_unit = mapper.per_unit;
  attributes.scale = mapper.scale;
  attributes.ox = mapper.ox;
  attributes.oy = mapper.oy;
  attributes.tw = mapper.tw;
  attributes.th = mapper.th;
  constexpr uint32_t kNone = ~uint32_t{0};
  struct Band {
    std::vector<double> depth;
    std::vector<uint32_t> tri;
  };
  tbb::enumerable_thread_specific<Band> scratch;
  tbb::parallel_for(0, bands, [&](int band) {
    const int r0 = band * kMeshBandRows;
    const int r1 = std::min(frame->h, r0 + kMeshBandRows);
    const size_t fw = size_t(frame->w);
    const size_t n = size_t(r1 - r0) * fw;
    Band& mine = scratch.local();
    mine.depth.assign(n, std::numeric_limits<double>::infinity());
    mine.tri.assign(n, kNone);
    const size_t j0 = listed ? first[size_t(band)] : 0;
    const size_t j1 = listed ? first[size_t(band) + 1] : tris.size();
    for (size_t j = j0; j < j1; ++j) {
      const uint32_t k = listed ? band_tris[j] : uint32_t(j);
      const Box& box = boxes[k];
      const MeshTriangle& t = tris[k];
      if (box.y1 < r0 || box.y0 >= r1) continue;
      const int ya = std::max(box.y0, r0), yb = std::min(box.y1, r1 - 1);
      if (simd) {
        const size_t row = size_t(ya - r0) * fw;
        DepthTestAvx512(t, persp, ya, yb, box.x0, box.x1, k,
                        mine.depth.data() + row, mine.tri.data() + row, fw);
        continue;
      }
      for (int py = ya; py <= yb; ++py) {
        const size_t row = size_t(py - r0) * fw;
        for (int px = box.x0; px <= box.x1; ++px) {
          double b[3] = {0.0, 0.0, 0.0};
          if (!weights(t, px, py, b)) continue;
          const double z = b[0] * t.w[0] + b[1] * t.w[1] + b[2] * t.w[2];
          if (!(z < mine.depth[row + px])) continue;
          mine.depth[row + px] = z;
          mine.tri[row + px] = k;
        }
      }
    }
    for (int py = r0; py < r1; ++py) {
      const size_t row = size_t(py - r0) * fw;
      const size_t at = size_t(py) * fw;
      if (simd_attributes) {
        MeshAttributesRowAvx512(attributes, py, mine.tri.data() + row,
                                frame->texel + at, frame->nx + at,
                                frame->ny + at, frame->nz + at);
        continue;
      }
      for (int px = 0; px < frame->w; ++px) {
        const size_t idx = at + px;
        const uint32_t k = mine.tri[row + px];
        if (k == kNone) {
          frame->texel[idx] = kNoHit;
          continue;
        }
        const MeshTriangle& t = tris[k];
        double b[3] = {0.0, 0.0, 0.0};
        weights(t, px, py, b);  // true: it passed the same test
        const uint32_t i0 = t.v[0], i1 = t.v[1], i2 = t.v[2];
        Surface s;
        s.p = b[0] * dvec3(mesh.positions[i0]) +
              b[1] * dvec3(mesh.positions[i1]) +
              b[2] * dvec3(mesh.positions[i2]);
        s.n = b[0] * dvec3(mesh.normals[i0]) + b[1] * dvec3(mesh.normals[i1]) +
              b[2] * dvec3(mesh.normals[i2]);
        s.uv = b[0] * dvec2(mesh.uvs[i0]) + b[1] * dvec2(mesh.uvs[i1]) +
               b[2] * dvec2(mesh.uvs[i2]);
        dvec3 o{0.0}, d{0.0};
        cam.Ray(px + 0.5, py + 0.5, &o, &d);
        frame->Set(idx, FacingNormal(rot * s.n, d), mapper(s));
      }
    }
  });
}

}  // namespace

std::string GeometryKey(const SceneOptions& scene, int width, int height,
                        int texture_width, int texture_height) {
  char buf[512];
  std::snprintf(
      buf, sizeof buf,
      "%d|%s|%dx%d|%d|%.17g|%d|%.17g|%.17g|%.17g|%.17g|%.17g|%d|%dx%d",
      int(scene.object), scene.mesh_path.c_str(), width, height,
      int(scene.camera), scene.fov_deg, int(scene.mapping), scene.texture_scale,
      scene.offset_x, scene.offset_y, scene.rotate_x_deg, scene.rotate_y_deg,
      scene.supersample, texture_width, texture_height);
  return buf;
}

namespace {

// The plane contract's geometry, when `scene` is one: every sample sees the
// plane with one normal, and sample (x, y) takes texel (x + sx, y + sy)
// wrapped. The normal is computed by the general path's own code for one
// sample (it is the same for every sample of an orthographic plane), and
// the texel offsets are checked against the general mapping on the whole
// first row and column (the mapping is separable here: x from the column
// only, y from the row only), so that the result is what the general path
// gives, bit for bit.
bool PlaneContract(const SceneOptions& scene, int width, int height, int tw,
                   int th, const Camera& cam, const TexelMapper& mapper,
                   const glm::dmat3& rot, const glm::dmat3& inv, GBuffer* g) {
  if (scene.object != ObjectKind::kPlane ||
      scene.camera != CameraKind::kOrthographic ||
      scene.mapping != Mapping::kOrthographic || scene.supersample != 1 ||
      scene.rotate_x_deg != 0 || scene.rotate_y_deg != 0 ||
      scene.texture_scale != 1 || width != tw || height != th ||
      std::floor(scene.offset_x) != scene.offset_x ||
      std::floor(scene.offset_y) != scene.offset_y ||
      std::abs(scene.offset_x) > 1 << 30 ||
      std::abs(scene.offset_y) > 1 << 30) {
    return false;
  }
  auto sample = [&](int px, int py, dvec3* n) -> int64_t {
    dvec3 o{0.0}, d{0.0};
    cam.Ray(px + 0.5, py + 0.5, &o, &d);
    Surface s;
    if (!IntersectAnalytic(ObjectKind::kPlane, inv * o, inv * d, &s, false)) {
      return -1;
    }
    *n = FacingNormal(rot * s.n, d);
    return mapper(s);
  };
  dvec3 n0{0.0};
  const int64_t t0 = sample(0, 0, &n0);
  if (t0 < 0) return false;
  const int sx = int(t0 % tw), sy = int(t0 / tw);
  for (int px = 0; px < width; ++px) {
    dvec3 n{0.0};
    if (sample(px, 0, &n) != int64_t(sy) * tw + (px + sx) % tw || n != n0) {
      return false;
    }
  }
  for (int py = 0; py < height; ++py) {
    dvec3 n{0.0};
    if (sample(0, py, &n) != int64_t((py + sy) % th) * tw + sx || n != n0) {
      return false;
    }
  }
  g->identity = true;
  g->shift_x = sx;
  g->shift_y = sy;
  g->normal[0] = float(n0.x);
  g->normal[1] = float(n0.y);
  g->normal[2] = float(n0.z);
  return true;
}

// Rows of the sample grid as parallel tasks (a few rows each).
template <typename Body>
void ForRows(int rows, const Body& body) {
  tbb::parallel_for(tbb::blocked_range<int>(0, rows, 4),
                    [&](const tbb::blocked_range<int>& r) {
                      for (int y = r.begin(); y < r.end(); ++y) body(y);
                    });
}

// The per-sample arrays of `g` (n samples), allocated once and first
// touched by the rows' own tasks.
void AllocateSamples(size_t n, GBuffer* g) {
  // Huge pages from 4 MiB on (below, the rounding would cost more than the
  // faults).
  constexpr size_t kHuge = size_t{2} << 20;
  const bool huge = 16 * n >= 2 * kHuge;
  const size_t align = huge ? kHuge : 64;
  const size_t bytes = (16 * n + align - 1) / align * align;
  void* p = std::aligned_alloc(align, bytes);
  if (!p) throw std::bad_alloc();
  // Advice only: an error changes nothing but the speed.
  if (huge) ::madvise(p, bytes, MADV_HUGEPAGE);
  g->storage = std::unique_ptr<void, void (*)(void*)>(p, std::free);
  g->nx = static_cast<float*>(p);
  g->ny = g->nx + n;
  g->nz = g->ny + n;
  g->texel = reinterpret_cast<uint32_t*>(g->nz + n);
}

// Analytic objects, eight samples at a time where the CPU has AVX-512
// (geometry_simd.h: the same bits as the scalar trace below; the uv angles
// taken here, per hit); false where the scene is not one of those.
bool TraceAnalyticSimd(const SceneOptions& scene, const Camera& cam,
                       const TexelMapper& mapper, const glm::dmat3& rot,
                       const glm::dmat3& inv, const std::vector<double>& qx,
                       const std::vector<double>& qy, Frame* frame) {
  if (ActiveIsa() != Isa::kAvx512) return false;
  AnalyticRow base;
  switch (scene.object) {
    case ObjectKind::kSphere:
      base.object = AnalyticObject::kSphere;
      break;
    case ObjectKind::kCylinder:
      base.object = AnalyticObject::kCylinder;
      break;
    case ObjectKind::kPlane:
      base.object = AnalyticObject::kPlane;
      break;
    case ObjectKind::kTorus:
      base.object = AnalyticObject::kTorus;
      break;
    case ObjectKind::kMesh:
      return false;
  }
  base.ortho = scene.camera == CameraKind::kOrthographic;
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) {
      base.inv[3 * c + r] = inv[c][r];
      base.rot[3 * c + r] = rot[c][r];
    }
  }
  base.qx = qx.data();
  base.distance = cam.distance;
  const dvec3 d_object = inv * dvec3(0, 0, -1);
  base.d_object[0] = d_object.x;
  base.d_object[1] = d_object.y;
  base.d_object[2] = d_object.z;
  base.w = frame->w;
  base.aspect = mapper.aspect;
  base.per_unit = mapper.per_unit;
  base.ox = mapper.ox;
  base.oy = mapper.oy;
  base.tw = mapper.tw;
  base.th = mapper.th;
  // The uv mapping: each row's hit points come back, and their uv angles
  // are taken here (the scalar intersections' own functions).
  const bool uv = scene.mapping == Mapping::kUv;
  struct HitPoints {
    std::vector<double> x, y, z;
    std::vector<uint8_t> cap;
  };
  tbb::enumerable_thread_specific<HitPoints> points;
  ForRows(frame->h, [&](int py) {
    AnalyticRow row = base;
    row.qy = qy[py];
    const size_t at = size_t(py) * size_t(frame->w);
    HitPoints* mine = nullptr;
    if (uv) {
      mine = &points.local();
      for (auto* v : {&mine->x, &mine->y, &mine->z}) v->resize(frame->w);
      mine->cap.resize(frame->w);
      row.hit_x = mine->x.data();
      row.hit_y = mine->y.data();
      row.hit_z = mine->z.data();
      row.cap = mine->cap.data();
    }
    TraceAnalyticRowAvx512(row, frame->texel + at, frame->nx + at,
                           frame->ny + at, frame->nz + at);
    if (!uv) return;
    for (int px = 0; px < frame->w; ++px) {
      if (frame->texel[at + px] == kNoHit) continue;
      Surface s;
      s.p = dvec3(mine->x[px], mine->y[px], mine->z[px]);
      switch (scene.object) {
        case ObjectKind::kPlane:
          s.uv = PlaneUv(s.p);
          break;
        case ObjectKind::kSphere:
          s.uv = SphereUv(glm::normalize(s.p));  // IntersectSphere's normal
          break;
        case ObjectKind::kCylinder:
          s.uv = mine->cap[px] ? CylinderCapUv(s.p) : CylinderSideUv(s.p);
          break;
        default:  // the torus
          s.uv = TorusUv(s.p, std::sqrt(s.p.x * s.p.x + s.p.y * s.p.y));
          break;
      }
      frame->texel[at + px] = mapper(s);
    }
  });
  return true;
}

// Ray-traces an analytic object (plane, sphere, cylinder) into `frame`.
void TraceAnalytic(const SceneOptions& scene, const Camera& cam,
                   const TexelMapper& mapper, const glm::dmat3& rot,
                   const glm::dmat3& inv, Frame* frame_out) {
  Frame& frame = *frame_out;
  const bool uv = scene.mapping == Mapping::kUv;
  // The plane point of each column and row (Camera::PlanePoint, the same
  // arithmetic), and what does not change from sample to sample of an
  // orthographic camera: the ray direction and, for the plane, the normal.
  std::vector<double> qx(frame.w), qy(frame.h);
  for (int px = 0; px < frame.w; ++px) {
    qx[px] = cam.PlanePoint(px + 0.5, 0.5).x;
  }
  for (int py = 0; py < frame.h; ++py) {
    qy[py] = cam.PlanePoint(0.5, py + 0.5).y;
  }
  if (TraceAnalyticSimd(scene, cam, mapper, rot, inv, qx, qy, frame_out)) {
    return;
  }
  const bool ortho = scene.camera == CameraKind::kOrthographic;
  const dvec3 d_ortho(0, 0, -1);
  const dvec3 d_ortho_object = inv * d_ortho;
  const bool plane = scene.object == ObjectKind::kPlane;
  bool plane_normal_known = false;
  dvec3 plane_normal{0.0};
  if (plane && ortho) {
    Surface s;
    const dvec3 o = inv * dvec3(qx[0], qy[0], 10.0);
    if (IntersectPlane(o, d_ortho_object, &s, false)) {
      plane_normal = FacingNormal(rot * s.n, d_ortho);
      plane_normal_known = true;
    }
  }
  ForRows(frame.h, [&](int py) {
    const size_t row = size_t(py) * frame.w;
    for (int px = 0; px < frame.w; ++px) {
      dvec3 o{0.0}, d{0.0};
      if (ortho) {
        o = dvec3(qx[px], qy[py], 10.0);
        d = d_ortho;
      } else {
        o = dvec3(0, 0, cam.distance);
        d = glm::normalize(dvec3(qx[px], qy[py], -cam.distance));
      }
      Surface s;
      if (!IntersectAnalytic(scene.object, inv * o,
                             ortho ? d_ortho_object : inv * d, &s, uv)) {
        frame.texel[row + px] = kNoHit;
        continue;
      }
      frame.Set(row + px,
                plane_normal_known ? plane_normal : FacingNormal(rot * s.n, d),
                mapper(s));
    }
  });
}

// The runs of hit samples of each row: counted per row, placed by a prefix
// sum, written in parallel.
void BuildSpans(const Frame& frame, GBuffer* g) {
  std::vector<size_t> first_span(size_t(frame.h) + 1, 0);
  ForRows(frame.h, [&](int py) {
    const uint32_t* t = frame.texel + size_t(py) * frame.w;
    size_t count = 0;
    for (int px = 0; px < frame.w; ++px) {
      count += t[px] != kNoHit && (px == 0 || t[px - 1] == kNoHit);
    }
    first_span[size_t(py) + 1] = count;
  });
  for (int py = 0; py < frame.h; ++py) first_span[py + 1] += first_span[py];
  g->spans.resize(first_span[frame.h]);
  ForRows(frame.h, [&](int py) {
    const size_t row = size_t(py) * frame.w;
    const uint32_t* t = frame.texel + row;
    Span* out = g->spans.data() + first_span[py];
    int px = 0;
    while (px < frame.w) {
      if (t[px] == kNoHit) {
        ++px;
        continue;
      }
      Span span{py, px, 0, row + px};
      while (px < frame.w && t[px] != kNoHit) {
        ++span.count;
        ++px;
      }
      *out++ = span;
    }
  });
}

// Coverage of the width x height output pixels, `ss` x `ss` samples each.
void ComputeCoverage(const Frame& frame, int width, int height, int ss,
                     PixelCoverage* cov) {
  const size_t npix = size_t(width) * height;
  std::vector<float>& fraction_of = cov->mutable_fraction();
  std::vector<uint8_t>& mask_of = cov->mutable_mask();
  ReserveHuge(&fraction_of, npix);
  ReserveHuge(&mask_of, npix);
  fraction_of.resize(npix);
  mask_of.resize(npix);
  std::vector<int64_t> row_pixels(height, 0);
  const int per_pixel = ss * ss;
  ForRows(height, [&](int y) {
    int64_t full = 0;
    if (ss == 1) {  // one sample per pixel: coverage 0 or 1
      const uint32_t* t = frame.texel + size_t(y) * width;
      float* fraction = fraction_of.data() + size_t(y) * width;
      uint8_t* mask = mask_of.data() + size_t(y) * width;
      for (int x = 0; x < width; ++x) {
        const bool hit = t[x] != kNoHit;
        fraction[x] = hit ? 1.0f : 0.0f;
        mask[x] = hit;
        full += hit;
      }
      row_pixels[y] = full;
      return;
    }
    for (int x = 0; x < width; ++x) {
      int hits = 0;
      for (int sy = 0; sy < ss; ++sy) {
        const uint32_t* t =
            frame.texel + (size_t(y) * ss + sy) * frame.w + size_t(x) * ss;
        for (int sx = 0; sx < ss; ++sx) hits += t[sx] != kNoHit;
      }
      const size_t i = size_t(y) * width + x;
      fraction_of[i] = float(hits) / per_pixel;
      mask_of[i] = hits == per_pixel;
      full += hits == per_pixel;
    }
    row_pixels[y] = full;
  });
  for (int64_t c : row_pixels) cov->object_pixels += c;
}

}  // namespace

std::shared_ptr<const GBuffer> BuildGBuffer(const SceneOptions& scene,
                                            int width, int height,
                                            int texture_width,
                                            int texture_height,
                                            const Mesh* mesh) {
  const int ss = scene.supersample;
  auto g = std::make_shared<GBuffer>();
  g->width = width * ss;
  g->height = height * ss;
  Camera cam{scene.camera, g->width, g->height, double(width) / height,
             1.0 / std::tan(scene.fov_deg * M_PI / 360.0)};
  TexelMapper mapper{scene.mapping,
                     cam.aspect,
                     texture_width,
                     texture_height,
                     0.5 * texture_height / scene.texture_scale,
                     scene.texture_scale,
                     scene.offset_x,
                     scene.offset_y};
  const glm::dmat3 rot = Rotation(scene);
  const glm::dmat3 inv = glm::transpose(rot);
  const size_t npix = size_t(width) * height;

  if (PlaneContract(scene, width, height, texture_width, texture_height, cam,
                    mapper, rot, inv, g.get())) {
    // Every pixel is the object: no per-pixel arrays unless asked for.
    g->coverage = PixelCoverage::AllObject(npix);
    return g;
  }
  auto cov = std::make_shared<PixelCoverage>();
  g->coverage = cov;

  const size_t n = size_t(g->width) * g->height;
  AllocateSamples(n, g.get());
  Frame frame{g->width, g->height, g->nx, g->ny, g->nz, g->texel};
  if (scene.object == ObjectKind::kMesh) {
    if (mesh) {
      RasterizeMesh(*mesh, rot, cam, mapper, &frame);
    } else {
      std::fill_n(frame.texel, n, kNoHit);
    }
  } else {
    TraceAnalytic(scene, cam, mapper, rot, inv, &frame);
  }
  BuildSpans(frame, g.get());
  ComputeCoverage(frame, width, height, ss, cov.get());
  return g;
}

}  // namespace relief::stimuli::internal
