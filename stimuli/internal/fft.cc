#include "fft.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdint>

namespace relief::stimuli::internal {

namespace {

// exp(-2 pi i k / n) with the angle reduced exactly to the first half turn.
Complex Root(int64_t k, int64_t n) {
  k %= n;
  if (k < 0) k += n;
  const double angle = -2.0 * M_PI * double(k) / double(n);
  return {std::cos(angle), std::sin(angle)};
}

}  // namespace

Fft::Fft(int n) : n_(n) {
  if ((n & (n - 1)) == 0) {
    log2n_ = 0;
    while ((1 << log2n_) < n) ++log2n_;
    twiddle_.resize(std::max(1, n / 2));
    for (int k = 0; k < n / 2; ++k) twiddle_[k] = Root(k, n);
    reverse_.resize(n);
    for (int i = 0; i < n; ++i) {
      int r = 0;
      for (int b = 0; b < log2n_; ++b) r |= ((i >> b) & 1) << (log2n_ - 1 - b);
      reverse_[i] = r;
    }
    return;
  }
  // Bluestein: x_j exp(-pi i j^2/n) convolved with exp(+pi i j^2/n).
  int m = 1;
  while (m < 2 * n - 1) m <<= 1;
  inner_ = std::make_unique<Fft>(m);
  chirp_.resize(n);
  for (int j = 0; j < n; ++j) {
    // exp(-pi i j^2 / n) = Root(j^2 mod 2n, 2n).
    chirp_[j] = Root((int64_t(j) * j) % (2 * int64_t(n)), 2 * int64_t(n));
  }
  kernel_fft_.assign(m, Complex(0, 0));
  kernel_fft_[0] = std::conj(chirp_[0]);
  for (int j = 1; j < n; ++j) {
    kernel_fft_[j] = kernel_fft_[m - j] = std::conj(chirp_[j]);
  }
  inner_->Transform(kernel_fft_.data(), -1);
}

Fft::~Fft() = default;

void Fft::Radix2(Complex* a, int sign) const {
  const int n = n_;
  for (int i = 0; i < n; ++i) {
    const int r = reverse_[i];
    if (i < r) std::swap(a[i], a[r]);
  }
  for (int len = 2; len <= n; len <<= 1) {
    const int half = len / 2;
    const int step = n / len;
    for (int start = 0; start < n; start += len) {
      for (int k = 0; k < half; ++k) {
        Complex w = twiddle_[k * step];
        if (sign > 0) w = std::conj(w);
        const Complex u = a[start + k];
        const Complex v = a[start + k + half] * w;
        a[start + k] = u + v;
        a[start + k + half] = u - v;
      }
    }
  }
}

void Fft::Transform(Complex* data, int sign, int stride) const {
  if (n_ <= 1) return;
  if (log2n_ >= 0) {
    if (stride == 1) {
      Radix2(data, sign);
      return;
    }
    std::vector<Complex> a(n_);
    for (int i = 0; i < n_; ++i) a[i] = data[size_t(i) * stride];
    Radix2(a.data(), sign);
    for (int i = 0; i < n_; ++i) data[size_t(i) * stride] = a[i];
    return;
  }
  // The inverse of length n is the conjugate of the forward transform of
  // the conjugate.
  const int m = inner_->size();
  std::vector<Complex> a(m, Complex(0, 0));
  for (int j = 0; j < n_; ++j) {
    Complex x = data[size_t(j) * stride];
    if (sign > 0) x = std::conj(x);
    a[j] = x * chirp_[j];
  }
  inner_->Transform(a.data(), -1);
  for (int k = 0; k < m; ++k) a[k] *= kernel_fft_[k];
  inner_->Transform(a.data(), +1);
  const double inv = 1.0 / m;
  for (int k = 0; k < n_; ++k) {
    Complex y = a[k] * inv * chirp_[k];
    if (sign > 0) y = std::conj(y);
    data[size_t(k) * stride] = y;
  }
}

void Fft2d(std::vector<Complex>* data, int width, int height, int sign) {
  Complex* d = data->data();
  const Fft rows(width);
  tbb::parallel_for(tbb::blocked_range<int>(0, height, 8),
                    [&](const tbb::blocked_range<int>& r) {
                      for (int y = r.begin(); y < r.end(); ++y) {
                        rows.Transform(d + size_t(y) * width, sign);
                      }
                    });
  const Fft cols(height);
  // Columns in blocks of 8: gathered into contiguous scratch for locality.
  tbb::parallel_for(tbb::blocked_range<int>(0, width, 8),
                    [&](const tbb::blocked_range<int>& r) {
                      std::vector<Complex> col(height);
                      for (int x = r.begin(); x < r.end(); ++x) {
                        for (int y = 0; y < height; ++y)
                          col[y] = d[size_t(y) * width + x];
                        cols.Transform(col.data(), sign);
                        for (int y = 0; y < height; ++y)
                          d[size_t(y) * width + x] = col[y];
                      }
                    });
}

}  // namespace relief::stimuli::internal
