// libFuzzer target: the image loader (stimuli::LoadTexture on a file:
// stimuli::ReadImageFile's own PNG and PGM/PPM decoders and header checks,
// the image module's OpenImageIO readers behind them, then the texel
// checks), on any bytes, named .png, .tif, .exr, .pgm, .gif or .jpg (the
// first input byte picks the name; OpenImageIO tries the reader of the
// extension first). A texture that loads has finite texels in [0, 1] and a
// median among them; a file's declared size never makes the loader exceed
// libFuzzer's memory limit (the memory budget and the file-size checks
// refuse it first).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "relief/stimuli/texture.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const char* const kExtensions[] = {"png", "tif", "exr",
                                            "pgm", "gif", "jpg"};
  const std::string name = std::string("image.") + kExtensions[data[0] % 6];
  const std::string path = relief::fuzz::WriteInput(data + 1, size - 1, name);
  relief::stimuli::TextureLoadOptions options;
  options.max_texels = int64_t{1} << 18;  // memory and time per input bounded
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
