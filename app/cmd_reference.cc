// relief reference: the physical reference (docs/REFERENCE.md) over a list of
// light angles, with the statistics of every image and the Smith comparison.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "app/version.h"
#include "command.h"
#include "reference_flags.h"
#include "relief/base/format.h"
#include "relief/stimuli/image_io.h"
#include "relief/stimuli/shading.h"
#include "relief/stimuli/statistics.h"
#include "util.h"

namespace relief::app {

namespace {

struct ReferenceCommandFlags {
  ReferenceFlags reference;
  std::string theta = "10:80:10";
  std::string out;
  std::string format = "png8";
  double black_level = 2.0 / 255.0;
};

// Six significant digits (printf's %g), for names and messages.
std::string Num(double v) { return FormatSignificant(v, 6); }

int RunReference(const ReferenceCommandFlags& f) {
  const std::vector<double> thetas = ParseNumberList(f.theta, "--theta");
  CheckReferenceAngles(thetas, "--theta");
  std::string ext;
  stimuli::SampleFormat format = stimuli::SampleFormat::kUInt8;
  if (f.format == "png8") {
    ext = "png";
  } else if (f.format == "png16") {
    ext = "png";
    format = stimuli::SampleFormat::kUInt16;
  } else if (f.format == "exr") {
    ext = "exr";
    format = stimuli::SampleFormat::kFloat;
  } else {
    throw UsageError("--format '" + f.format + "' is not png8, png16 or exr");
  }
  stimuli::StatisticsOptions stats_options;
  stats_options.black_level = f.black_level;
  std::string why;
  if (!stats_options.IsValid(&why)) throw UsageError("--black-level: " + why);
  ReferenceSetup setup = MakeReferenceSetup(f.reference);
  std::error_code ec;
  std::filesystem::create_directories(f.out, ec);
  if (!std::filesystem::is_directory(f.out)) {
    throw UsageError("--out " + f.out + ": cannot create the folder");
  }
  const std::filesystem::path dir(f.out);

  std::string tsv =
      "file\ttheta_deg\tphi_deg\tpixels\tmean\tsd\tp5\tp50\tp95\tcontrast\t"
      "blackshot\tskewness\tkurtosis\tbimodality\tshadowed\tattached\tcast\t"
      "smith\tsmith_attached\tclipped\n";
  const double alpha_light =
      std::sqrt(2.0) * setup.field->RmsSlopeAlong(setup.options.phi_deg);
  for (double theta : thetas) {
    const stimuli::ReferenceResult r = RenderReference(setup, theta);
    const std::string name = setup.name + "_theta" + Num(theta) + "." + ext;
    const Status written = stimuli::WriteImageFile(
        (dir / name).string(), r.width, r.height, 1, r.pixels.data(), format);
    ThrowIfError(written);
    const stimuli::ImageStatistics st =
        stimuli::ComputeStatistics(r.pixels, {}, stats_options);
    const double rad = theta * M_PI / 180.0;
    const double a = 1.0 / (alpha_light * std::tan(rad));
    const double smith_attached = theta > 0 ? 0.5 * std::erfc(a) : 0.0;
    using stimuli::FormatStatistic;
    tsv += name + "\t" + FormatStatistic(theta) + "\t" +
           FormatStatistic(setup.options.phi_deg) + "\t" +
           std::to_string(st.pixels) + "\t" + FormatStatistic(st.mean) + "\t" +
           FormatStatistic(st.sd) + "\t" + FormatStatistic(st.p5) + "\t" +
           FormatStatistic(st.p50) + "\t" + FormatStatistic(st.p95) + "\t" +
           FormatStatistic(st.contrast) + "\t" + FormatStatistic(st.blackshot) +
           "\t" + FormatStatistic(st.skewness) + "\t" +
           FormatStatistic(st.kurtosis) + "\t" +
           FormatStatistic(st.bimodality) + "\t" +
           FormatStatistic(r.ShadowedFraction()) + "\t" +
           FormatStatistic(r.AttachedFraction()) + "\t" +
           FormatStatistic(double(r.cast) / double(r.samples)) + "\t" +
           FormatStatistic(stimuli::SmithShadowFraction(rad, alpha_light)) +
           "\t" + FormatStatistic(smith_attached) + "\t" +
           std::to_string(r.clipped) + "\n";
  }
  WriteFileAtomic((dir / "stats.tsv").string(), tsv);
  nlohmann::json j = ReferenceJson(setup);
  j["version"] = kVersion;
  j["theta_deg"] = thetas;
  j["image_format"] = f.format;
  j["black_level"] = f.black_level;
  j["smith_alpha"] = alpha_light;
  WriteFileAtomic((dir / "surface.json").string(), j.dump(2) + "\n");
  std::printf(
      "relief reference: %zu images, stats.tsv and surface.json in %s\n",
      thetas.size(), f.out.c_str());
  return 0;
}

}  // namespace

Command AddReferenceCommand(CLI::App& parent) {
  auto flags = std::make_shared<ReferenceCommandFlags>();
  CLI::App* app = parent.add_subcommand(
      "reference",
      "The physical reference (docs/REFERENCE.md): a periodic Gaussian random "
      "surface, matte white, seen from straight above under a collimated "
      "light with cast shadows, rendered at a list of light angles, with the "
      "image statistics and Smith's shadowing prediction per angle.");
  AddReferenceFlags(app, &flags->reference);
  app->add_option("--theta", flags->theta,
                  "light angles from the surface normal, degrees in [0, "
                  "89.5]: a list (10,20,40) or ranges lo:hi:step")
      ->capture_default_str();
  app->add_option("--out", flags->out, "output folder (created if missing)")
      ->required();
  app->add_option("--format", flags->format,
                  "images: png8 (8-bit PNG), png16 (16-bit PNG) or exr (float)")
      ->capture_default_str();
  app->add_option("--black-level", flags->black_level,
                  "statistics: gray level at or below which a pixel is "
                  "blackshot")
      ->capture_default_str();
  app->footer(
      "Writes <preset>_theta<deg>.<ext>, stats.tsv (one row per angle: the "
      "image statistics of the unquantised image; shadowed = the fraction "
      "of surface samples in attached or cast shadow, smith = Smith's "
      "f(theta) for alpha = sqrt(2) x the RMS slope along the light's "
      "azimuth) and surface.json (the surface's parameters and measured "
      "statistics). The 40-degree images of the presets at the default "
      "options are builtin:gaussian-low and builtin:gaussian-high.\nExit "
      "status: 0 success, 2 bad input, 1 internal error.");
  return {app, [flags] { return RunReference(*flags); }};
}

}  // namespace relief::app
