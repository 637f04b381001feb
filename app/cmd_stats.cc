// relief stats: image statistics of image files as TSV (docs/STIMULI.md
// "Statistics").
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>

#include "command.h"
#include "relief/base/file.h"
#include "relief/stimuli/image_io.h"
#include "relief/stimuli/statistics.h"
#include "relief/stimuli/texture.h"
#include "render_flags.h"
#include "util.h"

namespace relief::app {

namespace {

struct StatsFlags {
  std::vector<std::string> images;
  double black_level = 2.0 / 255.0;
  std::string json;
  std::string mask;
  ImageFlags image;
};

// The object mask of one image and where it came from: the --mask file, the
// mask a Relief render stored in the file, the alpha channel (>= 0.5), or
// none (every pixel counts: a photograph is all object).
struct Mask {
  std::vector<uint8_t> pixels;  // empty: every pixel
  std::string source;
};

Mask MaskOf(stimuli::Image& image, const Mask& given) {
  const size_t n = image.pixel_count();
  if (!given.source.empty()) return given;
  if (!image.object_mask.empty()) {
    return {std::move(image.object_mask), "the render's object mask"};
  }
  if (image.alpha_channel >= 0) {
    Mask m{std::vector<uint8_t>(n), "alpha >= 0.5"};
    const int nch = image.channels;
    for (size_t i = 0; i < n; ++i) {
      m.pixels[i] = image.Value(i * nch + image.alpha_channel) >= 0.5;
    }
    return m;
  }
  return {{}, "none (every pixel)"};
}

int RunStats(const StatsFlags& f) {
  ApplyImageFlags(f.image);
  stimuli::StatisticsOptions options;
  options.black_level = f.black_level;
  std::string why;
  if (!options.IsValid(&why)) throw UsageError("--black-level: " + why);
  if (!f.json.empty()) RequireOutputFolder(f.json, "--json");
  // Per pixel: the gray value as a double, the mask, and the statistics'
  // sorted copy.
  stimuli::ImageReadLimits limits;
  limits.extra_bytes_per_pixel = 2 * sizeof(double) + 1;
  Mask given;
  int mask_width = 0, mask_height = 0;
  if (!f.mask.empty()) {
    stimuli::Image m;
    Status status = stimuli::ReadImageFile(f.mask, limits, &m);
    if (!status.ok()) throw UsageError("--mask " + status.message());
    // A pixel is object where it is fully covered: 255 in the 8-bit masks
    // that relief render --mask writes.
    given.pixels.resize(m.pixel_count());
    for (size_t i = 0; i < given.pixels.size(); ++i) {
      given.pixels[i] = m.Value(i * m.channels) >= 1.0;
    }
    given.source = f.mask;
    mask_width = m.width;
    mask_height = m.height;
  }
  std::printf("file\tpixels\tmean\tsd\tp5\tp50\tp95\tcontrast\tblackshot\n");
  std::fflush(stdout);
  int failures = 0;
  nlohmann::json all = nlohmann::json::array();
  for (const std::string& path : f.images) {
    stimuli::Image image;
    Status status = stimuli::ReadImageFile(path, limits, &image);
    // Values that render refuses in a texture are refused here too, not
    // dropped: statistics of such a file would mean nothing.
    if (status.ok() && !stimuli::ValuesInUnitRange(image, &why)) {
      status = Status::InvalidInput(path + ": pixel " + why);
    }
    if (status.ok() && !given.source.empty() &&
        (image.width != mask_width || image.height != mask_height)) {
      status = Status::InvalidInput(
          path + ": " + std::to_string(image.width) + "x" +
          std::to_string(image.height) + ", but the mask " + f.mask + " is " +
          std::to_string(mask_width) + "x" + std::to_string(mask_height));
    }
    if (!status.ok()) {
      std::fprintf(stderr, "relief stats: %s\n", status.message().c_str());
      ++failures;
      continue;
    }
    const size_t n = image.pixel_count();
    const int nch = image.channels;
    std::vector<double> gray(n);
    if (nch >= 3) {
      for (size_t i = 0; i < n; ++i) {
        gray[i] =
            stimuli::Luma709(image.Value(i * nch), image.Value(i * nch + 1),
                             image.Value(i * nch + 2));
      }
    } else {
      for (size_t i = 0; i < n; ++i) gray[i] = image.Value(i * nch);
    }
    const Mask mask = MaskOf(image, given);
    image = stimuli::Image{};
    const stimuli::ImageStatistics st =
        stimuli::ComputeStatistics(gray, mask.pixels, options);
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
      j["mask"] = mask.source;
      all.push_back(std::move(j));
    }
  }
  if (!f.json.empty()) {
    const Status status = ::relief::WriteFileAtomic(f.json, all.dump(2) + "\n");
    if (!status.ok()) return WriteFailure("stats", status);
  }
  if (std::ferror(stdout)) {
    std::fprintf(stderr, "relief stats: cannot write to standard output\n");
    return 1;
  }
  return failures > 0 ? 2 : 0;
}

}  // namespace

Command AddStatsCommand(CLI::App& parent) {
  auto flags = std::make_shared<StatsFlags>();
  CLI::App* app = parent.add_subcommand(
      "stats",
      "Image statistics of image files as TSV on stdout: file, pixels, "
      "mean, sd, p5, p50, p95, contrast, blackshot (values in [0, 1]; colour "
      "reduced with Rec. 709 weights), over the object's pixels: those of "
      "--mask, else the object mask relief render stored in a PNG, else "
      "alpha >= 0.5, else every pixel (a photograph is all object).");
  app->add_option("images", flags->images, "image files")->required();
  app->add_option("--mask", flags->mask,
                  "object mask for every IMAGE (each of its size): pixels "
                  "where the mask is 1 (255 in 8 bits, as relief render "
                  "--mask writes it) count");
  AddMemoryFlag(app, &flags->image);
  app->add_option("--black-level", flags->black_level,
                  "gray level at or below which a pixel is blackshot")
      ->capture_default_str();
  app->add_option("--json", flags->json,
                  "also write every image's statistics with its 256-bin "
                  "histogram, skewness, kurtosis and bimodality as JSON");
  app->footer(
      "contrast = (p95 - p5) / (2 p50), n/a when p50 = 0. Unreadable files, "
      "and files with values outside [0, 1] (NaN, infinite, negative or "
      "above 1: such a texture is refused by relief render too), are "
      "reported on stderr (exit status 2); the others are still printed. "
      "The JSON names the mask each image's statistics used.");
  return {app, [flags] { return RunStats(*flags); }};
}

}  // namespace relief::app
