#include "relief/stimuli/mesh.h"

#include <sys/stat.h>
#include <tiny_obj_loader.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <sstream>
#include <string_view>

#include <glm/geometric.hpp>

#include "relief/base/file.h"
#include "relief/base/format.h"
#include "relief/base/text.h"

namespace relief::stimuli {

namespace {

// One face corner: indices into the file's v, vt and vn lists (0-based),
// -1 where the corner gives none.
struct Corner {
  int32_t v = -1;
  int32_t vt = -1;
  int32_t vn = -1;
};

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) {
    s.remove_prefix(1);
  }
  while (!s.empty() &&
         (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) {
    s.remove_suffix(1);
  }
  return s;
}

// Splits at runs of spaces and tabs, keeping at most `max` tokens (a
// hostile line of millions is not stored).
void Tokens(std::string_view s, std::vector<std::string_view>* out,
            size_t max = 16) {
  out->clear();
  size_t i = 0;
  while (i < s.size() && out->size() < max) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    const size_t start = i;
    while (i < s.size() && s[i] != ' ' && s[i] != '\t') ++i;
    if (i > start) out->push_back(s.substr(start, i - start));
  }
}

// A token for a message: at most 24 characters.
std::string Shown(std::string_view token) {
  std::string out = "'";
  out += ::relief::EscapeOneLine(token.substr(0, 24));
  if (token.size() > 24) out += "...";
  out += '\'';
  return out;
}

// Signed twice-area of triangle (a, b, c) in the plane.
double Cross(const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

// Whether p lies in triangle (a, b, c) of orientation `sign`, edges
// included.
bool InTriangle(const glm::dvec2& p, const glm::dvec2& a, const glm::dvec2& b,
                const glm::dvec2& c, double sign) {
  return sign * Cross(a, b, p) >= 0 && sign * Cross(b, c, p) >= 0 &&
         sign * Cross(c, a, p) >= 0;
}

// Ear clipping of a simple polygon (`sign`: +1 counter-clockwise, -1
// clockwise), testing ears only against the reflex vertices: O(n r) for r
// reflex vertices. A polygon that is not simple still ends: when no ear is
// found in a whole turn, the current vertex is clipped anyway.
void EarClip(const std::vector<glm::dvec2>& p, double sign,
             std::vector<std::array<uint32_t, 3>>* out) {
  const uint32_t n = uint32_t(p.size());
  std::vector<uint32_t> prev(n), next(n);
  std::vector<char> removed(n, 0), reflex(n, 0);
  for (uint32_t i = 0; i < n; ++i) {
    prev[i] = (i + n - 1) % n;
    next[i] = (i + 1) % n;
  }
  auto is_reflex = [&](uint32_t i) {
    return sign * Cross(p[prev[i]], p[i], p[next[i]]) <= 0;
  };
  std::vector<uint32_t> reflex_list;
  for (uint32_t i = 0; i < n; ++i) {
    reflex[i] = is_reflex(i);
    if (reflex[i]) reflex_list.push_back(i);
  }
  auto is_ear = [&](uint32_t i) {
    if (reflex[i]) return false;
    const uint32_t a = prev[i], c = next[i];
    for (uint32_t j : reflex_list) {
      if (removed[j] || !reflex[j] || j == a || j == i || j == c) continue;
      if (p[j] == p[a] || p[j] == p[i] || p[j] == p[c]) continue;
      if (InTriangle(p[j], p[a], p[i], p[c], sign)) return false;
    }
    return true;
  };
  uint32_t remaining = n;
  uint32_t i = 0;
  uint32_t misses = 0;
  while (remaining > 3) {
    if (misses > remaining || is_ear(i)) {
      const uint32_t a = prev[i], c = next[i];
      out->push_back({a, i, c});
      removed[i] = 1;
      next[a] = c;
      prev[c] = a;
      --remaining;
      reflex[a] = is_reflex(a);
      reflex[c] = is_reflex(c);
      misses = 0;
      i = a;
      // Keep the reflex list short as vertices become convex.
      if (reflex_list.size() > 64 && reflex_list.size() > 2 * remaining) {
        std::vector<uint32_t> kept;
        for (uint32_t j : reflex_list) {
          if (!removed[j] && reflex[j]) kept.push_back(j);
        }
        reflex_list.swap(kept);
      }
    } else {
      i = next[i];
      ++misses;
    }
  }
  out->push_back({prev[i], i, next[i]});
}

// The reader: the file read whole within its limit, parsed line by line,
// every number and index checked.
class ObjReader {
 public:
  ObjReader(std::string path, size_t max_triangles)
      : path_(std::move(path)), max_triangles_(max_triangles) {}

  std::shared_ptr<Mesh> Read(std::string* error);

 private:
  bool Fail(const std::string& message) {
    error_ = path_ + ":" + std::to_string(line_) + ": " + message;
    return false;
  }
  bool Numbers(const std::vector<std::string_view>& tokens, size_t lo,
               size_t hi, double* out);
  bool Index(std::string_view token, size_t count, const char* what,
             int32_t* out);
  bool Face(std::string_view rest);
  bool Triangulate(const std::vector<Corner>& face);
  bool Materials(std::string_view rest);
  bool Line(std::string_view line, std::vector<std::string_view>* tokens);
  bool Parse(const std::string& text);
  std::shared_ptr<Mesh> Corners(bool* have_normals, bool* have_uvs);

  std::string path_;
  size_t max_triangles_;
  int64_t line_ = 0;
  std::string error_;
  std::vector<glm::vec3> v_, vn_;
  std::vector<glm::vec2> vt_;
  std::vector<Corner> corners_;  // three per triangle
  std::vector<Corner> face_;
  std::vector<glm::dvec2> polygon_;
  std::vector<std::array<uint32_t, 3>> triangles_;
  int64_t material_bytes_ = 0;
  std::vector<std::string> material_files_;
};

bool ObjReader::Numbers(const std::vector<std::string_view>& tokens, size_t lo,
                        size_t hi, double* out) {
  const size_t n = tokens.size() - 1;
  if (n < lo || n > hi) {
    std::string message = Shown(tokens[0]);
    message += " takes ";
    message += std::to_string(lo);
    if (lo != hi) message += " to " + std::to_string(hi);
    message += " numbers, got " + (n + 1 >= 16 ? "more" : std::to_string(n));
    return Fail(message);
  }
  for (size_t i = 0; i < n; ++i) {
    const std::string_view t = tokens[i + 1];
    double x = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), x);
    if (ec == std::errc::result_out_of_range) {
      return Fail(Shown(t) + " is out of range");
    }
    if (ec != std::errc() || end != t.data() + t.size()) {
      return Fail(Shown(t) + " is not a number");
    }
    // nan and inf parse, but are no coordinates; nor is anything a float
    // cannot hold.
    if (!std::isfinite(x) || std::abs(x) > 1e38) {
      return Fail(Shown(t) + " is not a finite coordinate");
    }
    if (i < 3) out[i] = x;
  }
  return true;
}

bool ObjReader::Index(std::string_view token, size_t count, const char* what,
                      int32_t* out) {
  int64_t i = 0;
  const auto [end, ec] =
      std::from_chars(token.data(), token.data() + token.size(), i);
  if (ec == std::errc::result_out_of_range ||
      (ec == std::errc() && end == token.data() + token.size() &&
       (i > int64_t(count) || i < -int64_t(count) || i == 0))) {
    return Fail("face refers to " + std::string(what) + " " + Shown(token) +
                " of " + std::to_string(count) + " defined so far");
  }
  if (ec != std::errc() || end != token.data() + token.size()) {
    return Fail("face index " + Shown(token) + " is not an integer");
  }
  // OBJ indices are 1-based; negative ones count back from the last.
  *out = int32_t(i > 0 ? i - 1 : int64_t(count) + i);
  return true;
}

bool ObjReader::Face(std::string_view rest) {
  face_.clear();
  const size_t triangles_before = corners_.size() / 3;
  size_t i = 0;
  while (true) {
    while (i < rest.size() && (rest[i] == ' ' || rest[i] == '\t')) ++i;
    if (i >= rest.size()) break;
    const size_t start = i;
    while (i < rest.size() && rest[i] != ' ' && rest[i] != '\t') ++i;
    const std::string_view t = rest.substr(start, i - start);
    if (triangles_before + face_.size() > max_triangles_ + 1) {
      return Fail("more than " + std::to_string(max_triangles_) +
                  " triangles (the limit); this face alone has more than " +
                  std::to_string(face_.size()) + " vertices");
    }
    Corner c;
    const size_t s1 = t.find('/');
    if (!Index(t.substr(0, s1), v_.size(), "vertex", &c.v)) return false;
    if (s1 != std::string_view::npos) {
      const std::string_view rest = t.substr(s1 + 1);
      const size_t s2 = rest.find('/');
      const std::string_view vt = rest.substr(0, s2);
      if (!vt.empty() && !Index(vt, vt_.size(), "texture coordinate", &c.vt)) {
        return false;
      }
      if (s2 != std::string_view::npos &&
          !Index(rest.substr(s2 + 1), vn_.size(), "normal", &c.vn)) {
        return false;
      }
    }
    face_.push_back(c);
  }
  if (face_.size() < 3) return true;  // a point or a line: no surface
  const size_t triangles = triangles_before + (face_.size() - 2);
  if (triangles > max_triangles_) {
    std::string message = "more than " + std::to_string(max_triangles_) +
                          " triangles (the limit)";
    if (face_.size() > 3) {
      message +=
          "; this face alone has " + std::to_string(face_.size()) + " vertices";
    }
    return Fail(message);
  }
  return Triangulate(face_);
}

bool ObjReader::Triangulate(const std::vector<Corner>& f) {
  const size_t n = f.size();
  auto emit = [&](size_t a, size_t b, size_t c) {
    corners_.push_back(f[a]);
    corners_.push_back(f[b]);
    corners_.push_back(f[c]);
  };
  if (n == 3) {
    emit(0, 1, 2);
    return true;
  }
  if (n == 4) {
    // Along the shorter diagonal (as tinyobjloader does).
    const glm::vec3 d02 = v_[size_t(f[2].v)] - v_[size_t(f[0].v)];
    const glm::vec3 d13 = v_[size_t(f[3].v)] - v_[size_t(f[1].v)];
    if (glm::dot(d02, d02) < glm::dot(d13, d13)) {
      emit(0, 1, 2);
      emit(0, 2, 3);
    } else {
      emit(0, 1, 3);
      emit(1, 2, 3);
    }
    return true;
  }
  // Project onto the plane of the polygon's Newell normal (its dominant
  // axis dropped) and decide convexity in O(n).
  glm::dvec3 normal(0.0);
  for (size_t i = 0; i < n; ++i) {
    const glm::dvec3 a(v_[size_t(f[i].v)]);
    const glm::dvec3 b(v_[size_t(f[(i + 1) % n].v)]);
    normal += glm::dvec3((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x),
                         (a.x - b.x) * (a.y + b.y));
  }
  const glm::dvec3 m = glm::abs(normal);
  const int drop = m.x >= m.y && m.x >= m.z ? 0 : (m.y >= m.z ? 1 : 2);
  polygon_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const glm::dvec3 q(v_[size_t(f[i].v)]);
    polygon_[i] = drop == 0   ? glm::dvec2(q.y, q.z)
                  : drop == 1 ? glm::dvec2(q.z, q.x)
                              : glm::dvec2(q.x, q.y);
  }
  const double sign = normal[drop] >= 0 ? 1.0 : -1.0;
  // A fan from vertex 0 triangulates the polygon when its triangles do not
  // overlap: every one turns the same way (so their areas add up to the
  // polygon's) and together they turn less than once around vertex 0.
  // Convex faces pass; so do huge, nearly straight-edged faces whose float
  // vertices zig-zag by a rounding error, since only the area that
  // overlaps counts (at most a millionth of the face's).
  double signed_sum = 0, absolute_sum = 0, turn = 0;
  for (size_t i = 1; i + 1 < n; ++i) {
    const glm::dvec2 a = polygon_[i] - polygon_[0];
    const glm::dvec2 b = polygon_[i + 1] - polygon_[0];
    const double area = a.x * b.y - a.y * b.x;
    signed_sum += area;
    absolute_sum += std::abs(area);
    turn += std::atan2(area, glm::dot(a, b));
  }
  if (absolute_sum <= std::abs(signed_sum) * (1 + 1e-6) &&
      std::abs(turn) < 2 * M_PI - 1e-6) {
    for (size_t i = 1; i + 1 < n; ++i) emit(0, i, i + 1);
    return true;
  }
  if (n > kMaxNonConvexFaceVertices) {
    return Fail("a face of " + std::to_string(n) +
                " vertices that is not convex; faces that are not convex may "
                "have at most " +
                std::to_string(kMaxNonConvexFaceVertices) +
                " vertices (split it, or triangulate it before export)");
  }
  triangles_.clear();
  EarClip(polygon_, sign, &triangles_);
  for (const auto& t : triangles_) emit(t[0], t[1], t[2]);
  return true;
}

bool ObjReader::Materials(std::string_view rest) {
  // Relief shades with the protocol's texture, not the file's materials,
  // but the files an OBJ names are read as carefully as the OBJ itself.
  std::vector<std::string_view> names;
  Tokens(rest, &names);
  const std::filesystem::path dir = std::filesystem::path(path_).parent_path();
  for (std::string_view name : names) {
    const std::string file = (dir / std::string(name)).string();
    if (std::find(material_files_.begin(), material_files_.end(), file) !=
        material_files_.end()) {
      continue;
    }
    material_files_.push_back(file);
    std::error_code ec;
    if (!std::filesystem::exists(file, ec)) continue;  // as other readers do
    Result<std::string> text = ::relief::ReadFile(
        file, kMaxMaterialBytes - material_bytes_, "material file");
    if (!text.ok()) {
      return Fail(
          "mtllib: " + text.status().message() +
          (material_bytes_ > 0 ? " (for all material files together)" : ""));
    }
    material_bytes_ += int64_t(text->size());
    std::istringstream stream(*text);
    std::map<std::string, int> map;
    std::vector<tinyobj::material_t> materials;
    std::string warning, mtl_error;
    tinyobj::LoadMtl(&map, &materials, &stream, &warning, &mtl_error);
  }
  return true;
}

// One line of the file, without its comment and surrounding blanks.
bool ObjReader::Line(std::string_view line,
                     std::vector<std::string_view>* tokens) {
  if (line.substr(0, 7) == "mtllib " || line.substr(0, 7) == "mtllib\t") {
    return Materials(line.substr(7));
  }
  if (line.size() > 1 && line[0] == 'f' &&
      (line[1] == ' ' || line[1] == '\t')) {
    return Face(line.substr(2));
  }
  Tokens(line, tokens);
  const std::string_view key = (*tokens)[0];
  double x[3] = {0, 0, 0};
  bool ok = true;
  if (key == "v") {
    // x y z, then an optional w or r g b (ignored).
    ok = Numbers(*tokens, 3, 6, x);
    if (ok) v_.emplace_back(float(x[0]), float(x[1]), float(x[2]));
  } else if (key == "vt") {
    ok = Numbers(*tokens, 1, 3, x);
    if (ok) vt_.emplace_back(float(x[0]), float(x[1]));
  } else if (key == "vn") {
    ok = Numbers(*tokens, 3, 3, x);
    if (ok) vn_.emplace_back(float(x[0]), float(x[1]), float(x[2]));
  }
  // Anything else (o, g, s, usemtl, l, p, curves) shapes no triangle.
  if (ok && (v_.size() > kMaxObjVertices || vt_.size() > kMaxObjVertices ||
             vn_.size() > kMaxObjVertices)) {
    ok = Fail("more than " + std::to_string(kMaxObjVertices) +
              " vertices, texture coordinates or normals");
  }
  return ok;
}

bool ObjReader::Parse(const std::string& text) {
  std::vector<std::string_view> tokens;
  size_t pos = 0;
  bool ok = true;
  while (ok && pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    ++line_;
    const size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    line = Trim(line);
    if (line.empty()) continue;
    ok = Line(line, &tokens);
  }
  return ok;
}

// One output vertex per face corner (which keeps per-corner normals and
// UVs); normals and UVs where every corner has one.
std::shared_ptr<Mesh> ObjReader::Corners(bool* have_normals, bool* have_uvs) {
  *have_normals = !vn_.empty();
  *have_uvs = !vt_.empty();
  for (const Corner& c : corners_) {
    if (c.vn < 0) *have_normals = false;
    if (c.vt < 0) *have_uvs = false;
  }
  auto mesh = std::make_shared<Mesh>();
  mesh->positions.reserve(corners_.size());
  mesh->normals.reserve(corners_.size());
  mesh->uvs.reserve(corners_.size());
  mesh->indices.reserve(corners_.size());
  for (const Corner& c : corners_) {
    mesh->indices.push_back(uint32_t(mesh->positions.size()));
    mesh->positions.push_back(v_[size_t(c.v)]);
    mesh->normals.push_back(*have_normals ? vn_[size_t(c.vn)]
                                          : glm::vec3(0.0f));
    mesh->uvs.push_back(*have_uvs ? vt_[size_t(c.vt)] : glm::vec2(0.0f));
  }
  std::vector<Corner>().swap(corners_);
  return mesh;
}

// Centres the mesh and scales it to radius 0.9; false where it has no
// finite extent.
bool Normalize(Mesh* mesh) {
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
  if (!(radius > 0) || !std::isfinite(radius)) return false;
  const float scale = 0.9f / radius;
  for (glm::vec3& p : mesh->positions) p = (p - centre) * scale;
  return true;
}

// `v` made unit length, in double: a float's square underflows into the
// denormals (and loses its precision) below about 1e-19, and the result
// would not be unit length (found by tests/fuzz/obj_fuzzer).
bool Unit(const glm::vec3& v, glm::vec3* out) {
  const glm::dvec3 d(v);
  const double len = glm::length(d);
  if (!(len > 1e-35) || !std::isfinite(len)) return false;
  *out = glm::vec3(d / len);
  return true;
}

// Normals: the file's, made unit, or area-weighted smooth normals over
// vertices that share a position.
void SetNormals(bool have_normals, Mesh* mesh) {
  bool need_normals = !have_normals;
  for (glm::vec3& n : mesh->normals) {
    if (!Unit(n, &n)) need_normals = true;
  }
  if (!need_normals) return;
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
    if (have_normals && Unit(n, &n)) continue;
    const glm::vec3& p = mesh->positions[i];
    if (!Unit(accum[{p.x, p.y, p.z}], &n)) n = glm::vec3(0, 0, 1);
  }
}

std::shared_ptr<Mesh> ObjReader::Read(std::string* error) {
  Result<std::string> read =
      ::relief::ReadFile(path_, kMaxObjFileBytes, "mesh");
  if (!read.ok()) {
    *error = read.status().message();
    return nullptr;
  }
  if (!Parse(*read)) {
    *error = error_;
    return nullptr;
  }
  if (corners_.empty()) {
    *error = path_ + ": the OBJ file has no faces";
    return nullptr;
  }
  bool have_normals = false, have_uvs = false;
  std::shared_ptr<Mesh> mesh = Corners(&have_normals, &have_uvs);
  if (!Normalize(mesh.get())) {
    *error = path_ + ": the mesh has no extent";
    return nullptr;
  }
  SetNormals(have_normals, mesh.get());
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
                                        size_t max_triangles, bool use_cache,
                                        MeshCache* cache) {
  if (!use_cache) return ObjReader(path, max_triangles).Read(error);
  MeshCache& meshes = cache ? *cache : Caches::Default().meshes();
  // Keyed by the file's identity as well as its path, so that an edited
  // file is read again; and by the limit it was read under.
  std::string key;
  if (const std::optional<std::string> stamp = FileStamp(path)) {
    key = path + '\0' + *stamp + ':' + std::to_string(max_triangles);
    if (auto hit = meshes.Find(key)) return *hit;
  }
  std::shared_ptr<const Mesh> mesh = ObjReader(path, max_triangles).Read(error);
  if (!mesh || key.empty()) return mesh;
  return meshes.Insert(key, std::move(mesh));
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
