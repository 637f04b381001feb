#include "relief/stimuli/image_io.h"

#include <OpenImageIO/imageio.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <system_error>

#include "relief/base/format.h"
#include "relief/base/text.h"

namespace relief::stimuli {

namespace fs = std::filesystem;

namespace {

// Points stderr at /dev/null for its lifetime, so that image libraries
// that print their own diagnostics (libpng does) leave the one-line error
// to us. Process-wide, so it is held only around the calls into the
// image library and serialized.
class QuietStderr {
 public:
  QuietStderr() : lock_(Mutex()) {
    std::fflush(stderr);
    saved_ = ::dup(2);
    const int null = ::open("/dev/null", O_WRONLY);
    if (saved_ >= 0 && null >= 0) ::dup2(null, 2);
    if (null >= 0) ::close(null);
  }
  ~QuietStderr() {
    std::fflush(stderr);
    if (saved_ >= 0) {
      ::dup2(saved_, 2);
      ::close(saved_);
    }
  }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  static std::mutex& Mutex() {
    static std::mutex mutex;
    return mutex;
  }
  std::lock_guard<std::mutex> lock_;
  int saved_ = -1;
};

}  // namespace

bool ReadImage(const std::string& path, const ImageReadLimits& limits,
               ImageData* image, std::string* error) {
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    *error = path + ": no such file";
    return false;
  }
  if (fs::is_directory(path, ec)) {
    *error = path + ": is a directory, not an image";
    return false;
  }
  // Stored values, not premultiplied by alpha; and libpng's own messages
  // kept off stderr (the error comes back as one line instead).
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  QuietStderr quiet;
  auto in = OIIO::ImageInput::open(path, &config);
  if (!in) {
    std::string why = ::relief::CollapseWhitespace(OIIO::geterror());
    if (why.empty()) why = "not a readable image";
    *error = path + ": cannot read image: " + why;
    return false;
  }
  const OIIO::ImageSpec spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) {
    *error = path + ": image has zero size (" + std::to_string(spec.width) +
             "x" + std::to_string(spec.height) + ", " +
             std::to_string(spec.nchannels) + " channels)";
    return false;
  }
  if (spec.depth > 1) {
    *error = path + ": volume images are not supported";
    return false;
  }
  if (spec.width > limits.max_dimension || spec.height > limits.max_dimension ||
      int64_t{spec.width} * spec.height > limits.max_pixels) {
    *error = path + ": declared size " + std::to_string(spec.width) + "x" +
             std::to_string(spec.height) + " exceeds the limit of " +
             std::to_string(limits.max_dimension) + " per side and " +
             std::to_string(limits.max_pixels) + " pixels";
    return false;
  }
  if (spec.nchannels > 4) {
    *error = path + ": " + std::to_string(spec.nchannels) +
             " channels; expected gray, gray+alpha, RGB or RGBA";
    return false;
  }
  const int nch = spec.nchannels;
  const size_t n = size_t(spec.width) * size_t(spec.height) * nch;
  image->width = spec.width;
  image->height = spec.height;
  image->channels = nch;
  image->alpha_channel = spec.alpha_channel;
  if (image->alpha_channel < 0 && (nch == 2 || nch == 4)) {
    image->alpha_channel = nch - 1;
  }
  image->values.resize(n);
  bool ok = false;
  switch (spec.format.basetype) {
    case OIIO::TypeDesc::UINT8: {
      image->format = SampleFormat::kUInt8;
      std::vector<uint8_t> buf(n);
      ok = in->read_image(0, 0, 0, nch, OIIO::TypeDesc::UINT8, buf.data());
      for (size_t i = 0; i < n; ++i) image->values[i] = buf[i] / 255.0;
      break;
    }
    case OIIO::TypeDesc::UINT16: {
      image->format = SampleFormat::kUInt16;
      std::vector<uint16_t> buf(n);
      ok = in->read_image(0, 0, 0, nch, OIIO::TypeDesc::UINT16, buf.data());
      for (size_t i = 0; i < n; ++i) image->values[i] = buf[i] / 65535.0;
      break;
    }
    case OIIO::TypeDesc::HALF:
    case OIIO::TypeDesc::FLOAT:
    case OIIO::TypeDesc::DOUBLE: {
      image->format = SampleFormat::kFloat;
      std::vector<float> buf(n);
      ok = in->read_image(0, 0, 0, nch, OIIO::TypeDesc::FLOAT, buf.data());
      for (size_t i = 0; i < n; ++i) image->values[i] = buf[i];
      break;
    }
    default:
      *error = path + ": unsupported sample type " +
               std::string(spec.format.c_str()) +
               " (expected 8-bit, 16-bit or float)";
      return false;
  }
  if (!ok) {
    std::string why = ::relief::CollapseWhitespace(in->geterror());
    if (why.empty()) why = "the pixel data is truncated or corrupt";
    *error = path + ": cannot read pixels: " + why;
    return false;
  }
  in->close();
  return true;
}

namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(c));
  return s;
}

}  // namespace

bool WriteImage(const std::string& path, int width, int height, int channels,
                const float* pixels, SampleFormat format, std::string* error) {
  if (width <= 0 || height <= 0 || channels <= 0) {
    *error = path + ": nothing to write (" + std::to_string(width) + "x" +
             std::to_string(height) + ")";
    return false;
  }
  const fs::path target(path);
  const std::string ext = Lower(target.extension().string());
  auto probe = OIIO::ImageOutput::create(path);
  if (!probe) {
    *error = path + ": cannot write images of type '" + ext + "'";
    return false;
  }
  const std::string fmt = probe->format_name();
  probe.reset();
  const bool float_ok = fmt == "openexr" || fmt == "tiff" || fmt == "hdr" ||
                        fmt == "fits" || fmt == "pnm";
  const bool u16_ok = fmt != "jpeg" && fmt != "bmp" && fmt != "gif";
  OIIO::TypeDesc type = OIIO::TypeDesc::UINT8;
  if (format == SampleFormat::kFloat) {
    type = float_ok ? OIIO::TypeDesc::FLOAT
                    : (u16_ok ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::UINT8);
  } else if (format == SampleFormat::kUInt16) {
    type = u16_ok ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::UINT8;
  } else if (fmt == "openexr") {
    type = OIIO::TypeDesc::HALF;  // EXR has no 8-bit samples
  }

  const size_t n = size_t(width) * height * channels;
  std::vector<uint8_t> bytes;
  std::vector<uint16_t> words;
  std::vector<float> floats;
  const void* data = nullptr;
  auto clamp01 = [](float v) {
    return std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f);
  };
  if (type == OIIO::TypeDesc::UINT8) {
    bytes.resize(n);
    for (size_t i = 0; i < n; ++i) {
      bytes[i] = static_cast<uint8_t>(std::lround(255.0 * clamp01(pixels[i])));
    }
    data = bytes.data();
  } else if (type == OIIO::TypeDesc::UINT16) {
    words.resize(n);
    for (size_t i = 0; i < n; ++i) {
      words[i] =
          static_cast<uint16_t>(std::lround(65535.0 * clamp01(pixels[i])));
    }
    data = words.data();
  } else {
    floats.resize(n);
    for (size_t i = 0; i < n; ++i) floats[i] = clamp01(pixels[i]);
    data = floats.data();
  }

  std::error_code ec;
  const fs::path dir = target.has_parent_path() ? target.parent_path() : ".";
  if (!fs::is_directory(dir, ec)) {
    *error = path + ": folder " + dir.string() + " does not exist";
    return false;
  }
  const fs::path temp =
      dir / ("." + target.stem().string() + ".partial-" +
             std::to_string(::getpid()) + target.extension().string());
  auto out = OIIO::ImageOutput::create(temp.string());
  OIIO::ImageSpec spec(
      width, height, channels,
      type == OIIO::TypeDesc::HALF ? OIIO::TypeDesc::HALF : type);
  const OIIO::TypeDesc in_type =
      type == OIIO::TypeDesc::HALF ? OIIO::TypeDesc::FLOAT : type;
  bool ok =
      out && out->open(temp.string(), spec) && out->write_image(in_type, data);
  if (out) ok = out->close() && ok;
  if (!ok) {
    std::string why = out ? ::relief::CollapseWhitespace(out->geterror())
                          : ::relief::CollapseWhitespace(OIIO::geterror());
    fs::remove(temp, ec);
    *error = path + ": cannot write: " + (why.empty() ? "I/O error" : why);
    return false;
  }
  fs::rename(temp, target, ec);
  if (ec) {
    *error = path + ": cannot write: " + ec.message();
    fs::remove(temp, ec);
    return false;
  }
  return true;
}

}  // namespace relief::stimuli
