// libFuzzer target: the image loader (stimuli::LoadTexture on a file:
// OpenImageIO's readers behind stimuli::ReadImage, then the texel checks),
// on any bytes, as PNG, TIFF and EXR (the first input byte picks the
// extension, which selects OpenImageIO's reader first). A texture that
// loads has finite texels in [0, 1] and a median among them.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "relief/stimuli/texture.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const char* const kExtensions[] = {"png", "tif", "exr", "pgm"};
  const std::string name = std::string("image.") + kExtensions[data[0] % 4];
  const std::string path = relief::fuzz::WriteInput(data + 1, size - 1, name);
  relief::stimuli::TextureLoadOptions options;
  options.max_texels = int64_t{1} << 20;  // memory and time per input bounded
  options.use_cache = false;
  std::string error;
  const relief::stimuli::TexturePtr t =
      relief::stimuli::LoadTexture(path, options, &error);
  if (!t) {
    if (error.empty()) relief::fuzz::Fail("rejected without a reason");
    if (error.find('\n') != std::string::npos) {
      relief::fuzz::Fail("error is not one line: " + error);
    }
    return 0;
  }
  for (double v : t->gray()) {
    if (!(v >= 0.0 && v <= 1.0)) relief::fuzz::Fail("texel outside [0, 1]");
  }
  const double m = t->Median();
  if (!(m >= 0.0 && m <= 1.0)) relief::fuzz::Fail("median outside [0, 1]");
  return 0;
}
