// A small complex FFT for the spectral synthesis of height fields: radix-2
// for powers of two, Bluestein's chirp-z for every other length. Double
// precision, deterministic (no planner, no platform-dependent kernels).
#ifndef RELIEF_STIMULI_INTERNAL_FFT_H_
#define RELIEF_STIMULI_INTERNAL_FFT_H_

#include <complex>
#include <memory>
#include <vector>

namespace relief::stimuli::internal {

using Complex = std::complex<double>;

/// A transform of one length n >= 1. Transform is const and thread-safe.
class Fft {
 public:
  explicit Fft(int n);
  ~Fft();
  Fft(const Fft&) = delete;
  Fft& operator=(const Fft&) = delete;

  int size() const { return n_; }

  /// In place, unnormalised: X_k = sum_j x_j exp(sign * 2 pi i j k / n),
  /// sign = -1 (forward) or +1 (inverse). `stride` is the distance between
  /// consecutive elements of `data`.
  void Transform(Complex* data, int sign, int stride = 1) const;

 private:
  void Radix2(Complex* a, int sign) const;

  int n_ = 0;
  int log2n_ = -1;                // >= 0 for powers of two
  std::vector<Complex> twiddle_;  // exp(-2 pi i k / n), k < n / 2
  std::vector<int> reverse_;      // bit reversal permutation
  // Bluestein: the chirp exp(-pi i k^2 / n) and the FFT of its conjugate,
  // both for the power-of-two length of the convolution.
  std::unique_ptr<Fft> inner_;
  std::vector<Complex> chirp_;
  std::vector<Complex> kernel_fft_;
};

/// 2D transform of a row-major width x height array, in place, rows then
/// columns, unnormalised; rows and columns run in parallel.
void Fft2d(std::vector<Complex>* data, int width, int height, int sign);

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_FFT_H_
