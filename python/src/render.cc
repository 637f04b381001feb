// Textures, renders, statistics and image files for Python: relief.render,
// relief.Texture, relief.statistics, relief.read_image.
//
// Arrays come in without a copy of their own: a texture or an image is read
// in place, through its strides, into the values the libraries keep (the
// texture's double-precision gray values, as a file's are). Renders go out
// without a copy: the image is the renderer's own buffer, owned by a capsule,
// and the mask and coverage are read-only views of the render's coverage.
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "app/command.h"
#include "app/render_flags.h"
#include "common.h"
#include "relief/stimuli/caches.h"
#include "relief/stimuli/image_io.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/statistics.h"
#include "relief/stimuli/statistics_fields.h"
#include "relief/stimuli/texture.h"

namespace relief::python {

bool SetRenderFlag(const std::string& key, const py::handle& value,
                   app::RenderFlags* f) {
  if (key == "object") {
    f->object = value.cast<std::string>();
  } else if (key == "mode") {
    f->mode = value.cast<std::string>();
  } else if (key == "s") {
    f->s = value.cast<double>();
  } else if (key == "theta") {
    f->theta = value.cast<double>();
  } else if (key == "phi") {
    f->phi = value.cast<double>();
  } else if (key == "size") {
    f->size = value.cast<std::string>();
  } else if (key == "fiducial") {
    f->fiducial = value.cast<std::string>();
  } else if (key == "profile") {
    f->profile = value.cast<std::string>();
  } else if (key == "roughness") {
    f->roughness = value.cast<double>();
  } else if (key == "camera") {
    f->camera = value.cast<std::string>();
  } else if (key == "fov") {
    f->fov = value.cast<double>();
  } else if (key == "mapping") {
    f->mapping = value.cast<std::string>();
  } else if (key == "texture_scale") {
    f->texture_scale = value.cast<double>();
  } else if (key == "offset") {
    f->offset = value.cast<std::string>();
  } else if (key == "rotate") {
    f->rotate = value.cast<std::string>();
  } else if (key == "background") {
    f->background = value.cast<double>();
  } else if (key == "supersample") {
    f->supersample = value.cast<int>();
  } else if (key == "threads") {
    f->threads = value.cast<int>();
  } else if (key == "linear") {
    f->linear = value.cast<bool>();
  } else if (key == "texture") {
    f->texture = value.cast<std::string>();
  } else {
    return false;
  }
  return true;
}

namespace {

using stimuli::SampleFormat;

const char* FormatName(SampleFormat format) {
  switch (format) {
    case SampleFormat::kUInt8:
      return "uint8";
    case SampleFormat::kUInt16:
      return "uint16";
    case SampleFormat::kFloat:
      return "float";
  }
  return "float";
}

SampleFormat ParseFormat(const std::string& name) {
  if (name == "uint8") return SampleFormat::kUInt8;
  if (name == "uint16") return SampleFormat::kUInt16;
  if (name == "float") return SampleFormat::kFloat;
  throw InputError("format '" + name + "' is not uint8, uint16 or float");
}

// Samples of an array (2-D, or 3-D with 1 to 4 channels last) read through
// its strides, scaled as a file's are: 8-bit v/255, 16-bit v/65535, float
// as stored.
class ArrayReader {
 public:
  ArrayReader(const py::array& array, const std::string& what) {
    const int ndim = static_cast<int>(array.ndim());
    if (ndim != 2 && ndim != 3) {
      throw InputError(what + ": an array of " + std::to_string(ndim) +
                       " dimensions; expected (height, width) or (height, "
                       "width, channels)");
    }
    height_ = static_cast<int64_t>(array.shape(0));
    width_ = static_cast<int64_t>(array.shape(1));
    channels_ = ndim == 3 ? static_cast<int>(array.shape(2)) : 1;
    if (channels_ < 1 || channels_ > 4) {
      throw InputError(what + ": " + std::to_string(channels_) +
                       " channels; expected gray, gray+alpha, RGB or RGBA");
    }
    if (height_ < 1 || width_ < 1) {
      throw InputError(what + ": an empty array (" + std::to_string(height_) +
                       " x " + std::to_string(width_) + ")");
    }
    if (height_ > (1 << 16) || width_ > (1 << 16) ||
        height_ * width_ > (int64_t{1} << 28)) {
      throw InputError(what + ": " + std::to_string(width_) + " x " +
                       std::to_string(height_) +
                       " is larger than 65536 x 65536 or 2^28 texels");
    }
    const py::dtype dtype = array.dtype();
    const char kind = dtype.kind();
    const auto size = dtype.itemsize();
    if (kind == 'u' && size == 1) {
      type_ = kU8;
      format_ = SampleFormat::kUInt8;
    } else if (kind == 'u' && size == 2) {
      type_ = kU16;
      format_ = SampleFormat::kUInt16;
    } else if (kind == 'f' && size == 4) {
      type_ = kF32;
      format_ = SampleFormat::kFloat;
    } else if (kind == 'f' && size == 8) {
      type_ = kF64;
      format_ = SampleFormat::kFloat;
    } else {
      throw InputError(what + ": dtype " +
                       std::string(py::str(dtype.attr("name"))) +
                       " is not uint8, uint16, float32 or float64");
    }
    if (!dtype.attr("isnative").cast<bool>()) {
      throw InputError(what + ": byte order is not the machine's");
    }
    data_ = static_cast<const char*>(array.data());
    stride_y_ = array.strides(0);
    stride_x_ = array.strides(1);
    stride_c_ = ndim == 3 ? array.strides(2) : 0;
  }

  int64_t width() const { return width_; }
  int64_t height() const { return height_; }
  int channels() const { return channels_; }
  SampleFormat format() const { return format_; }
  int alpha_channel() const {
    return channels_ == 2 || channels_ == 4 ? channels_ - 1 : -1;
  }

  double At(int64_t y, int64_t x, int c) const {
    const char* p = data_ + y * stride_y_ + x * stride_x_ + c * stride_c_;
    switch (type_) {
      case kU8:
        return *reinterpret_cast<const uint8_t*>(p) / 255.0;
      case kU16:
        return *reinterpret_cast<const uint16_t*>(p) / 65535.0;
      case kF32:
        return *reinterpret_cast<const float*>(p);
      case kF64:
        return *reinterpret_cast<const double*>(p);
    }
    return 0;
  }

 private:
  enum Type { kU8, kU16, kF32, kF64 };
  const char* data_ = nullptr;
  int64_t width_ = 0, height_ = 0;
  int channels_ = 1;
  py::ssize_t stride_y_ = 0, stride_x_ = 0, stride_c_ = 0;
  Type type_ = kU8;
  SampleFormat format_ = SampleFormat::kUInt8;
};

double SrgbToLinear(double v) {
  // As relief::stimuli decodes files (--linear).
  return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

double LinearToSrgb(double v) {
  // As `relief render --linear` encodes its output.
  return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

// A texture from an array, as LoadTexture makes one from a file: gray and
// gray+alpha give a gray texture, RGB and RGBA a colour one; alpha ignored.
stimuli::TexturePtr TextureFromArray(const py::array& array, bool decode_srgb,
                                     const std::string& name) {
  const ArrayReader in(array, name);
  const int64_t w = in.width(), h = in.height();
  const bool color = in.channels() >= 3;
  const bool decode = decode_srgb && in.format() != SampleFormat::kFloat;
  std::string error;
  stimuli::TexturePtr texture;
  {
    py::gil_scoped_release release;  // the array is kept alive by the caller
    if (color) {
      std::vector<double> rgb(size_t(w * h) * 3);
      for (int64_t y = 0; y < h; ++y) {
        for (int64_t x = 0; x < w; ++x) {
          for (int c = 0; c < 3; ++c) {
            double v = in.At(y, x, c);
            if (decode && v >= 0.0 && v <= 1.0) v = SrgbToLinear(v);
            rgb[size_t(y * w + x) * 3 + c] = v;
          }
        }
      }
      texture = stimuli::Texture::FromRgb(name, int(w), int(h), rgb,
                                          in.format(), &error);
    } else {
      std::vector<double> gray(size_t(w * h));
      for (int64_t y = 0; y < h; ++y) {
        for (int64_t x = 0; x < w; ++x) {
          double v = in.At(y, x, 0);
          if (decode && v >= 0.0 && v <= 1.0) v = SrgbToLinear(v);
          gray[size_t(y * w + x)] = v;
        }
      }
      texture = stimuli::Texture::FromGray(
          name, int(w), int(h), std::move(gray), in.format(), &error);
    }
  }
  if (!texture) throw InputError(error);
  return texture;
}

// The module's caches: the last 16 texture files (a file rewritten on disk
// is read again), the renders' meshes and tables. Built-ins are generated
// once per process (stimuli::Caches::Default()).
stimuli::Caches& ModuleCaches() {
  static stimuli::Caches* const caches = [] {
    stimuli::CacheCapacities capacities;
    capacities.textures = 16;
    return new stimuli::Caches(capacities);  // never destroyed
  }();
  return *caches;
}

stimuli::TexturePtr LoadTextureSource(const std::string& source,
                                      bool decode_srgb, bool use_cache) {
  stimuli::TextureLoadOptions options;
  options.decode_srgb = decode_srgb;
  options.use_cache = use_cache;
  options.caches = &ModuleCaches();
  std::string error;
  stimuli::TexturePtr texture;
  {
    py::gil_scoped_release release;
    texture = stimuli::LoadTexture(source, options, &error);
  }
  if (!texture) throw InputError(error);
  return texture;
}

// A read-only array viewing `data`, kept alive by `owner`.
template <typename T>
py::array ReadOnlyView(const T* data, std::vector<py::ssize_t> shape,
                       py::object owner, const py::dtype& dtype) {
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t stride = dtype.itemsize();
  for (size_t i = shape.size(); i-- > 0;) {
    strides[i] = stride;
    stride *= shape[i];
  }
  py::array view(dtype, shape, strides, data, owner);
  view.attr("flags").attr("writeable") = false;
  return view;
}

template <typename T>
py::capsule Own(T* object) {
  return py::capsule(object, [](void* p) { delete static_cast<T*>(p); });
}

app::RenderFlags FlagsFromDict(const py::dict& options) {
  app::RenderFlags f;
  for (const auto& [key_handle, value] : options) {
    const std::string key = py::str(key_handle);
    // The texture is render()'s first argument, not an option.
    if (key == "texture" || !SetRenderFlag(key, value, &f)) {
      throw InputError("unknown render option '" + key + "'");
    }
  }
  return f;
}

// One renderer per Python thread, keeping its geometry between renders as
// the commands' renderers do.
stimuli::Renderer& ThreadRenderer() {
  thread_local stimuli::Renderer renderer(&ModuleCaches());
  return renderer;
}

py::tuple Render(const stimuli::TexturePtr& texture, const py::dict& options) {
  const app::RenderFlags flags = FlagsFromDict(options);
  const stimuli::RenderOptions render_options = app::ToRenderOptions(flags);
  auto result = std::make_unique<stimuli::RenderResult>();
  std::string error;
  bool ok = false;
  {
    py::gil_scoped_release release;
    ok = ThreadRenderer().Render(texture, render_options, result.get(), &error);
    if (ok && flags.linear) {
      for (float& v : result->pixels) v = float(LinearToSrgb(v));
    }
  }
  if (!ok) throw InputError(error);
  const py::ssize_t h = result->height, w = result->width;
  std::vector<py::ssize_t> shape = {h, w};
  if (result->channels > 1) shape.push_back(result->channels);
  // The image: the renderer's buffer itself, owned by the array.
  auto* pixels = new std::vector<float>(std::move(result->pixels));
  py::capsule pixels_owner = Own(pixels);
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t stride = sizeof(float);
  for (size_t i = shape.size(); i-- > 0;) {
    strides[i] = stride;
    stride *= shape[i];
  }
  py::array_t<float> image(shape, strides, pixels->data(), pixels_owner);
  // The mask and the coverage: read-only views of the render's coverage
  // (shared with the renderer's cached geometry).
  auto* coverage =
      new std::shared_ptr<const stimuli::PixelCoverage>(result->coverage);
  py::capsule coverage_owner = Own(coverage);
  // uint8 0/1 viewed as bool: numpy's bool is one byte, 0 or 1.
  py::array mask = ReadOnlyView((*coverage)->mask().data(), {h, w},
                                coverage_owner, py::dtype("bool"));
  py::array fraction = ReadOnlyView((*coverage)->fraction().data(), {h, w},
                                    coverage_owner, py::dtype("float32"));
  return py::make_tuple(image, mask, fraction, FormatName(result->format),
                        StringList(result->warnings));
}

py::dict StatisticsDict(const stimuli::ImageStatistics& st) {
  py::dict d;
  stimuli::VisitStatisticsFields(st, [&d](const char* name, const auto& value) {
    using T = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<T, std::optional<double>>) {
      d[name] = OptionalNumber(value);
    } else if constexpr (std::is_same_v<T, decltype(st.histogram)>) {
      py::array_t<int64_t> histogram(256);
      std::copy(value.begin(), value.end(), histogram.mutable_data());
      d[name] = histogram;
    } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
      d[name] = StringList(value);
    } else {
      d[name] = value;
    }
  });
  return d;
}

// Statistics of an image array (values scaled as a file's; colour reduced
// by the Rec. 709 weights; an alpha channel >= 0.5 is the mask unless
// `mask` is given, as `relief stats` does with files).
py::dict Statistics(const py::array& array, const py::object& mask_object,
                    double black_level) {
  stimuli::StatisticsOptions options;
  options.black_level = black_level;
  std::string why;
  if (!options.IsValid(&why)) throw InputError("black_level: " + why);
  const ArrayReader in(array, "image");
  const int64_t w = in.width(), h = in.height();
  std::vector<uint8_t> mask;
  if (!mask_object.is_none()) {
    const py::array m = py::array::ensure(mask_object);
    if (!m || m.ndim() != 2 || m.shape(0) != h || m.shape(1) != w) {
      throw InputError("mask: not an array of the image's shape (" +
                       std::to_string(h) + ", " + std::to_string(w) + ")");
    }
    const py::array_t<bool, py::array::forcecast> b =
        py::array_t<bool, py::array::forcecast>::ensure(
            m.attr("astype")("bool", py::arg("copy") = false));
    const auto view = b.unchecked<2>();
    mask.resize(size_t(w * h));
    for (int64_t y = 0; y < h; ++y) {
      for (int64_t x = 0; x < w; ++x) mask[size_t(y * w + x)] = view(y, x);
    }
  }
  stimuli::ImageStatistics st;
  {
    py::gil_scoped_release release;
    std::vector<double> gray(size_t(w * h));
    const bool alpha_mask = mask.empty() && in.alpha_channel() >= 0;
    if (alpha_mask) mask.resize(size_t(w * h));
    for (int64_t y = 0; y < h; ++y) {
      for (int64_t x = 0; x < w; ++x) {
        const size_t i = size_t(y * w + x);
        gray[i] = in.channels() >= 3
                      ? stimuli::Luma709(in.At(y, x, 0), in.At(y, x, 1),
                                         in.At(y, x, 2))
                      : in.At(y, x, 0);
        if (alpha_mask) mask[i] = in.At(y, x, in.alpha_channel()) >= 0.5;
      }
    }
    st = stimuli::ComputeStatistics(gray, mask, options);
  }
  return StatisticsDict(st);
}

// An image file's stored values, in its own sample type.
py::array ReadImageFile(const std::string& path) {
  stimuli::ImageData image;
  std::string error;
  bool ok = false;
  {
    py::gil_scoped_release release;
    ok = stimuli::ReadImage(path, stimuli::ImageReadLimits{}, &image, &error);
  }
  if (!ok) throw InputError(error);
  std::vector<py::ssize_t> shape = {image.height, image.width};
  if (image.channels > 1) shape.push_back(image.channels);
  const size_t n = image.values.size();
  switch (image.format) {
    case SampleFormat::kUInt8: {
      py::array_t<uint8_t> out(shape);
      uint8_t* p = out.mutable_data();
      for (size_t i = 0; i < n; ++i) {
        p[i] = uint8_t(std::lround(255.0 * image.values[i]));
      }
      return out;
    }
    case SampleFormat::kUInt16: {
      py::array_t<uint16_t> out(shape);
      uint16_t* p = out.mutable_data();
      for (size_t i = 0; i < n; ++i) {
        p[i] = uint16_t(std::lround(65535.0 * image.values[i]));
      }
      return out;
    }
    case SampleFormat::kFloat:
      break;
  }
  py::array_t<float> out(shape);
  float* p = out.mutable_data();
  for (size_t i = 0; i < n; ++i) p[i] = float(image.values[i]);
  return out;
}

// A float image as `relief render --out` stores it: round(255 v) or
// round(65535 v) of v clamped to [0, 1], NaN as 0.
py::array Quantize(
    const py::array_t<float, py::array::c_style | py::array::forcecast>& image,
    const std::string& format_name) {
  const SampleFormat format = ParseFormat(format_name);
  std::vector<py::ssize_t> shape(image.shape(), image.shape() + image.ndim());
  const float* in = image.data();
  const size_t n = size_t(image.size());
  auto clamp01 = [](float v) {
    return std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f);
  };
  if (format == SampleFormat::kUInt8) {
    py::array_t<uint8_t> out(shape);
    uint8_t* p = out.mutable_data();
    for (size_t i = 0; i < n; ++i) {
      p[i] = uint8_t(std::lround(255.0 * clamp01(in[i])));
    }
    return out;
  }
  if (format == SampleFormat::kUInt16) {
    py::array_t<uint16_t> out(shape);
    uint16_t* p = out.mutable_data();
    for (size_t i = 0; i < n; ++i) {
      p[i] = uint16_t(std::lround(65535.0 * clamp01(in[i])));
    }
    return out;
  }
  py::array_t<float> out(shape);
  float* p = out.mutable_data();
  for (size_t i = 0; i < n; ++i) p[i] = clamp01(in[i]);
  return out;
}

void WriteImageFile(
    const std::string& path,
    const py::array_t<float, py::array::c_style | py::array::forcecast>& image,
    const std::string& format_name) {
  const SampleFormat format = ParseFormat(format_name);
  if (image.ndim() != 2 && image.ndim() != 3) {
    throw InputError(path + ": the image is not (height, width[, channels])");
  }
  const int h = int(image.shape(0)), w = int(image.shape(1));
  const int channels = image.ndim() == 3 ? int(image.shape(2)) : 1;
  std::string error;
  bool ok = false;
  {
    py::gil_scoped_release release;
    ok =
        stimuli::WriteImage(path, w, h, channels, image.data(), format, &error);
  }
  if (!ok) throw InputError(error);
}

}  // namespace

void RegisterRender(py::module_& m) {
  py::class_<stimuli::Texture, std::shared_ptr<stimuli::Texture>>(
      m, "Texture",
      "A texture: gray values t in [0, 1] (double precision), its fiducial "
      "and quantiles, cached.")
      .def_property_readonly("name", &stimuli::Texture::name)
      .def_property_readonly("width", &stimuli::Texture::width)
      .def_property_readonly("height", &stimuli::Texture::height)
      .def_property_readonly(
          "format",
          [](const stimuli::Texture& t) { return FormatName(t.format()); })
      .def_property_readonly("is_color", &stimuli::Texture::is_color)
      .def_property_readonly(
          "gray",
          [](const std::shared_ptr<stimuli::Texture>& t) {
            // A read-only view that keeps the texture alive.
            auto* keep = new std::shared_ptr<const stimuli::Texture>(t);
            return ReadOnlyView(t->gray().data(), {t->height(), t->width()},
                                Own(keep), py::dtype("float64"));
          })
      .def("median", &stimuli::Texture::Median,
           py::call_guard<py::gil_scoped_release>())
      .def("mean", &stimuli::Texture::Mean,
           py::call_guard<py::gil_scoped_release>())
      .def("quantile", &stimuli::Texture::Quantile, py::arg("p"),
           py::call_guard<py::gil_scoped_release>());

  // Textures are immutable (TexturePtr is shared_ptr<const Texture>); the
  // binding holds them as non-const, which no binding mutates.
  auto mutable_texture = [](const stimuli::TexturePtr& t) {
    return std::const_pointer_cast<stimuli::Texture>(t);
  };
  m.def(
      "_load_texture",
      [mutable_texture](const std::string& source, bool linear,
                        bool use_cache) {
        return mutable_texture(LoadTextureSource(source, linear, use_cache));
      },
      py::arg("source"), py::arg("linear"), py::arg("use_cache"));
  m.def(
      "_texture_from_array",
      [mutable_texture](const py::array& array, bool linear,
                        const std::string& name) {
        return mutable_texture(TextureFromArray(array, linear, name));
      },
      py::arg("array"), py::arg("linear"), py::arg("name"));
  m.def("_builtin_textures", &stimuli::BuiltinTextureNames);
  m.def(
      "_clear_caches",
      [] {
        ModuleCaches().Clear();
        stimuli::Caches::Default().Clear();
      },
      py::call_guard<py::gil_scoped_release>());
  m.def(
      "_render",
      [](const std::shared_ptr<stimuli::Texture>& texture,
         const py::dict& options) { return Render(texture, options); },
      py::arg("texture"), py::arg("options"));
  m.def("_statistics", &Statistics, py::arg("array"), py::arg("mask"),
        py::arg("black_level"));
  m.def("_read_image", &ReadImageFile, py::arg("path"));
  m.def("_write_image", &WriteImageFile, py::arg("path"), py::arg("image"),
        py::arg("format"));
  m.def("_quantize", &Quantize, py::arg("image"), py::arg("format"));
}

}  // namespace relief::python
