// `relief stimuli --encode` against relief run: an image encoded for a
// display's gamma or calibration table, decoded with its PNG tag (read from
// the chunk bytes: the gAMA power, the ICC profile's curve), gives the
// luminance that relief run shows for the same linear value through
// DisplayTransfer (app/presentation.h): at 8 bits exactly what the runner
// shows (the drive rounded to 8 bits, then the display's forward
// transfer), at 16 bits the intended luminance lo + t (hi - lo).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "presentation.h"
#include "relief/stimuli/image_encoding.h"
#include "relief/stimuli/image_io.h"
#include "tests/stimuli/png_tags.h"
#include "tests/stimuli/test_util.h"

namespace relief::app {
namespace {

using stimuli::ImageEncoding;
using stimuli::SampleFormat;

struct Errors {
  double shown_8bit = 0;  // against what relief run shows, 1/255 of range
  double intended_16bit = 0;
};

// Writes the ramp t = k / (n - 1) encoded with `encoding` at 8 and 16 bits
// and compares each decoded value with `transfer`.
Errors Compare(const ImageEncoding& encoding, const DisplayTransfer& transfer,
               const testing::TempDir& dir) {
  constexpr int n = 2048;
  std::vector<float> ramp(n);
  for (int k = 0; k < n; ++k) ramp[size_t(k)] = float(double(k) / (n - 1));
  const bool table = transfer.kind() == DisplayTransfer::Kind::kCalibration;
  const double lo = table ? transfer.table().front().second : 0.0;
  const double hi = table ? transfer.table().back().second : 1.0;
  Errors errors;
  for (const SampleFormat format :
       {SampleFormat::kUInt8, SampleFormat::kUInt16}) {
    const std::string path = dir.File("ramp.png");
    stimuli::ImageWriteOptions options;
    options.encoding = &encoding;
    options.durability = Durability::kNoSync;
    EXPECT_TRUE(
        stimuli::WriteImageFile(path, n, 1, 1, ramp.data(), format, options)
            .ok());
    const testing::PngTags tags = testing::ReadPngTags(path);
    testing::IccProfile icc;
    if (!tags.icc.empty()) icc = testing::ParseIcc(tags.icc);
    stimuli::Image image;
    EXPECT_TRUE(stimuli::ReadImageFile(path, {}, &image).ok());
    for (int k = 0; k < n; ++k) {
      const double t = ramp[size_t(k)];
      // The file's luminance, in the display's units (cd/m² for a table).
      const double file =
          hi * testing::DecodeTagged(tags, tags.icc.empty() ? nullptr : &icc,
                                     image.Value(size_t(k)));
      const double drive = transfer.Map(t);
      if (format == SampleFormat::kUInt8) {
        const double shown =
            transfer.Luminance(transfer.Quantize(drive, k, 0) / 255.0);
        errors.shown_8bit = std::max(
            errors.shown_8bit, std::fabs(file - shown) / (hi - lo) * 255.0);
      } else {
        const double intended = transfer.Luminance(drive);
        EXPECT_NEAR(intended, lo + t * (hi - lo), 1e-9 * hi);
        errors.intended_16bit =
            std::max(errors.intended_16bit,
                     std::fabs(file - intended) / (hi - lo) * 255.0);
      }
    }
  }
  return errors;
}

TEST(ImageEncodingRunTest, GammaFilesShowWhatReliefRunShows) {
  testing::TempDir dir;
  for (const double g : {1.8, 2.2, 2.6}) {
    const Errors e =
        Compare(ImageEncoding::Gamma(g), DisplayTransfer::Gamma(g), dir);
    std::printf(
        "gamma %.1f: 8-bit vs relief run %.4f/255, 16-bit vs "
        "intended %.4f/255\n",
        g, e.shown_8bit, e.intended_16bit);
    // (gAMA stores 1/G to 5 digits: 45455 for 2.2.)
    EXPECT_LT(e.shown_8bit, 0.01) << g;
    EXPECT_LT(e.intended_16bit, 0.02) << g;
  }
}

TEST(ImageEncodingRunTest, CalibratedFilesShowWhatReliefRunShows) {
  testing::TempDir dir;
  // A 9-point table with a black level, a 3-point one and a 256-point one
  // (gamma 2.4 with a black of 0.3 of 150 cd/m²).
  std::vector<std::vector<std::pair<int, double>>> tables = {
      {{0, 0.4},
       {32, 1.1},
       {64, 4.2},
       {96, 10.3},
       {128, 19.8},
       {160, 33.5},
       {192, 51.6},
       {224, 74.9},
       {255, 103.2}},
      {{0, 0.5}, {128, 20}, {255, 120}},
      {}};
  for (int d = 0; d < 256; ++d) {
    tables[2].emplace_back(d, 0.3 + 149.7 * std::pow(d / 255.0, 2.4));
  }
  for (const auto& table : tables) {
    const DisplayTransfer transfer = DisplayTransfer::Calibration(table);
    ASSERT_EQ(transfer.kind(), DisplayTransfer::Kind::kCalibration);
    const Errors e =
        Compare(ImageEncoding::Calibration(table, "t.tsv"), transfer, dir);
    std::printf(
        "calibration table of %zu points: 8-bit vs relief run "
        "%.4f/255, 16-bit vs intended %.4f/255\n",
        table.size(), e.shown_8bit, e.intended_16bit);
    // The ICC curve holds the table at the 256 digital values to 1/65535
    // of white.
    EXPECT_LT(e.shown_8bit, 0.01) << table.size();
    EXPECT_LT(e.intended_16bit, 0.02) << table.size();
  }
}

}  // namespace
}  // namespace relief::app
