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

/// Reads an OBJ file, triangulates it, centres its bounding box and scales
/// it to fit a sphere of radius 0.9. Missing normals are computed (area-
/// weighted smooth normals); missing UVs fall back to a planar (x, y)
/// projection. Returns nullptr and a one-line `error` naming the file for
/// a missing, unreadable or empty file, non-finite coordinates, or more
/// than `max_triangles` triangles. Cached per path.
std::shared_ptr<const Mesh> LoadObjMesh(const std::string& path,
                                        std::string* error,
                                        size_t max_triangles = 20'000'000);

/// A tessellation of an analytic object (plane, cylinder, sphere, torus)
/// with parametric UVs, `segments` subdivisions around its main direction
/// (>= 3), for rasterizing backends.
Mesh TessellateObject(ObjectKind kind, int segments);

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_MESH_H_
