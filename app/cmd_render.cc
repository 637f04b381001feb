// relief render: one stimulus image (docs/STIMULI.md).
#include <CLI/CLI.hpp>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <memory>

#include "backend.h"
#include "command.h"
#include "relief/base/file.h"
#include "relief/stimuli/image_io.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/statistics.h"
#include "render_flags.h"
#include "util.h"

namespace relief::app {

namespace {

struct RenderCommandFlags {
  RenderFlags render;
  ImageFlags image;
  EncodeFlags encode;
  std::string out;
  std::string stats;
  std::string mask;
  double black_level = 2.0 / 255.0;
};

double LinearToSrgb(double v) {
  return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

int RunRender(const RenderCommandFlags& f) {
  ApplyImageFlags(f.image);
  const stimuli::RenderOptions options = ToRenderOptions(f.render);
  stimuli::StatisticsOptions stats_options;
  stats_options.black_level = f.black_level;
  std::string why;
  if (!stats_options.IsValid(&why)) throw UsageError("--black-level: " + why);
  std::string extension = std::filesystem::path(f.out).extension().string();
  if (!extension.empty()) extension = extension.substr(1);
  for (char& c : extension) c = static_cast<char>(std::tolower(c));
  const stimuli::ImageEncoding encoding = ParseEncodeFlags(f.encode, extension);
  if (!encoding.is_none() && f.render.linear) {
    throw UsageError(
        "--encode and --linear both encode the output; give one (--linear "
        "writes sRGB values untagged, --encode srgb tags them)");
  }
  RequireOutputFolder(f.out, "--out");
  if (!f.mask.empty()) RequireOutputFolder(f.mask, "--mask");
  if (!f.stats.empty()) RequireOutputFolder(f.stats, "--stats");
  const std::unique_ptr<protocols::ImageBackend> renderer =
      BackendFor(f.render.backend)();
  const stimuli::TexturePtr texture = LoadFlagTexture(f.render);

  stimuli::RenderResult result;
  if (!renderer->Render(texture, options, &result, &why)) throw UsageError(why);
  for (const std::string& w : result.warnings) WarnOnce(w);

  // Statistics from the unquantised values, before any encoding.
  nlohmann::json stats_json;
  if (!f.stats.empty()) {
    const stimuli::ImageStatistics stats =
        stimuli::GrayStatistics(result, stats_options);
    stats_json = StatisticsJson(stats);
    stats_json["image"] = f.out;
    stats_json["texture"] = f.render.texture;
    stats_json["object"] = f.render.object;
    stats_json["mode"] = f.render.mode;
    stats_json["s"] = options.shading.s;
    stats_json["theta_deg"] = options.scene.theta_deg;
    stats_json["phi_deg"] = options.scene.phi_deg;
    stats_json["width"] = result.width;
    stats_json["height"] = result.height;
    if (!encoding.is_none()) {  // the statistics are of the linear values
      stats_json["image_encoding"] = encoding.Name();
    }
  }

  const float* pixels = result.pixels.data();
  std::vector<float> encoded;
  if (f.render.linear) {
    encoded.resize(result.pixels.size());
    for (size_t i = 0; i < encoded.size(); ++i) {
      encoded[i] = float(LinearToSrgb(result.pixels[i]));
    }
    pixels = encoded.data();
  }
  // Temporaries of an earlier run that was killed while writing.
  RemoveStaleTemporaries(f.out);
  // The object mask travels in the PNG, so that `relief stats` of the file
  // counts the pixels counted here (docs/STIMULI.md).
  stimuli::ImageWriteOptions write;
  write.png_level = f.image.png_level;
  write.object_mask = result.StoredMask();
  write.encoding = &encoding;
  const stimuli::SampleFormat format =
      f.encode.bit_depth == 8    ? stimuli::SampleFormat::kUInt8
      : f.encode.bit_depth == 16 ? stimuli::SampleFormat::kUInt16
                                 : result.format;
  Status status =
      stimuli::WriteImageFile(f.out, result.width, result.height,
                              result.channels, pixels, format, write);
  if (!status.ok()) return WriteFailure("render", status);
  if (!f.mask.empty()) {
    write.object_mask = nullptr;
    write.encoding = nullptr;  // coverage, not luminance
    status = stimuli::WriteImageFile(f.mask, result.width, result.height, 1,
                                     result.coverage->fraction().data(),
                                     stimuli::SampleFormat::kUInt8, write);
    if (!status.ok()) return WriteFailure("render", status);
  }
  if (!f.stats.empty()) {
    status = ::relief::WriteFileAtomic(f.stats, stats_json.dump(2) + "\n");
    if (!status.ok()) return WriteFailure("render", status);
  }
  return 0;
}

}  // namespace

Command AddRenderCommand(CLI::App& parent) {
  auto flags = std::make_shared<RenderCommandFlags>();
  CLI::App* app = parent.add_subcommand(
      "render",
      "Render one stimulus image: a textured object under a collimated light "
      "in one shading mode (warp, diffuse, blackshot, 2.5d).");
  AddRenderFlags(app, &flags->render);
  AddPngLevelFlag(app, &flags->image);
  AddEncodeFlags(app, &flags->encode);
  AddMemoryFlag(app, &flags->image);
  app->add_option("--out", flags->out,
                  "output image; its extension picks the format (PNG, TIFF, "
                  "EXR, ...), the texture's bit depth is kept where possible")
      ->required();
  app->add_option("--stats", flags->stats,
                  "also write the image statistics (p5, p50, p95, contrast, "
                  "...) of the object pixels as JSON");
  app->add_option("--mask", flags->mask,
                  "also write the object mask as an image (each pixel's "
                  "coverage, 8-bit; 255 = object, what --stats counts)");
  app->add_option("--black-level", flags->black_level,
                  "statistics: gray level at or below which a pixel is "
                  "blackshot")
      ->capture_default_str();
  app->footer(
      "The plane without --size is the plane contract: pixel (x, y) takes "
      "texel (x, y) exactly and theta is --theta everywhere.\nA PNG output "
      "also carries the object mask (in a private chunk that viewers "
      "ignore), so that relief stats of the file counts the pixels --stats "
      "counts; other formats need relief stats --mask.\nExit status: 0 "
      "success, 2 bad input, 1 internal error (including a failed write; no "
      "partial file is left).");
  return {app, [flags] { return RunRender(*flags); }};
}

}  // namespace relief::app
