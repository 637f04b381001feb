#include "relief/stimuli/builtin_meshes.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace relief::stimuli {

namespace {

// A tube of radius `r` around the trefoil knot
// c(t) = (sin t + 2 sin 2t, cos t - 2 cos 2t, -sin 3t), t in [0, 2 pi),
// `segments` rings of `sides` vertices (the seams duplicated so that the
// UVs run on without a jump).
Mesh TrefoilTube(int segments, int sides, double r) {
  auto curve = [](double t) {
    return glm::dvec3(std::sin(t) + 2 * std::sin(2 * t),
                      std::cos(t) - 2 * std::cos(2 * t), -std::sin(3 * t));
  };
  auto d1 = [](double t) {
    return glm::dvec3(std::cos(t) + 4 * std::cos(2 * t),
                      -std::sin(t) + 4 * std::sin(2 * t), -3 * std::cos(3 * t));
  };
  auto d2 = [](double t) {
    return glm::dvec3(-std::sin(t) - 8 * std::sin(2 * t),
                      -std::cos(t) + 8 * std::cos(2 * t), 9 * std::sin(3 * t));
  };
  Mesh mesh;
  for (int i = 0; i <= segments; ++i) {
    const double t = 2 * M_PI * i / segments;
    const glm::dvec3 c = curve(t);
    const glm::dvec3 tangent = glm::normalize(d1(t));
    // Frenet frame: the trefoil's curvature never vanishes.
    const glm::dvec3 normal =
        glm::normalize(d2(t) - glm::dot(d2(t), tangent) * tangent);
    const glm::dvec3 binormal = glm::cross(tangent, normal);
    for (int j = 0; j <= sides; ++j) {
      const double a = 2 * M_PI * j / sides;
      const glm::dvec3 n = std::cos(a) * normal + std::sin(a) * binormal;
      mesh.positions.emplace_back(c + r * n);
      mesh.normals.emplace_back(n);
      mesh.uvs.emplace_back(float(8.0 * i / segments),
                            float(double(j) / sides));
    }
  }
  for (int i = 0; i < segments; ++i) {
    for (int j = 0; j < sides; ++j) {
      const uint32_t a = uint32_t(i * (sides + 1) + j), b = a + 1;
      const uint32_t c = a + uint32_t(sides + 1), d = c + 1;
      mesh.indices.insert(mesh.indices.end(), {a, c, d, a, d, b});
    }
  }
  // Centre the bounding box and fit radius 0.9, as LoadObjMesh does.
  glm::vec3 lo(1e30f), hi(-1e30f);
  for (const glm::vec3& p : mesh.positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  const glm::vec3 centre = 0.5f * (lo + hi);
  float radius = 0;
  for (const glm::vec3& p : mesh.positions) {
    radius = std::max(radius, glm::length(p - centre));
  }
  for (glm::vec3& p : mesh.positions) p = (p - centre) * (0.9f / radius);
  mesh.has_file_uvs = true;
  return mesh;
}

}  // namespace

std::vector<std::string> BuiltinMeshNames() { return {"knot"}; }

std::shared_ptr<const Mesh> BuiltinMesh(const std::string& name,
                                        std::string* error) {
  if (name != "knot") {
    *error = "unknown built-in mesh '" + name + "' (knot)";
    return nullptr;
  }
  static std::mutex mutex;
  static std::shared_ptr<const Mesh> knot;
  std::lock_guard<std::mutex> lock(mutex);
  if (!knot) knot = std::make_shared<const Mesh>(TrefoilTube(480, 48, 0.45));
  return knot;
}

bool WriteObjMesh(const Mesh& mesh, const std::string& path,
                  std::string* error) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) {
    *error = path + ": cannot be written";
    return false;
  }
  std::fprintf(f, "# relief mesh: %zu vertices, %zu triangles\n",
               mesh.positions.size(), mesh.indices.size() / 3);
  for (const glm::vec3& p : mesh.positions) {
    std::fprintf(f, "v %.9g %.9g %.9g\n", p.x, p.y, p.z);
  }
  for (const glm::vec3& n : mesh.normals) {
    std::fprintf(f, "vn %.9g %.9g %.9g\n", n.x, n.y, n.z);
  }
  for (const glm::vec2& t : mesh.uvs)
    std::fprintf(f, "vt %.9g %.9g\n", t.x, t.y);
  for (size_t i = 0; i + 2 < mesh.indices.size(); i += 3) {
    const uint32_t a = mesh.indices[i] + 1, b = mesh.indices[i + 1] + 1,
                   c = mesh.indices[i + 2] + 1;
    std::fprintf(f, "f %u/%u/%u %u/%u/%u %u/%u/%u\n", a, a, a, b, b, b, c, c,
                 c);
  }
  const bool ok = std::ferror(f) == 0;
  if (std::fclose(f) != 0 || !ok) {
    *error = path + ": write failed";
    return false;
  }
  return true;
}

}  // namespace relief::stimuli
