// Triangle meshes: OBJ files (tinyobjloader) and tessellations of the
// analytic objects, in object space (relief/stimuli/scene.h).
#ifndef RELIEF_STIMULI_MESH_H_
#define RELIEF_STIMULI_MESH_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "relief/stimuli/caches.h"
#include "relief/stimuli/scene.h"

namespace relief::stimuli {

/// An indexed triangle mesh with one normal and one UV per vertex.
struct Mesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;  // unit length
  std::vector<glm::vec2> uvs;      // v up (OBJ convention)
  std::vector<uint32_t> indices;   // three per triangle
  bool has_file_uvs = false;       // false: UVs are planar (x, y) fallback
};

/// The limits of LoadObjMesh. An OBJ file is read whole, so that with the
/// default limits loading takes at most about 0.9 GB (the text, the
/// file's vertices, and about 110 bytes per triangle of the result).
/// The OBJ file: a regular file of at most this many bytes.
inline constexpr int64_t kMaxObjFileBytes = int64_t{64} << 20;
/// The material files its `mtllib` lines name, together.
inline constexpr int64_t kMaxMaterialBytes = int64_t{16} << 20;
/// Vertices (and, separately, texture coordinates and normals) per file.
inline constexpr size_t kMaxObjVertices = 16'000'000;
/// Triangles of the result, by default.
inline constexpr size_t kMaxObjTriangles = 4'000'000;
/// Faces with more vertices than three are triangulated in O(n): convex
/// ones as a fan (quadrilaterals along the shorter diagonal), others by ear
/// clipping, which is quadratic and so limited to this many vertices.
inline constexpr size_t kMaxNonConvexFaceVertices = 4096;

/// Reads an OBJ file (v, vt, vn, f with 1-based or negative indices;
/// o, g, s, usemtl, l and p lines are ignored), triangulates it, centres
/// its bounding box and scales it to fit a sphere of radius 0.9. Missing
/// normals are computed (area-weighted smooth normals); missing UVs fall
/// back to a planar (x, y) projection. Materials are not used, but every
/// existing file an `mtllib` line names is read within kMaxMaterialBytes
/// and must be a regular file. Returns nullptr and a one-line `error`
/// naming the file (and line) for a missing, unreadable, oversized or
/// empty file, a FIFO or device, a number that is not finite (nan, inf) or
/// not a number, an index out of range, a non-convex face over
/// kMaxNonConvexFaceVertices, or more than `max_triangles` triangles.
/// Kept in `cache` (nullptr: Caches::Default().meshes(),
/// relief/stimuli/caches.h) per path, the file's size, time and inode (so
/// that an edited file is read again) and `max_triangles`, unless
/// `use_cache` is false.
std::shared_ptr<const Mesh> LoadObjMesh(const std::string& path,
                                        std::string* error,
                                        size_t max_triangles = kMaxObjTriangles,
                                        bool use_cache = true,
                                        MeshCache* cache = nullptr);

/// A tessellation of an analytic object (plane, cylinder, sphere, torus)
/// with parametric UVs, `segments` subdivisions around its main direction
/// (>= 3), for rasterizing backends.
Mesh TessellateObject(ObjectKind kind, int segments);

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_MESH_H_
