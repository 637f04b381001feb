#include "relief/stimuli_gl/renderer.h"

#include <epoxy/gl.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <tuple>
#include <utility>

#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

#include "internal/gl_objects.h"
#include "internal/mipmap.h"
#include "internal/shaders.h"
#include "relief/base/check.h"
#include "relief/stimuli/tables.h"

namespace relief::stimuli::gl {

using internal::GlBuffer;
using internal::GlFramebuffer;
using internal::GlProgram;
using internal::GlRenderbuffer;
using internal::GlTexture;
using internal::GlVertexArray;
using internal::ProgramKey;
using internal::Surface;

std::string_view FilterName(Filter filter) {
  return filter == Filter::kMipmap ? "mipmap" : "nearest";
}

std::optional<Filter> ParseFilter(std::string_view name) {
  if (name == "nearest") return Filter::kNearest;
  if (name == "mipmap") return Filter::kMipmap;
  return std::nullopt;
}

bool GlRenderOptions::IsValid(std::string* why) const {
  why = ReasonSink(why);
  if (!(max_anisotropy >= 1.0f && max_anisotropy <= 64.0f)) {
    *why = "max anisotropy = " + std::to_string(max_anisotropy) +
           " is outside [1, 64]";
    return false;
  }
  if (tessellation_segments < 3 || tessellation_segments > 4096) {
    *why = "tessellation segments = " + std::to_string(tessellation_segments) +
           " is outside [3, 4096]";
    return false;
  }
  return true;
}

// ---------------------------------------------------------------- targets

struct GlTarget::Impl {
  int width = 0;
  int height = 0;
  TargetFormat format = TargetFormat::kFloat32;
  GlFramebuffer fbo;
  GlRenderbuffer color;
  GlRenderbuffer depth;
};

GlTarget::GlTarget(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GlTarget::~GlTarget() = default;

std::unique_ptr<GlTarget> GlTarget::Create(int width, int height,
                                           TargetFormat format,
                                           std::string* error) {
  GLint max_size = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  GLint max_viewport[2] = {0, 0};
  glGetIntegerv(GL_MAX_VIEWPORT_DIMS, max_viewport);
  const int limit = std::min({max_size, max_viewport[0], max_viewport[1]});
  if (width < 1 || height < 1 || width > limit || height > limit) {
    *error = "framebuffer " + std::to_string(width) + "x" +
             std::to_string(height) + " is outside 1x1 to " +
             std::to_string(limit) + "x" + std::to_string(limit) +
             " (the GL's limit)";
    return nullptr;
  }
  auto impl = std::make_unique<Impl>();
  impl->width = width;
  impl->height = height;
  impl->format = format;
  impl->fbo = internal::MakeFramebuffer();
  impl->color = internal::MakeRenderbuffer();
  impl->depth = internal::MakeRenderbuffer();
  glBindRenderbuffer(GL_RENDERBUFFER, impl->color.get());
  glRenderbufferStorage(
      GL_RENDERBUFFER, format == TargetFormat::kFloat32 ? GL_RGBA32F : GL_RGBA8,
      width, height);
  glBindRenderbuffer(GL_RENDERBUFFER, impl->depth.get());
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
  glBindRenderbuffer(GL_RENDERBUFFER, 0);
  glBindFramebuffer(GL_FRAMEBUFFER, impl->fbo.get());
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0,
                            GL_RENDERBUFFER, impl->color.get());
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT,
                            GL_RENDERBUFFER, impl->depth.get());
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  const std::string what =
      "framebuffer " + std::to_string(width) + "x" + std::to_string(height);
  if (!internal::CheckGlError(what, error)) return nullptr;
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    char buf[64];
    std::snprintf(buf, sizeof buf, " is incomplete (status 0x%04x)", status);
    *error = what + buf;
    return nullptr;
  }
  return std::unique_ptr<GlTarget>(new GlTarget(std::move(impl)));
}

int GlTarget::width() const { return impl_->width; }
int GlTarget::height() const { return impl_->height; }
TargetFormat GlTarget::format() const { return impl_->format; }
unsigned GlTarget::framebuffer() const { return impl_->fbo.get(); }

bool GlTarget::ReadRgba(std::vector<float>* rgba, std::string* error) const {
  const int w = impl_->width, h = impl_->height;
  std::vector<float> raw(size_t(w) * h * 4);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, impl_->fbo.get());
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glPixelStorei(GL_PACK_ROW_LENGTH, 0);
  glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, raw.data());
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  if (!internal::CheckGlError("reading the framebuffer back", error)) {
    return false;
  }
  // GL's row 0 is the bottom row; the image's row 0 is the top.
  rgba->resize(raw.size());
  const size_t row = size_t(w) * 4;
  for (int y = 0; y < h; ++y) {
    std::copy_n(raw.data() + size_t(h - 1 - y) * row, row,
                rgba->data() + size_t(y) * row);
  }
  return true;
}

// --------------------------------------------------------------- renderer

namespace {

constexpr size_t kMaxTextures = 8;
constexpr size_t kMaxMeshes = 8;
// Render reads large images back in tiles of at most this many samples a
// side, so that memory stays bounded whatever the size.
constexpr int kTileSamples = 2048;

struct Locations {
  GLint viewport, aspect, perspective, distance, rot, inv_rot, light, skip_cos,
      mapping, per_unit, scale, tex_size, offset_frac, offset_int, tile,
      axis_texels;
};

struct ProgramEntry {
  GlProgram program;
  Locations loc{};
};

// The parameters a table depends on, as in stimuli/tables.cc's cache.
struct AbKey {
  double s = -1;
  Profile profile = Profile::kPaper;
  Fiducial::Kind kind = Fiducial::Kind::kMedian;
  double value = 0;
  bool operator==(const AbKey& o) const {
    return s == o.s && profile == o.profile && kind == o.kind &&
           value == o.value;
  }
};

struct TextureEntry {
  int width = 0, height = 0;
  bool color = false;
  uint64_t last_use = 0;
  GlTexture t;  // R32F
  bool t_mipmapped = false;
  GlTexture gain;   // RGB32F, colour
  GlTexture t_rgb;  // RGB32F gain * t, mip-mapped, colour
  // 2.5d
  std::shared_ptr<const ShadingTables> ab_tables;
  AbKey ab_key;
  GlTexture ab;  // RG32F
  bool ab_mipmapped = false;
  GlTexture a_rgb, b_rgb;  // RGB32F, mip-mapped, colour
  // blackshot
  std::shared_ptr<const ShadingTables> black_tables;
  double black_roughness = -1;
  GlTexture black;  // R32F
};

struct MeshEntry {
  std::shared_ptr<const Mesh> mesh;
  uint64_t last_use = 0;
  GlVertexArray vao;
  GlBuffer vbo, ibo;
  GLsizei index_count = 0;
};

// The texel index along one axis for each sample column (or row) of an
// unrotated orthographic view, computed in double exactly as
// stimuli/internal/geometry.cc does (PlanePoint, then TexelMapper).
struct AxisTable {
  std::tuple<int, double, double, double, int, bool> key{-1, 0, 0, 0, 0, false};
  GlTexture texture;
};

int64_t WrapIndex(double coord, int n) {
  const double f = std::floor(coord);
  const double m = f - n * std::floor(f / n);
  return std::clamp<int64_t>(static_cast<int64_t>(m), 0, n - 1);
}

// columns: x = (q.x + aspect) per_unit + ox, q.x = ((X + .5) / n 2 - 1) aspect;
// rows: y = (1 - q.y) per_unit + oy, q.y = 1 - ((Y + .5) / n) 2.
void PrepareAxisTable(AxisTable* table, bool columns, int n, double aspect,
                      double per_unit, double offset, int texels) {
  const auto key =
      std::make_tuple(n, aspect, per_unit, offset, texels, columns);
  if (table->texture && table->key == key) return;
  const int width = std::min(n, 4096), height = (n + 4095) / 4096;
  std::vector<int32_t> index(size_t(width) * height, 0);
  for (int i = 0; i < n; ++i) {
    const double sample = i + 0.5;
    double coord;
    if (columns) {
      const double qx = ((sample / n) * 2.0 - 1.0) * aspect;
      coord = (qx + aspect) * per_unit + offset;
    } else {
      const double qy = 1.0 - (sample / n) * 2.0;
      coord = (1.0 - qy) * per_unit + offset;
    }
    index[i] = int32_t(WrapIndex(coord, texels));
  }
  if (!table->texture) table->texture = internal::MakeTexture();
  glBindTexture(GL_TEXTURE_2D, table->texture.get());
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_R32I, width, height, 0, GL_RED_INTEGER,
               GL_INT, index.data());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glBindTexture(GL_TEXTURE_2D, 0);
  table->key = key;
}

glm::dmat3 Rotation(const SceneOptions& scene) {
  // As stimuli/internal/geometry.cc: about x first, then about y.
  const double ax = scene.rotate_x_deg * M_PI / 180.0;
  const double ay = scene.rotate_y_deg * M_PI / 180.0;
  const glm::dmat3 rx(1, 0, 0, 0, std::cos(ax), std::sin(ax), 0, -std::sin(ax),
                      std::cos(ax));
  const glm::dmat3 ry(std::cos(ay), 0, -std::sin(ay), 0, 1, 0, std::sin(ay), 0,
                      std::cos(ay));
  return ry * rx;
}

void SetMat3(GLint loc, const glm::dmat3& m) {
  float v[9];
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) v[c * 3 + r] = static_cast<float>(m[c][r]);
  }
  glUniformMatrix3fv(loc, 1, GL_FALSE, v);
}

// Uploads level 0 (and, with `mips`, the whole chain) of a float texture.
void UploadFloatTexture(GLuint tex, GLenum internal_format, GLenum format,
                        int channels, int w, int h, const float* data,
                        bool mips) {
  glBindTexture(GL_TEXTURE_2D, tex);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  glTexImage2D(GL_TEXTURE_2D, 0, internal_format, w, h, 0, format, GL_FLOAT,
               data);
  int levels = 0;
  if (mips) {
    const std::vector<internal::MipLevel> chain =
        internal::BuildMipChain(w, h, channels, data);
    for (const internal::MipLevel& level : chain) {
      ++levels;
      glTexImage2D(GL_TEXTURE_2D, levels, internal_format, level.width,
                   level.height, 0, format, GL_FLOAT, level.data.data());
    }
  }
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_BASE_LEVEL, 0);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, levels);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER,
                  mips ? GL_LINEAR_MIPMAP_LINEAR : GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
  glBindTexture(GL_TEXTURE_2D, 0);
}

// A region of the sample grid: columns [x0, x0 + w), rows [y0, y0 + h)
// counted from the top, of a full grid of full_w x full_h samples.
struct Region {
  int x0 = 0, y0 = 0, w = 0, h = 0;
  int full_w = 0, full_h = 0;
};

}  // namespace

struct GlRenderer::Impl {
  Caches* caches = nullptr;  // shading tables and meshes; nullptr: Default()
  GlVertexArray empty_vao;
  std::map<ProgramKey, ProgramEntry> programs;
  std::map<uint64_t, TextureEntry> textures;
  std::map<const Mesh*, MeshEntry> meshes;
  std::map<std::pair<int, int>, std::shared_ptr<const Mesh>> tessellations;
  std::unique_ptr<GlTarget> tile_target;
  AxisTable col_table, row_table;
  GlCounters counters;
  GLint max_texture_size = 0;
  float max_anisotropy = 1.0f;  // 1: the GL has no anisotropic filtering
  uint64_t clock = 0;

  TableCache& table_cache() { return Caches::Or(caches).tables(); }

  bool GetProgram(const ProgramKey& key, const ProgramEntry** out,
                  std::string* error) {
    auto it = programs.find(key);
    if (it == programs.end()) {
      ProgramEntry entry;
      if (!internal::BuildProgram("GL program " + internal::ProgramName(key),
                                  internal::VertexSource(key),
                                  internal::FragmentSource(key), &entry.program,
                                  error)) {
        return false;
      }
      const GLuint p = entry.program.get();
      auto loc = [&](const char* name) {
        return glGetUniformLocation(p, name);
      };
      entry.loc = Locations{
          loc("u_viewport"),    loc("u_aspect"),     loc("u_perspective"),
          loc("u_distance"),    loc("u_rot"),        loc("u_inv_rot"),
          loc("u_light"),       loc("u_skip_cos"),   loc("u_mapping"),
          loc("u_per_unit"),    loc("u_scale"),      loc("u_tex_size"),
          loc("u_offset_frac"), loc("u_offset_int"), loc("u_tile"),
          loc("u_axis_texels")};
      glUseProgram(p);
      const std::pair<const char*, int> samplers[] = {
          {"u_t", internal::kUnitT},
          {"u_ab", internal::kUnitAB},
          {"u_black", internal::kUnitBlack},
          {"u_gain", internal::kUnitGain},
          {"u_t_rgb", internal::kUnitTRgb},
          {"u_a_rgb", internal::kUnitARgb},
          {"u_b_rgb", internal::kUnitBRgb},
          {"u_col_texel", internal::kUnitColTexel},
          {"u_row_texel", internal::kUnitRowTexel}};
      for (const auto& [name, unit] : samplers) glUniform1i(loc(name), unit);
      glUseProgram(0);
      if (!internal::CheckGlError("GL program " + internal::ProgramName(key),
                                  error)) {
        return false;
      }
      ++counters.programs_compiled;
      it = programs.emplace(key, std::move(entry)).first;
    }
    *out = &it->second;
    return true;
  }

  // The cache entry of `texture`, made (evicting the least recently used
  // where the cache is full) if it has none.
  TextureEntry& EntryFor(const TexturePtr& texture) {
    auto it = textures.find(texture->id());
    if (it == textures.end()) {
      if (textures.size() >= kMaxTextures) {
        auto oldest = std::min_element(
            textures.begin(), textures.end(), [](const auto& a, const auto& b) {
              return a.second.last_use < b.second.last_use;
            });
        textures.erase(oldest);
      }
      it = textures.emplace(texture->id(), TextureEntry{}).first;
      it->second.width = texture->width();
      it->second.height = texture->height();
      it->second.color = texture->is_color();
    }
    it->second.last_use = ++clock;
    return it->second;
  }

  // t and the colour gains (the same in every mode's tables), computed when
  // first asked for.
  struct BaseTables {
    const TexturePtr& texture;
    ShadingParams diffuse;
    TableCache* cache;
    std::shared_ptr<const ShadingTables> tables;
    const ShadingTables& Get() {
      if (!tables) tables = GetShadingTables(texture, diffuse, cache);
      return *tables;
    }
  };

  // t and the colour gains uploaded: once per texture, and once more with
  // mip levels when first filtered.
  void UploadBase(TextureEntry& e, const ShadingParams& shading, bool mipmap,
                  BaseTables* base) {
    const int w = e.width, h = e.height;
    const bool color = e.color;
    const bool want_t_mips = mipmap && (shading.mode == Mode::kWarp ||
                                        shading.mode == Mode::kDiffuse);
    if (e.t && !(want_t_mips && !e.t_mipmapped)) return;
    const bool first = !e.t;
    if (first) e.t = internal::MakeTexture();
    std::vector<float> expanded;
    const std::vector<float>& t =
        base->Get().PerTexelT(*base->texture, &expanded);
    UploadFloatTexture(e.t.get(), GL_R32F, GL_RED, 1, w, h, t.data(),
                       want_t_mips && !color);
    if (color && first) {
      e.gain = internal::MakeTexture();
      UploadFloatTexture(e.gain.get(), GL_RGB32F, GL_RGB, 3, w, h,
                         base->Get().color_gain.data(), false);
    }
    if (color && want_t_mips) {
      const std::vector<float>& gain = base->Get().color_gain;
      std::vector<float> rgb(gain.size());
      for (size_t i = 0; i < t.size(); ++i) {
        for (int c = 0; c < 3; ++c) rgb[3 * i + c] = gain[3 * i + c] * t[i];
      }
      e.t_rgb = internal::MakeTexture();
      UploadFloatTexture(e.t_rgb.get(), GL_RGB32F, GL_RGB, 3, w, h, rgb.data(),
                         true);
    }
    if (want_t_mips) {
      e.t_mipmapped = true;
      ++counters.mipmap_uploads;
    }
    if (first) ++counters.texture_uploads;
  }

  // The 2.5D tables (a, b) for `shading`, uploaded where the entry's are
  // for other parameters or lack the mip levels asked for.
  void UploadAb(const TexturePtr& texture, TextureEntry& e,
                const ShadingParams& shading, bool mipmap, BaseTables* base) {
    const int w = e.width, h = e.height;
    const bool color = e.color;
    const AbKey key{shading.s, shading.profile, shading.fiducial.kind,
                    shading.fiducial.kind == Fiducial::Kind::kValue
                        ? shading.fiducial.value
                        : 0.0};
    const bool fresh = !e.ab || !(e.ab_key == key);
    if (!fresh && !(mipmap && !e.ab_mipmapped)) return;
    if (fresh) e.ab_tables = GetShadingTables(texture, shading, &table_cache());
    if (!e.ab) e.ab = internal::MakeTexture();
    const std::vector<float> ab = e.ab_tables->AbFloat(*texture);
    UploadFloatTexture(e.ab.get(), GL_RG32F, GL_RG, 2, w, h, ab.data(),
                       mipmap && !color);
    e.ab_mipmapped = mipmap;
    e.ab_key = key;
    if (mipmap && color) {
      const std::vector<float>& gain = base->Get().color_gain;
      std::vector<float> a(gain.size()), b(gain.size());
      for (size_t i = 0; i < ab.size() / 2; ++i) {
        for (int c = 0; c < 3; ++c) {
          a[3 * i + c] = gain[3 * i + c] * ab[2 * i];
          b[3 * i + c] = gain[3 * i + c] * ab[2 * i + 1];
        }
      }
      e.a_rgb = internal::MakeTexture();
      e.b_rgb = internal::MakeTexture();
      UploadFloatTexture(e.a_rgb.get(), GL_RGB32F, GL_RGB, 3, w, h, a.data(),
                         true);
      UploadFloatTexture(e.b_rgb.get(), GL_RGB32F, GL_RGB, 3, w, h, b.data(),
                         true);
    }
    if (mipmap) ++counters.mipmap_uploads;
    if (fresh) ++counters.table_uploads;
  }

  // The blackshot clipping cosines for `shading`'s roughness.
  void UploadBlackshot(const TexturePtr& texture, TextureEntry& e,
                       const ShadingParams& shading) {
    if (e.black && e.black_roughness == shading.roughness) return;
    e.black_tables = GetShadingTables(texture, shading, &table_cache());
    if (!e.black) e.black = internal::MakeTexture();
    std::vector<float> expanded;
    const std::vector<float>& black_cos =
        e.black_tables->PerTexelBlackCos(*texture, &expanded);
    UploadFloatTexture(e.black.get(), GL_R32F, GL_RED, 1, e.width, e.height,
                       black_cos.data(), false);
    e.black_roughness = shading.roughness;
    ++counters.table_uploads;
  }

  // The texture's GL tables for `shading`, uploaded if needed; the mode's
  // skip cosine and warnings.
  bool PrepareTexture(const TexturePtr& texture, const ShadingParams& shading,
                      bool mipmap, TextureEntry** out, float* skip_cos,
                      std::vector<std::string>* warnings, std::string* error) {
    const int w = texture->width(), h = texture->height();
    if (w > max_texture_size || h > max_texture_size) {
      *error = texture->name() + ": " + std::to_string(w) + "x" +
               std::to_string(h) + " texels exceed GL_MAX_TEXTURE_SIZE " +
               std::to_string(max_texture_size);
      return false;
    }
    TextureEntry& e = EntryFor(texture);
    BaseTables base{texture, shading, &table_cache(), nullptr};
    base.diffuse.mode = Mode::kDiffuse;
    UploadBase(e, shading, mipmap, &base);
    warnings->clear();
    switch (shading.mode) {
      case Mode::kWarp:
        *skip_cos = -2.0f;  // never skipped
        break;
      case Mode::kDiffuse:
        *skip_cos = base.Get().skip_cos;
        break;
      case Mode::k25D:
        UploadAb(texture, e, shading, mipmap, &base);
        *skip_cos = e.ab_tables->skip_cos;
        *warnings = e.ab_tables->warnings;
        break;
      case Mode::kBlackshot:
        UploadBlackshot(texture, e, shading);
        *skip_cos = e.black_tables->skip_cos;
        *warnings = e.black_tables->warnings;
        break;
      case Mode::kPhysical:  // refused by ShadingParams::IsValid
        *error = "mode 'physical' is not a shading model";
        return false;
    }
    if (!internal::CheckGlError(texture->name() + ": uploading its tables",
                                error)) {
      textures.erase(texture->id());
      return false;
    }
    *out = &e;
    return true;
  }

  bool PrepareMesh(const SceneOptions& scene, const GlRenderOptions& gl,
                   MeshEntry** out, std::string* error) {
    std::shared_ptr<const Mesh> mesh;
    if (scene.object == ObjectKind::kMesh) {
      mesh = gl.mesh;
      if (!mesh) {
        mesh = LoadObjMesh(scene.mesh_path, error, kMaxObjTriangles, true,
                           &Caches::Or(caches).meshes());
        if (!mesh) return false;
      }
    } else {
      const auto key =
          std::make_pair(int(scene.object), gl.tessellation_segments);
      auto& slot = tessellations[key];
      if (!slot) {
        slot = std::make_shared<const Mesh>(
            TessellateObject(scene.object, gl.tessellation_segments));
      }
      mesh = slot;
    }
    auto it = meshes.find(mesh.get());
    if (it == meshes.end()) {
      if (mesh->positions.size() != mesh->normals.size() ||
          mesh->positions.size() != mesh->uvs.size()) {
        *error = "mesh with mismatched positions, normals and UVs";
        return false;
      }
      for (uint32_t i : mesh->indices) {
        if (i >= mesh->positions.size()) {
          *error = "mesh index " + std::to_string(i) + " out of range";
          return false;
        }
      }
      if (mesh->indices.size() > size_t(INT32_MAX)) {
        *error = "mesh with more than 2^31 indices";
        return false;
      }
      if (meshes.size() >= kMaxMeshes) {
        auto oldest = std::min_element(
            meshes.begin(), meshes.end(), [](const auto& a, const auto& b) {
              return a.second.last_use < b.second.last_use;
            });
        meshes.erase(oldest);
      }
      MeshEntry entry;
      entry.mesh = mesh;
      std::vector<float> vertices;
      vertices.reserve(mesh->positions.size() * 8);
      for (size_t i = 0; i < mesh->positions.size(); ++i) {
        const glm::vec3& p = mesh->positions[i];
        const glm::vec3& n = mesh->normals[i];
        const glm::vec2& uv = mesh->uvs[i];
        vertices.insert(vertices.end(),
                        {p.x, p.y, p.z, n.x, n.y, n.z, uv.x, uv.y});
      }
      entry.vao = internal::MakeVertexArray();
      entry.vbo = internal::MakeBuffer();
      entry.ibo = internal::MakeBuffer();
      glBindVertexArray(entry.vao.get());
      glBindBuffer(GL_ARRAY_BUFFER, entry.vbo.get());
      glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertices.size() * sizeof(float)),
                   vertices.data(), GL_STATIC_DRAW);
      glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, entry.ibo.get());
      glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                   GLsizeiptr(mesh->indices.size() * sizeof(uint32_t)),
                   mesh->indices.data(), GL_STATIC_DRAW);
      const GLsizei stride = 8 * sizeof(float);
      glEnableVertexAttribArray(0);
      glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, nullptr);
      glEnableVertexAttribArray(1);
      glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride,
                            reinterpret_cast<const void*>(3 * sizeof(float)));
      glEnableVertexAttribArray(2);
      glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, stride,
                            reinterpret_cast<const void*>(6 * sizeof(float)));
      glBindVertexArray(0);
      glBindBuffer(GL_ARRAY_BUFFER, 0);
      entry.index_count = GLsizei(mesh->indices.size());
      if (!internal::CheckGlError("uploading the mesh", error)) return false;
      ++counters.mesh_uploads;
      it = meshes.emplace(mesh.get(), std::move(entry)).first;
    }
    it->second.last_use = ++clock;
    *out = &it->second;
    return true;
  }

  // The program that draws `texture` for `options`. `contract`: the plane
  // contract applies.
  static ProgramKey KeyFor(const TexturePtr& texture,
                           const RenderOptions& options,
                           const GlRenderOptions& gl, bool contract) {
    const SceneOptions& scene = options.scene;
    ProgramKey key;
    key.mode = options.shading.mode;
    key.color = texture->is_color();
    if (contract) {
      key.surface = Surface::kPlaneContract;
    } else if (scene.object == ObjectKind::kMesh ||
               gl.geometry == Geometry::kTessellated) {
      key.surface = Surface::kMesh;
    } else {
      switch (scene.object) {
        case ObjectKind::kPlane:
          key.surface = Surface::kPlane;
          break;
        case ObjectKind::kCylinder:
          key.surface = Surface::kCylinder;
          break;
        case ObjectKind::kSphere:
          key.surface = Surface::kSphere;
          break;
        case ObjectKind::kTorus:
          key.surface = Surface::kTorus;
          break;
        case ObjectKind::kMesh:
          key.surface = Surface::kMesh;
          break;
      }
    }
    key.mipmap = gl.filter == Filter::kMipmap &&
                 options.shading.mode != Mode::kBlackshot &&
                 key.surface != Surface::kPlaneContract;
    return key;
  }

  // State: everything a draw depends on, set explicitly; `target` bound and
  // cleared to `background`, depth testing only for meshes.
  static void ResetDrawState(const GlTarget& target, double background,
                             bool depth_test) {
    glBindFramebuffer(GL_FRAMEBUFFER, target.framebuffer());
    glViewport(0, 0, target.width(), target.height());
    glDisable(GL_BLEND);
    glDisable(GL_SCISSOR_TEST);
    glDisable(GL_CULL_FACE);
    glDisable(GL_STENCIL_TEST);
    glDisable(GL_DITHER);
    glDisable(GL_FRAMEBUFFER_SRGB);
    glDisable(GL_POLYGON_OFFSET_FILL);
    glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glDepthMask(GL_TRUE);
    const float bg = static_cast<float>(background);
    glClearColor(bg, bg, bg, 0.0f);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    if (depth_test) {
      glEnable(GL_DEPTH_TEST);
      glDepthFunc(GL_LESS);
    } else {
      glDisable(GL_DEPTH_TEST);
    }
  }

  // The camera, object and light uniforms of `region`.
  static void SetViewUniforms(const Locations& loc, const SceneOptions& scene,
                              const Region& region) {
    // The region's origin in the full grid (see the shader's
    // SamplePosition): x = fragment x + x0, y from the top = y0 + h - frag y.
    glUniform4f(loc.viewport, float(-region.x0),
                float(region.y0 + region.h - region.full_h),
                float(region.full_w), float(region.full_h));
    // Meshes: the full view's clip coordinates mapped onto the region.
    const int yb0 = region.full_h - (region.y0 + region.h);  // bottom-up
    glUniform4f(loc.tile, float(region.full_w) / region.w,
                float(region.full_h) / region.h,
                float(region.full_w - 2 * region.x0) / region.w - 1.0f,
                float(region.full_h - 2 * yb0) / region.h - 1.0f);
    const double aspect = double(region.full_w) / region.full_h;
    glUniform1f(loc.aspect, float(aspect));
    glUniform1i(loc.perspective, scene.camera == CameraKind::kPerspective);
    glUniform1f(loc.distance,
                float(1.0 / std::tan(scene.fov_deg * M_PI / 360.0)));
    const glm::dmat3 rot = Rotation(scene);
    SetMat3(loc.rot, rot);
    SetMat3(loc.inv_rot, glm::transpose(rot));
    const glm::dvec3 l = LightDirection(scene.theta_deg, scene.phi_deg);
    glUniform3f(loc.light, float(l.x), float(l.y), float(l.z));
  }

  // How the texture maps onto the surface: scale, size and offset.
  static void SetMappingUniforms(const Locations& loc,
                                 const SceneOptions& scene,
                                 const Texture& texture) {
    glUniform1i(loc.mapping, scene.mapping == Mapping::kUv);
    glUniform1f(loc.per_unit,
                float(0.5 * texture.height() / scene.texture_scale));
    glUniform1f(loc.scale, float(scene.texture_scale));
    glUniform2i(loc.tex_size, texture.width(), texture.height());
    // floor(coord + offset) = floor(coord + frac) + int: the integer part
    // is wrapped here in double, the fraction goes to the shader.
    const double fx = std::floor(scene.offset_x),
                 fy = std::floor(scene.offset_y);
    const double tw = texture.width(), th = texture.height();
    glUniform2f(loc.offset_frac, float(scene.offset_x - fx),
                float(scene.offset_y - fy));
    glUniform2i(loc.offset_int, int(fx - tw * std::floor(fx / tw)),
                int(fy - th * std::floor(fy / th)));
  }

  // Exact texel columns / rows where a coordinate depends on one axis.
  void SetAxisTables(const Locations& loc, const ProgramKey& key,
                     const SceneOptions& scene, const Region& region,
                     const Texture& texture) {
    const bool raycast =
        key.surface != Surface::kMesh && key.surface != Surface::kPlaneContract;
    const bool ortho = scene.camera == CameraKind::kOrthographic &&
                       scene.mapping == Mapping::kOrthographic;
    const bool by_column = raycast && ortho && scene.rotate_y_deg == 0.0;
    const bool by_row = raycast && ortho && scene.rotate_x_deg == 0.0;
    const double aspect = double(region.full_w) / region.full_h;
    const double per_unit = 0.5 * texture.height() / scene.texture_scale;
    if (by_column) {
      PrepareAxisTable(&col_table, true, region.full_w, aspect, per_unit,
                       scene.offset_x, texture.width());
    }
    if (by_row) {
      PrepareAxisTable(&row_table, false, region.full_h, aspect, per_unit,
                       scene.offset_y, texture.height());
    }
    glUniform2i(loc.axis_texels, by_column, by_row);
  }

  // Anisotropic filtering of a mipmapped texture's levels, when supported.
  void SetAnisotropy(const TextureEntry& tex, const GlRenderOptions& gl) const {
    if (max_anisotropy <= 1.0f) return;
    const float a = std::clamp(gl.max_anisotropy, 1.0f, max_anisotropy);
    for (const GlTexture* t :
         {&tex.t, &tex.ab, &tex.t_rgb, &tex.a_rgb, &tex.b_rgb}) {
      if (!*t) continue;
      glBindTexture(GL_TEXTURE_2D, t->get());
      glTexParameterf(GL_TEXTURE_2D, GL_TEXTURE_MAX_ANISOTROPY_EXT, a);
    }
    glBindTexture(GL_TEXTURE_2D, 0);
  }

  // Every texture the shaders sample, each on its unit.
  void BindTextures(const TextureEntry& tex) const {
    auto bind = [](int unit, const GlTexture& t) {
      glActiveTexture(GLenum(GL_TEXTURE0 + unit));
      glBindTexture(GL_TEXTURE_2D, t.get());
    };
    bind(internal::kUnitT, tex.t);
    bind(internal::kUnitAB, tex.ab);
    bind(internal::kUnitBlack, tex.black);
    bind(internal::kUnitGain, tex.gain);
    bind(internal::kUnitTRgb, tex.t_rgb);
    bind(internal::kUnitARgb, tex.a_rgb);
    bind(internal::kUnitBRgb, tex.b_rgb);
    bind(internal::kUnitColTexel, col_table.texture);
    bind(internal::kUnitRowTexel, row_table.texture);
    glActiveTexture(GL_TEXTURE0);
  }

  // Draws `region` of the scene's sample grid into `target` (whose size is
  // the region's). `contract`: the plane contract applies.
  bool DrawRegion(const TexturePtr& texture, const RenderOptions& options,
                  const GlRenderOptions& gl, bool contract,
                  const Region& region, GlTarget* target,
                  std::vector<std::string>* warnings, std::string* error) {
    const SceneOptions& scene = options.scene;
    const ShadingParams& shading = options.shading;
    const ProgramKey key = KeyFor(texture, options, gl, contract);
    const ProgramEntry* program = nullptr;
    if (!GetProgram(key, &program, error)) return false;
    TextureEntry* tex = nullptr;
    float skip_cos = -2.0f;
    std::vector<std::string> mode_warnings;
    if (!PrepareTexture(texture, shading, key.mipmap, &tex, &skip_cos,
                        &mode_warnings, error)) {
      return false;
    }
    if (warnings) *warnings = mode_warnings;
    MeshEntry* mesh = nullptr;
    if (key.surface == Surface::kMesh &&
        !PrepareMesh(scene, gl, &mesh, error)) {
      return false;
    }

    ResetDrawState(*target, scene.background, mesh != nullptr);
    const Locations& loc = program->loc;
    glUseProgram(program->program.get());
    SetViewUniforms(loc, scene, region);
    glUniform1f(loc.skip_cos, skip_cos);
    SetMappingUniforms(loc, scene, *texture);
    SetAxisTables(loc, key, scene, region, *texture);
    if (key.mipmap) SetAnisotropy(*tex, gl);
    BindTextures(*tex);

    if (mesh) {
      glBindVertexArray(mesh->vao.get());
      glDrawElements(GL_TRIANGLES, mesh->index_count, GL_UNSIGNED_INT, nullptr);
    } else {
      glBindVertexArray(empty_vao.get());
      glDrawArrays(GL_TRIANGLES, 0, 3);
    }
    glBindVertexArray(0);
    glUseProgram(0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    return internal::CheckGlError(
        "drawing " + std::string(ObjectName(scene.object)) + " in " +
            std::string(ModeName(shading.mode)),
        error);
  }
};

GlRenderer::GlRenderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GlRenderer::~GlRenderer() = default;

std::unique_ptr<GlRenderer> GlRenderer::Create(std::string* error,
                                               Caches* caches) {
  if (!epoxy_is_desktop_gl() || epoxy_gl_version() < 33) {
    *error = "the current context is not OpenGL 3.3 or later";
    return nullptr;
  }
  auto impl = std::make_unique<Impl>();
  impl->caches = caches;
  impl->empty_vao = internal::MakeVertexArray();
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &impl->max_texture_size);
  if (epoxy_has_gl_extension("GL_EXT_texture_filter_anisotropic") ||
      epoxy_has_gl_extension("GL_ARB_texture_filter_anisotropic")) {
    GLfloat max_aniso = 1.0f;
    glGetFloatv(GL_MAX_TEXTURE_MAX_ANISOTROPY_EXT, &max_aniso);
    impl->max_anisotropy = std::max(1.0f, max_aniso);
  }
  if (!internal::CheckGlError("creating the GL renderer", error)) {
    return nullptr;
  }
  return std::unique_ptr<GlRenderer>(new GlRenderer(std::move(impl)));
}

const GlCounters& GlRenderer::counters() const { return impl_->counters; }

namespace {

bool IsContractView(const SceneOptions& scene, const Texture& texture,
                    int grid_w, int grid_h) {
  SceneOptions s = scene;
  s.width = 0;
  s.height = 0;
  return s.IsPlaneContract() && scene.supersample == 1 &&
         grid_w == texture.width() && grid_h == texture.height();
}

}  // namespace

bool GlRenderer::Draw(const TexturePtr& texture, const RenderOptions& options,
                      const GlRenderOptions& gl_options, GlTarget* target,
                      std::string* error) {
  if (!options.IsValid(error) || !gl_options.IsValid(error)) return false;
  Region region{0,
                0,
                target->width(),
                target->height(),
                target->width(),
                target->height()};
  return impl_->DrawRegion(
      texture, options, gl_options,
      IsContractView(options.scene, *texture, region.w, region.h), region,
      target, nullptr, error);
}

bool GlRenderer::CheckInput(const TexturePtr& texture,
                            const RenderOptions& options,
                            const GlRenderOptions& gl_options,
                            std::string* error) {
  if (!options.IsValid(error) || !gl_options.IsValid(error)) return false;
  int width, height;
  Renderer::ResolveSize(options.scene, *texture, &width, &height);
  const int ss = options.scene.supersample;
  if (int64_t{width} * height * ss * ss > (int64_t{1} << 28)) {
    *error = "size " + std::to_string(width) + "x" + std::to_string(height) +
             " with supersample " + std::to_string(ss) +
             " exceeds 2^28 samples";
    return false;
  }
  if (texture->width() > impl_->max_texture_size ||
      texture->height() > impl_->max_texture_size) {
    *error = texture->name() + ": " + std::to_string(texture->width()) + "x" +
             std::to_string(texture->height()) +
             " texels exceed the GL's GL_MAX_TEXTURE_SIZE " +
             std::to_string(impl_->max_texture_size);
    return false;
  }
  if (options.scene.object == ObjectKind::kMesh && !gl_options.mesh) {
    MeshEntry* mesh = nullptr;
    if (!impl_->PrepareMesh(options.scene, gl_options, &mesh, error)) {
      return false;
    }
  }
  return true;
}

bool GlRenderer::Render(const TexturePtr& texture, const RenderOptions& options,
                        const GlRenderOptions& gl_options, RenderResult* result,
                        std::string* error) {
  if (!options.IsValid(error) || !gl_options.IsValid(error)) return false;
  const SceneOptions& scene = options.scene;
  int width, height;
  Renderer::ResolveSize(scene, *texture, &width, &height);
  const int ss = scene.supersample;
  if (int64_t{width} * height * ss * ss > (int64_t{1} << 28)) {
    *error = "size " + std::to_string(width) + "x" + std::to_string(height) +
             " with supersample " + std::to_string(ss) +
             " exceeds 2^28 samples";
    return false;
  }
  const int grid_w = width * ss, grid_h = height * ss;
  const bool contract = scene.IsPlaneContract() && ss == 1;
  const bool color = texture->is_color();
  const int nch = color ? 3 : 1;
  const int per_pixel = ss * ss;

  // Tiles whose sides are multiples of ss, so that no pixel straddles two.
  const int tile = std::max(ss, (kTileSamples / ss) * ss);
  const int tile_w = std::min(grid_w, tile), tile_h = std::min(grid_h, tile);
  if (!impl_->tile_target || impl_->tile_target->width() != tile_w ||
      impl_->tile_target->height() != tile_h) {
    impl_->tile_target.reset();
    impl_->tile_target =
        GlTarget::Create(tile_w, tile_h, TargetFormat::kFloat32, error);
    if (!impl_->tile_target) return false;
  }

  result->level_values.reset();  // the CPU renderer's only
  result->width = width;
  result->height = height;
  result->channels = nch;
  result->format = texture->format();
  result->pixels.assign(size_t(width) * height * nch, 0.0f);
  auto coverage = std::make_shared<PixelCoverage>();
  std::vector<float>& fraction = coverage->mutable_fraction();
  std::vector<uint8_t>& mask = coverage->mutable_mask();
  fraction.assign(size_t(width) * height, 0.0f);
  mask.assign(size_t(width) * height, 0);
  std::vector<float> rgba;
  const float inv = 1.0f / float(per_pixel);
  for (int y0 = 0; y0 < grid_h; y0 += tile_h) {
    for (int x0 = 0; x0 < grid_w; x0 += tile_w) {
      const Region region{x0, y0, tile_w, tile_h, grid_w, grid_h};
      if (!impl_->DrawRegion(texture, options, gl_options, contract, region,
                             impl_->tile_target.get(), &result->warnings,
                             error) ||
          !impl_->tile_target->ReadRgba(&rgba, error)) {
        return false;
      }
      const int w = std::min(tile_w, grid_w - x0);
      const int h = std::min(tile_h, grid_h - y0);
      for (int py = y0 / ss; py < (y0 + h) / ss; ++py) {
        for (int px = x0 / ss; px < (x0 + w) / ss; ++px) {
          double sum[3] = {0, 0, 0};
          int hits = 0;
          for (int sy = 0; sy < ss; ++sy) {
            const float* src =
                rgba.data() +
                (size_t(py * ss + sy - y0) * tile_w + size_t(px * ss - x0)) * 4;
            for (int sx = 0; sx < ss; ++sx) {
              for (int c = 0; c < nch; ++c) sum[c] += src[4 * sx + c];
              hits += src[4 * sx + 3] > 0.5f;
            }
          }
          const size_t i = size_t(py) * width + px;
          for (int c = 0; c < nch; ++c) {
            // As the CPU renderer: the sample itself, or the float sum
            // times 1 / (ss * ss).
            result->pixels[i * nch + c] =
                ss == 1 ? float(sum[c]) : float(sum[c]) * inv;
          }
          fraction[i] = float(hits) / per_pixel;
          mask[i] = hits == per_pixel;
          coverage->object_pixels += mask[i];
        }
      }
    }
  }
  result->coverage = coverage;
  return true;
}

}  // namespace relief::stimuli::gl
