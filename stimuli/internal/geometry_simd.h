// One row of the analytic ray trace of a sphere, a cylinder, a plane or a
// torus, eight samples at a time (internal/geometry_avx512.cc); with the
// uv mapping, the caller computes the uv angles of the hit points. It does the
// same IEEE operations in the same order as the scalar code of
// internal/geometry.cc (IntersectSphere, IntersectCylinder, IntersectPlane,
// IntersectTorus, FacingNormal, TexelMapper, glm's dot, normalize and matrix
// product), so that every sample gets the same bits (docs/PERFORMANCE.md
// "Geometry at kernel speed"). The same for the depth test of a mesh's
// triangles.
#ifndef RELIEF_STIMULI_INTERNAL_GEOMETRY_SIMD_H_
#define RELIEF_STIMULI_INTERNAL_GEOMETRY_SIMD_H_

#include <cstdint>

namespace relief::stimuli::internal {

// The object of an analytic row (scene.h's ObjectKind, which this header
// does not include: see geometry_avx512.cc).
enum class AnalyticObject { kSphere, kCylinder, kPlane, kTorus };

struct AnalyticRow {
  AnalyticObject object = AnalyticObject::kSphere;
  bool ortho = true;           // orthographic camera, else perspective
  double inv[9] = {};          // world to object, column-major (glm's layout)
  double rot[9] = {};          // object to world, column-major
  const double* qx = nullptr;  // the plane point's x of each column
  double qy = 0;               // the plane point's y of this row
  double distance = 0;         // the perspective camera's distance
  double d_object[3] = {};     // orthographic: the ray direction, object space
  int w = 0;                   // samples in the row
  // The orthographic texture mapping (geometry.cc's TexelMapper).
  double aspect = 1, per_unit = 1, ox = 0, oy = 0;
  int tw = 1, th = 1;
  // The uv mapping, where hit_x is set: texel[i] is 0 where the ray hits
  // (the caller maps the uv), and the hit point in object space goes to
  // hit_x/y/z[i], with cap[i] 1 where a cylinder's cap was hit, else 0.
  double* hit_x = nullptr;
  double* hit_y = nullptr;
  double* hit_z = nullptr;
  uint8_t* cap = nullptr;
};

// Sample i of the row: texel[i] the wrapped texel index of the hit point, or
// ~0 where the ray misses the object (and then the normal unspecified), and
// the unit world normal facing the viewer, as floats.
void TraceAnalyticRowAvx512(const AnalyticRow& row, uint32_t* texel, float* nx,
                            float* ny, float* nz);

// A mesh triangle in sample coordinates (geometry.cc RasterizeMesh): its
// corners, their distances along the view axis, twice its signed area, and
// its vertices' indices in the mesh.
struct MeshTriangle {
  double sx[3], sy[3], w[3];
  double area;
  uint32_t v[3];
  uint32_t unused = 0;
};
static_assert(sizeof(MeshTriangle) == 96);

// The depth test of `t` over samples [x0, x1] of sample rows [y0, y1],
// eight at a time, with the scalar code's weights and depth in the same
// IEEE operations: where sample (x, y) is inside (every weight
// non-negative) and nearer than depth[(y - y0) stride + x], that becomes
// its depth and winner[(y - y0) stride + x] becomes k. `perspective`: the
// weights perspective corrected.
void DepthTestAvx512(const MeshTriangle& t, bool perspective, int y0, int y1,
                     int x0, int x1, uint32_t k, double* depth,
                     uint32_t* winner, size_t stride);

// What the attributes of a mesh's samples are computed from: its triangles
// (indexed by a sample's winner), the mesh's vertex arrays (3, 3 and 2
// floats a vertex), the object-to-world rotation (column-major), the
// camera (geometry.cc Camera) and the texture mapping (TexelMapper).
struct MeshAttributes {
  const MeshTriangle* triangles = nullptr;
  const float* positions = nullptr;
  const float* normals = nullptr;
  const float* uvs = nullptr;
  double rot[9] = {};
  bool perspective = false;
  int w = 0, h = 0;  // the sample grid
  double aspect = 1, distance = 0;
  bool uv_mapping = false;
  double map_aspect = 1, per_unit = 1, scale = 1, ox = 0, oy = 0;
  int tw = 1, th = 1;
};

// Sample row py of the frame: where winner[x] is not ~0, the facing world
// normal and the texel of that triangle's surface at the sample, with the
// scalar code's IEEE operations (RasterizeMesh's attribute pass); elsewhere
// texel ~0.
void MeshAttributesRowAvx512(const MeshAttributes& m, int py,
                             const uint32_t* winner, uint32_t* texel, float* nx,
                             float* ny, float* nz);

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_GEOMETRY_SIMD_H_
