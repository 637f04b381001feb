// Mip chains of the per-texel tables, built on the CPU in double precision
// so that every level is the exact area average of the texels it covers
// (a GL driver's glGenerateMipmap need not be, for odd sizes or float
// formats). No GL here.
#ifndef RELIEF_STIMULI_GL_INTERNAL_MIPMAP_H_
#define RELIEF_STIMULI_GL_INTERNAL_MIPMAP_H_

#include <vector>

namespace relief::stimuli::gl::internal {

/// One mip level: width x height texels of `channels` interleaved floats,
/// rows in the order of the base level.
struct MipLevel {
  int width = 0;
  int height = 0;
  std::vector<float> data;
};

/// Levels 1, 2, ... down to 1 x 1 of the chain whose level 0 is `base`
/// (width x height x channels floats, width and height >= 1). Level sizes
/// follow GL: max(1, floor(n / 2)) per axis. Each texel of a level is the
/// area average, in double, of the region of level 0 it covers: with odd
/// sizes a texel of the next level covers n / floor(n / 2) texels, partial
/// texels weighted by their overlap. Empty for a 1 x 1 base.
std::vector<MipLevel> BuildMipChain(int width, int height, int channels,
                                    const float* base);

}  // namespace relief::stimuli::gl::internal

#endif  // RELIEF_STIMULI_GL_INTERNAL_MIPMAP_H_
