#include "relief/stimuli/random_field.h"

#include <cmath>
#include <vector>

namespace relief::stimuli {

uint64_t SplitMix64::Next() {
  uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

double SplitMix64::Uniform() { return (Next() >> 11) * 0x1.0p-53; }

double SplitMix64::Normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u1 = Uniform();
  while (u1 <= 0.0) u1 = Uniform();
  const double u2 = Uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(2.0 * M_PI * u2);
  has_spare_ = true;
  return r * std::cos(2.0 * M_PI * u2);
}

namespace {

// Circular convolution of each row (stride 1) or column (stride width) with
// a symmetric kernel.
void ConvolvePeriodic(std::vector<double>& field, int width, int height,
                      const std::vector<double>& kernel, bool rows) {
  const int radius = static_cast<int>(kernel.size()) / 2;
  const int n = rows ? width : height;
  const int lines = rows ? height : width;
  std::vector<double> line(n), out(n);
  for (int j = 0; j < lines; ++j) {
    for (int i = 0; i < n; ++i) {
      line[i] =
          rows ? field[size_t(j) * width + i] : field[size_t(i) * width + j];
    }
    for (int i = 0; i < n; ++i) {
      double sum = 0;
      for (int k = -radius; k <= radius; ++k) {
        int idx = (i + k) % n;
        if (idx < 0) idx += n;
        sum += kernel[k + radius] * line[idx];
      }
      out[i] = sum;
    }
    for (int i = 0; i < n; ++i) {
      if (rows) {
        field[size_t(j) * width + i] = out[i];
      } else {
        field[size_t(i) * width + j] = out[i];
      }
    }
  }
}

}  // namespace

std::vector<double> PeriodicGaussianField(int width, int height,
                                          double sigma_px, uint64_t seed) {
  std::vector<double> field(size_t(width) * height);
  SplitMix64 rng(seed);
  for (double& v : field) v = rng.Normal();
  if (sigma_px > 0) {
    const int radius = static_cast<int>(std::ceil(4.0 * sigma_px));
    std::vector<double> kernel(2 * radius + 1);
    for (int k = -radius; k <= radius; ++k) {
      kernel[k + radius] = std::exp(-0.5 * k * k / (sigma_px * sigma_px));
    }
    ConvolvePeriodic(field, width, height, kernel, /*rows=*/true);
    ConvolvePeriodic(field, width, height, kernel, /*rows=*/false);
  }
  double mean = 0;
  for (double v : field) mean += v;
  mean /= field.size();
  double var = 0;
  for (double v : field) var += (v - mean) * (v - mean);
  var /= field.size();
  const double scale = var > 0 ? 1.0 / std::sqrt(var) : 0.0;
  for (double& v : field) v = (v - mean) * scale;
  return field;
}

}  // namespace relief::stimuli
