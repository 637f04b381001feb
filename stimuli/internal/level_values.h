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

/// One render's levels: each texel of `texture` shown by one pixel,
/// through kernels of `isa` under constant light and normal.
class LevelValues {
 public:
  LevelValues(TexturePtr texture, std::shared_ptr<const ShadingTables> tables,
              Isa isa, const float light[3], const float normal[3]);
  const Texture& texture() const { return *texture_; }
  /// The texels of each level: the differences of the texture's own counts
  /// (Texture::CountsAtOrBelowLevels), made when first asked for.
  const std::vector<int64_t>& counts() const;
  /// The value the kernels give a sample of each level (all levels in one
  /// run a multiple of every kernel width long: the vector code's values).
  const std::vector<float>& values() const;

 private:
  TexturePtr texture_;
  std::shared_ptr<const ShadingTables> tables_;
  Isa isa_;
  float light_[3], normal_[3];
  mutable std::once_flag counts_once_, values_once_;
  mutable std::vector<int64_t> counts_;
  mutable std::vector<float> values_;
};

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_LEVEL_VALUES_H_
