// Renders the built-in plaster texture through the installed
// relief::stimuli under the plane contract: a 2.5D plane at the texture's
// size, every pixel in [0, 1] and seen by the object. Exit status 0 when
// it is.
#include <cstdio>
#include <string>

#include "relief/stimuli/renderer.h"
#include "relief/stimuli/texture.h"

int main() {
  namespace st = relief::stimuli;
  std::string error;
  const st::TexturePtr texture = st::LoadTexture("builtin:plaster", {}, &error);
  if (!texture) {
    std::fprintf(stderr, "render_consumer: %s\n", error.c_str());
    return 1;
  }
  st::RenderOptions options;
  options.shading.mode = st::Mode::k25D;
  st::Renderer renderer;
  st::RenderResult result;
  if (!renderer.Render(texture, options, &result, &error)) {
    std::fprintf(stderr, "render_consumer: %s\n", error.c_str());
    return 1;
  }
  if (result.width != texture->width() || result.height != texture->height() ||
      result.coverage->object_pixels != int64_t{result.width} * result.height) {
    std::fprintf(stderr, "render_consumer: not the plane contract\n");
    return 1;
  }
  for (float v : result.pixels) {
    if (!(v >= 0.0f && v <= 1.0f)) return 1;
  }
  std::printf("rendered %dx%d\n", result.width, result.height);
  return 0;
}
