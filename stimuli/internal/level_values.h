// What the CPU renderer leaves with a render whose every pixel is the
// value of its texel's level (the plane contract of a gray texture with
// levels, per-level tables): the value of each level and the texture's
// level counts, both made when first asked for, so that the statistics
// need not derive them from the pixels (level_statistics.h). The
// statistics check the pixels' sum and second moment against them.
#ifndef RELIEF_STIMULI_INTERNAL_LEVEL_VALUES_H_
#define RELIEF_STIMULI_INTERNAL_LEVEL_VALUES_H_

#include <cstdint>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "kernel_types.h"
#include "relief/stimuli/tables.h"
#include "relief/stimuli/texture.h"

namespace relief::stimuli::internal {

/// The number of texels of each level of a texture with levels (256 or
/// 65536 counts), counted once, when first asked for; shared by the
/// renders of one texture.
class LevelHistogram {
 public:
  explicit LevelHistogram(TexturePtr texture) : texture_(std::move(texture)) {}
  const TexturePtr& texture() const { return texture_; }
  const std::vector<int64_t>& counts() const;

 private:
  TexturePtr texture_;
  mutable std::once_flag once_;
  mutable std::vector<int64_t> counts_;
};

/// One render's levels: each texel of `histogram->texture()` shown by one
/// pixel, through kernels of `isa` under constant light and normal.
class LevelValues {
 public:
  LevelValues(std::shared_ptr<const LevelHistogram> histogram,
              std::shared_ptr<const ShadingTables> tables, Isa isa,
              const float light[3], const float normal[3]);
  const Texture& texture() const { return *histogram_->texture(); }
  const std::vector<int64_t>& counts() const { return histogram_->counts(); }
  /// The value the kernels give a sample of each level (all levels in one
  /// run a multiple of every kernel width long: the vector code's values).
  const std::vector<float>& values() const;

 private:
  std::shared_ptr<const LevelHistogram> histogram_;
  std::shared_ptr<const ShadingTables> tables_;
  Isa isa_;
  float light_[3], normal_[3];
  mutable std::once_flag once_;
  mutable std::vector<float> values_;
};

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_LEVEL_VALUES_H_
