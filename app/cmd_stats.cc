// relief stats: SPEC §1 statistics of image files as TSV.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>

#include "command.h"
#include "relief/stimuli/image_io.h"
#include "relief/stimuli/statistics.h"
#include "relief/stimuli/texture.h"
#include "util.h"

namespace relief::app {

namespace {

struct StatsFlags {
  std::vector<std::string> images;
  double black_level = 2.0 / 255.0;
  std::string json;
};

int RunStats(const StatsFlags& f) {
  stimuli::StatisticsOptions options;
  options.black_level = f.black_level;
  std::string why;
  if (!options.IsValid(&why)) throw UsageError("--black-level: " + why);
  std::printf("file\tpixels\tmean\tsd\tp5\tp50\tp95\tcontrast\tblackshot\n");
  std::fflush(stdout);
  int failures = 0;
  nlohmann::json all = nlohmann::json::array();
  for (const std::string& path : f.images) {
    stimuli::ImageData image;
    if (!stimuli::ReadImage(path, stimuli::ImageReadLimits{}, &image, &why)) {
      std::fprintf(stderr, "relief stats: %s\n", why.c_str());
      ++failures;
      continue;
    }
    const size_t n = size_t(image.width) * image.height;
    const int nch = image.channels;
    std::vector<double> gray(n);
    std::vector<uint8_t> mask;
    for (size_t i = 0; i < n; ++i) {
      const double* p = &image.values[i * nch];
      gray[i] = nch >= 3 ? stimuli::Luma709(p[0], p[1], p[2]) : p[0];
    }
    if (image.alpha_channel >= 0) {
      mask.resize(n);
      for (size_t i = 0; i < n; ++i) {
        mask[i] = image.values[i * nch + image.alpha_channel] >= 0.5;
      }
    }
    const stimuli::ImageStatistics st =
        stimuli::ComputeStatistics(gray, mask, options);
    std::printf("%s\t%lld\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n", path.c_str(),
                static_cast<long long>(st.pixels),
                stimuli::FormatStatistic(st.mean).c_str(),
                stimuli::FormatStatistic(st.sd).c_str(),
                stimuli::FormatStatistic(st.p5).c_str(),
                stimuli::FormatStatistic(st.p50).c_str(),
                stimuli::FormatStatistic(st.p95).c_str(),
                stimuli::FormatStatistic(st.contrast).c_str(),
                stimuli::FormatStatistic(st.blackshot).c_str());
    std::fflush(stdout);
    if (!f.json.empty()) {
      nlohmann::json j = StatisticsJson(st);
      j["file"] = path;
      all.push_back(std::move(j));
    }
  }
  if (!f.json.empty()) WriteFileAtomic(f.json, all.dump(2) + "\n");
  return failures > 0 ? 2 : 0;
}

}  // namespace

Command AddStatsCommand(CLI::App& parent) {
  auto flags = std::make_shared<StatsFlags>();
  CLI::App* app = parent.add_subcommand(
      "stats",
      "SPEC §1 statistics of image files as TSV on stdout: file, pixels, "
      "mean, sd, p5, p50, p95, contrast, blackshot (values in [0, 1]; colour "
      "reduced with Rec. 709 weights; alpha >= 0.5 is the mask).");
  app->add_option("images", flags->images, "image files")->required();
  app->add_option("--black-level", flags->black_level,
                  "gray level at or below which a pixel is blackshot")
      ->capture_default_str();
  app->add_option("--json", flags->json,
                  "also write every image's statistics with its 256-bin "
                  "histogram, skewness, kurtosis and bimodality as JSON");
  app->footer(
      "contrast = (p95 - p5) / (2 p50), n/a when p50 = 0. Unreadable files are "
      "reported on stderr (exit status 2); the others are still printed.");
  return {app, [flags] { return RunStats(*flags); }};
}

}  // namespace relief::app
