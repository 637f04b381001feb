// relief render: one stimulus image (SPEC §6).
#include <CLI/CLI.hpp>

#include <cmath>
#include <memory>

#include "backend.h"
#include "command.h"
#include "relief/stimuli/image_io.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/statistics.h"
#include "render_flags.h"
#include "util.h"

namespace relief::app {

namespace {

struct RenderCommandFlags {
  RenderFlags render;
  std::string out;
  std::string stats;
  std::string mask;
  double black_level = 2.0 / 255.0;
};

double LinearToSrgb(double v) {
  return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

int RunRender(const RenderCommandFlags& f) {
  const stimuli::RenderOptions options = ToRenderOptions(f.render);
  stimuli::StatisticsOptions stats_options;
  stats_options.black_level = f.black_level;
  std::string why;
  if (!stats_options.IsValid(&why)) throw UsageError("--black-level: " + why);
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
        stimuli::ComputeStatistics(result.Gray(), result.mask(), stats_options);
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
  }

  std::vector<float> pixels = result.pixels;
  if (f.render.linear) {
    for (float& v : pixels) v = float(LinearToSrgb(v));
  }
  if (!stimuli::WriteImage(f.out, result.width, result.height, result.channels,
                           pixels.data(), result.format, &why)) {
    throw UsageError(why);
  }
  if (!f.mask.empty()) {
    if (!stimuli::WriteImage(f.mask, result.width, result.height, 1,
                             result.coverage->fraction.data(),
                             stimuli::SampleFormat::kUInt8, &why)) {
      throw UsageError(why);
    }
  }
  if (!f.stats.empty()) WriteFileAtomic(f.stats, stats_json.dump(2) + "\n");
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
  app->add_option("--out", flags->out,
                  "output image; its extension picks the format (PNG, TIFF, "
                  "EXR, ...), the texture's bit depth is kept where possible")
      ->required();
  app->add_option("--stats", flags->stats,
                  "also write SPEC §1 statistics of the object pixels as JSON");
  app->add_option("--mask", flags->mask,
                  "also write the object mask (coverage, 8-bit)");
  app->add_option("--black-level", flags->black_level,
                  "statistics: gray level at or below which a pixel is "
                  "blackshot")
      ->capture_default_str();
  app->footer(
      "The plane without --size is the plane contract: pixel (x, y) takes "
      "texel (x, y) exactly and theta is --theta everywhere.\nExit status: 0 "
      "success, 2 bad input, 1 internal error.");
  return {app, [flags] { return RunRender(*flags); }};
}

}  // namespace relief::app
