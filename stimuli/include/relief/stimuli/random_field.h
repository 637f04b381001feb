// Deterministic random numbers and periodic Gaussian random fields, used by
// the built-in textures and the rough-surface reference.
#ifndef RELIEF_STIMULI_RANDOM_FIELD_H_
#define RELIEF_STIMULI_RANDOM_FIELD_H_

#include <cstdint>
#include <vector>

namespace relief::stimuli {

/// SplitMix64: a small counter-based generator whose output is the same on
/// every platform and standard library (unlike std::normal_distribution).
class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  uint64_t Next();
  /// Uniform in [0, 1), 53 random bits.
  double Uniform();
  /// Standard normal (Box-Muller, both values used in turn).
  double Normal();

 private:
  uint64_t state_;
  double spare_ = 0;
  bool has_spare_ = false;
};

/// A width x height field, row-major, periodic in both directions: white
/// Gaussian noise circularly convolved with a Gaussian kernel of standard
/// deviation `sigma_px` pixels (0 gives white noise), then scaled to zero
/// mean and unit variance. Its correlation function is
/// exp(-r^2 / (4 sigma_px^2)). Deterministic in `seed`.
std::vector<double> PeriodicGaussianField(int width, int height,
                                          double sigma_px, uint64_t seed);

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_RANDOM_FIELD_H_
