#include "relief/stimuli/mesh.h"

#include <tiny_obj_loader.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>

#include <glm/geometric.hpp>

#include "relief/base/format.h"
#include "relief/base/text.h"

namespace relief::stimuli {

namespace {

std::shared_ptr<const Mesh> ReadObj(const std::string& path, std::string* error,
                                    size_t max_triangles) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    *error = path + ": no such mesh file";
    return nullptr;
  }
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(path, config)) {
    *error = path + ": cannot read OBJ: " +
             ::relief::CollapseWhitespace(reader.Error());
    return nullptr;
  }
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  auto mesh = std::make_shared<Mesh>();
  size_t triangles = 0;
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    triangles += shape.mesh.indices.size() / 3;
  }
  if (triangles == 0) {
    *error = path + ": the OBJ file has no faces";
    return nullptr;
  }
  if (triangles > max_triangles) {
    *error = path + ": " + std::to_string(triangles) +
             " triangles exceed the limit of " + std::to_string(max_triangles);
    return nullptr;
  }
  bool have_normals = !attrib.normals.empty();
  bool have_uvs = !attrib.texcoords.empty();
  const size_t nv = attrib.vertices.size() / 3;
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    for (const tinyobj::index_t& idx : shape.mesh.indices) {
      if (idx.vertex_index < 0 || size_t(idx.vertex_index) >= nv) {
        *error = path + ": face refers to vertex " +
                 std::to_string(idx.vertex_index + 1) + " of " +
                 std::to_string(nv);
        return nullptr;
      }
      if (idx.normal_index < 0 ||
          size_t(idx.normal_index) * 3 + 2 >= attrib.normals.size()) {
        have_normals = false;
      }
      if (idx.texcoord_index < 0 ||
          size_t(idx.texcoord_index) * 2 + 1 >= attrib.texcoords.size()) {
        have_uvs = false;
      }
    }
  }
  // One output vertex per face corner keeps per-corner normals and UVs.
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    for (const tinyobj::index_t& idx : shape.mesh.indices) {
      const float* v = &attrib.vertices[3 * size_t(idx.vertex_index)];
      glm::vec3 p(v[0], v[1], v[2]);
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        *error = path + ": vertex " + std::to_string(idx.vertex_index + 1) +
                 " has a non-finite coordinate";
        return nullptr;
      }
      mesh->indices.push_back(uint32_t(mesh->positions.size()));
      mesh->positions.push_back(p);
      glm::vec3 n(0.0f);
      if (have_normals) {
        const float* vn = &attrib.normals[3 * size_t(idx.normal_index)];
        n = glm::vec3(vn[0], vn[1], vn[2]);
      }
      mesh->normals.push_back(n);
      glm::vec2 uv(0.0f);
      if (have_uvs) {
        const float* vt = &attrib.texcoords[2 * size_t(idx.texcoord_index)];
        uv = glm::vec2(vt[0], vt[1]);
      }
      mesh->uvs.push_back(uv);
    }
  }
  // Centre and scale to radius 0.9.
  glm::vec3 lo(INFINITY), hi(-INFINITY);
  for (const glm::vec3& p : mesh->positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  const glm::vec3 centre = 0.5f * (lo + hi);
  float radius = 0;
  for (const glm::vec3& p : mesh->positions) {
    radius = std::max(radius, glm::length(p - centre));
  }
  if (!(radius > 0) || !std::isfinite(radius)) {
    *error = path + ": the mesh has no extent";
    return nullptr;
  }
  const float scale = 0.9f / radius;
  for (glm::vec3& p : mesh->positions) p = (p - centre) * scale;

  // Normals: the file's, made unit, or area-weighted smooth normals over
  // vertices that share a position.
  bool need_normals = !have_normals;
  for (glm::vec3& n : mesh->normals) {
    const float len = glm::length(n);
    if (len > 1e-20f && std::isfinite(len)) {
      n /= len;
    } else {
      need_normals = true;
    }
  }
  if (need_normals) {
    std::map<std::tuple<float, float, float>, glm::vec3> accum;
    std::vector<glm::vec3> face(mesh->indices.size() / 3);
    for (size_t f = 0; f < face.size(); ++f) {
      const glm::vec3& a = mesh->positions[mesh->indices[3 * f]];
      const glm::vec3& b = mesh->positions[mesh->indices[3 * f + 1]];
      const glm::vec3& c = mesh->positions[mesh->indices[3 * f + 2]];
      face[f] = glm::cross(b - a, c - a);
      for (int k = 0; k < 3; ++k) {
        const glm::vec3& p = mesh->positions[mesh->indices[3 * f + k]];
        accum[{p.x, p.y, p.z}] += face[f];
      }
    }
    for (size_t i = 0; i < mesh->positions.size(); ++i) {
      glm::vec3& n = mesh->normals[i];
      if (glm::length(n) > 1e-20f && have_normals) continue;
      const glm::vec3& p = mesh->positions[i];
      glm::vec3 s = accum[{p.x, p.y, p.z}];
      const float len = glm::length(s);
      n = len > 1e-30f ? s / len : glm::vec3(0, 0, 1);
    }
  }
  if (!have_uvs) {
    for (size_t i = 0; i < mesh->positions.size(); ++i) {
      mesh->uvs[i] = glm::vec2(0.5f * (mesh->positions[i].x + 1.0f),
                               0.5f * (mesh->positions[i].y + 1.0f));
    }
  }
  mesh->has_file_uvs = have_uvs;
  return mesh;
}

}  // namespace

std::shared_ptr<const Mesh> LoadObjMesh(const std::string& path,
                                        std::string* error,
                                        size_t max_triangles) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const Mesh>> cache;
  {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = cache.find(path);
    if (it != cache.end()) return it->second;
  }
  auto mesh = ReadObj(path, error, max_triangles);
  if (!mesh) return nullptr;
  std::lock_guard<std::mutex> lock(mutex);
  return cache.emplace(path, mesh).first->second;
}

Mesh TessellateObject(ObjectKind kind, int segments) {
  segments = std::max(segments, 3);
  Mesh mesh;
  auto add = [&](glm::vec3 p, glm::vec3 n, glm::vec2 uv) {
    mesh.positions.push_back(p);
    mesh.normals.push_back(glm::normalize(n));
    mesh.uvs.push_back(uv);
    return uint32_t(mesh.positions.size() - 1);
  };
  // A (cols+1) x (rows+1) grid of vertices from a parametric function.
  auto grid = [&](int cols, int rows, auto&& vertex) {
    const uint32_t base = uint32_t(mesh.positions.size());
    for (int j = 0; j <= rows; ++j) {
      for (int i = 0; i <= cols; ++i) {
        vertex(float(i) / cols, float(j) / rows);
      }
    }
    for (int j = 0; j < rows; ++j) {
      for (int i = 0; i < cols; ++i) {
        const uint32_t a = base + j * (cols + 1) + i;
        const uint32_t b = a + 1, c = a + (cols + 1), d = c + 1;
        mesh.indices.insert(mesh.indices.end(), {a, b, d, a, d, c});
      }
    }
  };
  const float pi = float(M_PI);
  switch (kind) {
    case ObjectKind::kPlane:
    case ObjectKind::kMesh:
      // A 4 x 2 quad covering aspects up to 2:1.
      grid(1, 1, [&](float u, float v) {
        add({4.0f * u - 2.0f, 2.0f * v - 1.0f, 0}, {0, 0, 1}, {u, v});
      });
      break;
    case ObjectKind::kCylinder: {
      const float r = 0.8f, h = 0.9f;
      grid(segments, 1, [&](float u, float v) {
        const float phi = 2 * pi * (u - 0.5f);
        const glm::vec3 n(std::sin(phi), 0, std::cos(phi));
        add({r * n.x, h * (2 * v - 1), r * n.z}, n, {u, v});
      });
      for (float side : {1.0f, -1.0f}) {
        const uint32_t centre =
            add({0, side * h, 0}, {0, side, 0}, {0.5f, 0.5f});
        const uint32_t first = uint32_t(mesh.positions.size());
        for (int i = 0; i <= segments; ++i) {
          const float phi = 2 * pi * float(i) / segments;
          add({r * std::sin(phi), side * h, r * std::cos(phi)}, {0, side, 0},
              {0.5f + 0.5f * std::sin(phi), 0.5f + 0.5f * std::cos(phi)});
        }
        for (int i = 0; i < segments; ++i) {
          if (side > 0) {
            mesh.indices.insert(mesh.indices.end(),
                                {centre, first + i + 1, first + i});
          } else {
            mesh.indices.insert(mesh.indices.end(),
                                {centre, first + i, first + i + 1});
          }
        }
      }
      break;
    }
    case ObjectKind::kSphere: {
      const float r = 0.9f;
      grid(segments, segments / 2, [&](float u, float v) {
        const float phi = 2 * pi * (u - 0.5f);
        const float lat = pi * (v - 0.5f);
        const glm::vec3 n(std::cos(lat) * std::sin(phi), std::sin(lat),
                          std::cos(lat) * std::cos(phi));
        add(r * n, n, {u, v});
      });
      break;
    }
    case ObjectKind::kTorus: {
      const float big = 0.6f, small = 0.3f;
      grid(segments, segments / 2, [&](float u, float v) {
        const float a = 2 * pi * (u - 0.5f);
        const float b = 2 * pi * (v - 0.5f);
        const glm::vec3 ring(std::cos(a), std::sin(a), 0);
        const glm::vec3 n = std::cos(b) * ring + glm::vec3(0, 0, std::sin(b));
        add(big * ring + small * n, n, {u, v});
      });
      break;
    }
  }
  return mesh;
}

}  // namespace relief::stimuli
