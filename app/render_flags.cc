#include "render_flags.h"

#include <sys/stat.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>

#include "command.h"
#include "util.h"

namespace relief::app {

void AddStimulusFlags(CLI::App* app, RenderFlags* f) {
  app->add_option("--texture", f->texture,
                  "texture: an image file (8/16-bit or float, gray or RGB) or "
                  "a built-in one: " +
                      stimuli::BuiltinTextureList() +
                      " (docs/STIMULI.md describes them)")
      ->capture_default_str();
  app->add_option("--object", f->object,
                  "plane, cylinder, sphere, torus, or an OBJ file")
      ->capture_default_str();
  app->add_option("--mode", f->mode, "warp, diffuse, blackshot or 2.5d")
      ->capture_default_str();
  app->add_option("--s", f->s, "2.5D magnitude s, in [0, 1]")
      ->capture_default_str();
  app->add_option("--theta", f->theta,
                  "light angle from the view axis, degrees in [0, 180]")
      ->capture_default_str();
  app->add_option("--phi", f->phi,
                  "light azimuth in the image plane, degrees (0 = from +x)")
      ->capture_default_str();
  app->add_option("--size", f->size,
                  "output WxH (default: the texture's size for the plane, "
                  "512x512 otherwise)");
  app->add_option("--fiducial", f->fiducial,
                  "fiducial m: median, mean or a value in [0, 1]")
      ->capture_default_str();
  app->add_option("--profile", f->profile,
                  "shape of Delta(t): paper (the paper's equation) or smooth "
                  "(s asin((t-m)/m))")
      ->capture_default_str();
  app->add_option("--roughness", f->roughness,
                  "blackshot: Beckmann roughness alpha of Smith's shadowing, "
                  "in (0, 10]")
      ->capture_default_str();
  app->add_option("--texture-scale", f->texture_scale,
                  "draw the texture this many times larger (> 0)")
      ->capture_default_str();
  app->add_option("--offset", f->offset, "texture offset X,Y in texels");
  app->add_option("--background", f->background,
                  "gray level outside the object, in [0, 1]")
      ->capture_default_str();
}

void AddRenderFlags(CLI::App* app, RenderFlags* f) {
  AddStimulusFlags(app, f);
  app->add_option("--camera", f->camera, "orthographic or perspective")
      ->capture_default_str();
  app->add_option("--fov", f->fov,
                  "perspective vertical field of view, degrees")
      ->capture_default_str();
  app->add_option("--mapping", f->mapping,
                  "texture mapping: orthographic (projected along z) or uv")
      ->capture_default_str();
  app->add_option("--rotate", f->rotate,
                  "object rotation X,Y in degrees (about x, then y)");
  app->add_option("--supersample", f->supersample,
                  "N x N samples per pixel, N in [1, 16]")
      ->capture_default_str();
  app->add_option("--threads", f->threads, "worker threads (0 = all cores)")
      ->capture_default_str();
  app->add_flag("--linear", f->linear,
                "decode sRGB 8/16-bit textures to linear values and encode "
                "the output back to sRGB (default: values as stored)");
  app->add_option("--backend", f->backend, "cpu or gl")->capture_default_str();
}

void AddMemoryFlag(CLI::App* app, ImageFlags* f) {
  app->add_option(
      "--max-memory", f->max_memory,
      "memory budget for decoding an image, e.g. 512M or 8G (default: "
      "$RELIEF_MAX_MEMORY, else 2G); larger images are refused before "
      "they are read");
}

void AddPngLevelFlag(CLI::App* app, ImageFlags* f) {
  app->add_option("--png-level", f->png_level,
                  "PNG compression, 0 (none: fastest, largest) to 12 "
                  "(smallest, slowest); the pixels are the same at every "
                  "level")
      ->capture_default_str();
}

void ApplyImageFlags(const ImageFlags& f) {
  if (f.png_level < stimuli::kMinPngLevel ||
      f.png_level > stimuli::kMaxPngLevel) {
    throw UsageError("--png-level " + std::to_string(f.png_level) +
                     " is not in [0, 12]");
  }
  if (!f.max_memory.empty()) {
    const Result<int64_t> bytes = stimuli::ParseMemorySize(f.max_memory);
    if (!bytes.ok())
      throw UsageError("--max-memory " + bytes.status().message());
    stimuli::SetMemoryBudget(*bytes);
  }
}

void AddEncodeFlags(CLI::App* app, EncodeFlags* f) {
  app->add_option(
      "--encode", f->encode,
      "write the values a display must be sent for the intended luminance, "
      "tagged in the PNG: linear (the values, gAMA 1.0), gamma:G (v = "
      "t^(1/G), G in [0.5, 5], gAMA 1/G), srgb (the sRGB encoding, sRGB "
      "chunk), calibration:FILE (the inverse of a luminance table, as relief "
      "run applies it, with an ICC profile; FILE: lines 'value cd_m2', "
      "digital values 0..255). relief stimuli also takes display: the "
      "PROTOCOL's own [display] gamma or calibration table, as relief run "
      "applies it. Default: the linear values, untagged, as relief run "
      "expects them. PNG only; statistics are always those of "
      "the linear values (docs/INTEROP.md)");
  app->add_option("--bit-depth", f->bit_depth,
                  "8 or 16 bits per sample (default: the texture's), e.g. 16 "
                  "so that encoded values keep their precision");
}

stimuli::ImageEncoding ParseEncodeFlags(const EncodeFlags& f,
                                        const std::string& extension) {
  if (f.bit_depth != 0 && f.bit_depth != 8 && f.bit_depth != 16) {
    throw UsageError("--bit-depth " + std::to_string(f.bit_depth) +
                     " is not 8 or 16");
  }
  if (f.encode.empty()) return {};
  Result<stimuli::ImageEncoding> encoding =
      stimuli::ImageEncoding::Parse(f.encode);
  if (!encoding.ok()) {
    throw UsageError("--encode " + encoding.status().message());
  }
  if (extension != "png") {
    throw UsageError("--encode " + encoding->Name() +
                     " writes PNG files only (their tags declare the "
                     "encoding), not ." +
                     extension);
  }
  return std::move(*encoding);
}

void RequireOutputFolder(const std::string& path, const std::string& flag) {
  const size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "."
                          : slash == 0               ? "/"
                                                     : path.substr(0, slash);
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
    throw UsageError(flag + " " + path + ": folder " + dir + " does not exist");
  }
}

int WriteFailure(const std::string& command, const Status& status) {
  if (status.code() == StatusCode::kInvalidInput) {
    throw UsageError(status.message());
  }
  std::fprintf(stderr, "relief %s: %s\n", command.c_str(),
               status.message().c_str());
  return 1;
}

stimuli::RenderOptions ToRenderOptions(const RenderFlags& f) {
  stimuli::RenderOptions o;
  stimuli::SceneOptions& sc = o.scene;
  const auto object = stimuli::ParseObject(f.object);
  if (!object) {
    throw UsageError("--object '" + f.object +
                     "' is not plane, cylinder, sphere, torus or an .obj file");
  }
  sc.object = *object;
  if (sc.object == stimuli::ObjectKind::kMesh) sc.mesh_path = f.object;
  const auto mode = stimuli::ParseMode(f.mode);
  if (!mode || !stimuli::IsShadingModel(*mode)) {
    throw UsageError("--mode '" + f.mode +
                     "' is not warp, diffuse, blackshot or 2.5d");
  }
  o.shading.mode = *mode;
  o.shading.s = f.s;
  std::string why;
  const auto fiducial = stimuli::ParseFiducial(f.fiducial, &why);
  if (!fiducial) throw UsageError("--fiducial: " + why);
  o.shading.fiducial = *fiducial;
  const auto profile = stimuli::ParseProfile(f.profile);
  if (!profile) {
    throw UsageError("--profile '" + f.profile + "' is not paper or smooth");
  }
  o.shading.profile = *profile;
  o.shading.roughness = f.roughness;
  const auto camera = stimuli::ParseCamera(f.camera);
  if (!camera) {
    throw UsageError("--camera '" + f.camera +
                     "' is not orthographic or perspective");
  }
  sc.camera = *camera;
  sc.fov_deg = f.fov;
  const auto mapping = stimuli::ParseMapping(f.mapping);
  if (!mapping) {
    throw UsageError("--mapping '" + f.mapping + "' is not orthographic or uv");
  }
  sc.mapping = *mapping;
  if (!f.size.empty()) ParseSize(f.size, "--size", &sc.width, &sc.height);
  if (!f.offset.empty()) {
    ParsePair(f.offset, "--offset", &sc.offset_x, &sc.offset_y);
  }
  if (!f.rotate.empty()) {
    ParsePair(f.rotate, "--rotate", &sc.rotate_x_deg, &sc.rotate_y_deg);
  }
  sc.texture_scale = f.texture_scale;
  sc.background = f.background;
  sc.theta_deg = f.theta;
  sc.phi_deg = f.phi;
  sc.supersample = f.supersample;
  o.threads = f.threads;
  if (f.backend != "cpu" && f.backend != "gl") {
    throw UsageError("--backend '" + f.backend + "' is not cpu or gl");
  }
  if (!o.IsValid(&why)) throw UsageError(why);
  return o;
}

stimuli::TexturePtr LoadFlagTexture(const RenderFlags& flags) {
  stimuli::TextureLoadOptions options;
  options.decode_srgb = flags.linear;
  std::string error;
  stimuli::TexturePtr texture =
      stimuli::LoadTexture(flags.texture, options, &error);
  if (!texture) throw UsageError(error);
  return texture;
}

}  // namespace relief::app
