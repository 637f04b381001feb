#include "mipmap.h"

#include <algorithm>
#include <cmath>

namespace relief::stimuli::gl::internal {

namespace {

// Overlap weights of an area resampling from n to m texels along one axis:
// destination texel j covers [j n / m, (j + 1) n / m) of the source.
struct Tap {
  int first = 0;
  std::vector<double> weights;  // sum to 1
};

std::vector<Tap> AreaTaps(int n, int m) {
  std::vector<Tap> taps(m);
  const double ratio = double(n) / m;
  for (int j = 0; j < m; ++j) {
    const double lo = j * ratio, hi = (j + 1) * ratio;
    const int first = int(std::floor(lo));
    const int last = std::min(n - 1, int(std::ceil(hi)) - 1);
    taps[j].first = first;
    for (int i = first; i <= last; ++i) {
      const double overlap = std::min(hi, i + 1.0) - std::max(lo, double(i));
      taps[j].weights.push_back(overlap / ratio);
    }
  }
  return taps;
}

// One level from the previous one (both as double), separably.
void Reduce(int w, int h, int c, const std::vector<double>& src, int w2, int h2,
            std::vector<double>* dst) {
  const std::vector<Tap> tx = AreaTaps(w, w2), ty = AreaTaps(h, h2);
  std::vector<double> rows(size_t(w2) * h * c, 0.0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w2; ++x) {
      for (size_t k = 0; k < tx[x].weights.size(); ++k) {
        const double wgt = tx[x].weights[k];
        const double* s = &src[(size_t(y) * w + tx[x].first + k) * c];
        double* d = &rows[(size_t(y) * w2 + x) * c];
        for (int ch = 0; ch < c; ++ch) d[ch] += wgt * s[ch];
      }
    }
  }
  dst->assign(size_t(w2) * h2 * c, 0.0);
  for (int y = 0; y < h2; ++y) {
    for (size_t k = 0; k < ty[y].weights.size(); ++k) {
      const double wgt = ty[y].weights[k];
      const double* s = &rows[size_t(ty[y].first + k) * w2 * c];
      double* d = &(*dst)[size_t(y) * w2 * c];
      for (size_t i = 0; i < size_t(w2) * c; ++i) d[i] += wgt * s[i];
    }
  }
}

}  // namespace

std::vector<MipLevel> BuildMipChain(int width, int height, int channels,
                                    const float* base) {
  std::vector<MipLevel> levels;
  std::vector<double> cur(base, base + size_t(width) * height * channels);
  std::vector<double> next;
  int w = width, h = height;
  while (w > 1 || h > 1) {
    const int w2 = std::max(1, w / 2), h2 = std::max(1, h / 2);
    Reduce(w, h, channels, cur, w2, h2, &next);
    MipLevel level;
    level.width = w2;
    level.height = h2;
    level.data.assign(next.begin(), next.end());
    levels.push_back(std::move(level));
    cur.swap(next);
    w = w2;
    h = h2;
  }
  return levels;
}

}  // namespace relief::stimuli::gl::internal
