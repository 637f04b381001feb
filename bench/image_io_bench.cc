// PNG writing and reading, Relief's own codec against OpenImageIO's (through
// the image module, as every image was written before): time per image and
// file size at each --png-level, on 1024x1024 renders, in one run
// (docs/PERFORMANCE.md "Image files").
//
//   build/release/bench/relief_image_io_bench [--repeat N] [--size N]
//
// Times are the fastest of N repeats (CPU time of this thread), each
// writing the whole file to the temporary folder without fsync. The
// decoded pixels of every file are checked equal to the rounded render.
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "relief/stimuli/image_io.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/statistics.h"
#include "relief/stimuli/texture.h"
#include "stimuli/internal/image_module.h"
#include "stimuli/internal/png_codec.h"

namespace {

using namespace relief;

double ThreadSeconds() {
  timespec t{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double Fastest(int repeat, const std::function<void()>& f) {
  double best = 1e30;
  for (int i = 0; i < repeat; ++i) {
    const double t0 = ThreadSeconds();
    f();
    best = std::min(best, ThreadSeconds() - t0);
  }
  return best;
}

int64_t FileSize(const std::string& path) {
  std::error_code ec;
  return static_cast<int64_t>(std::filesystem::file_size(path, ec));
}

void Fail(const std::string& what) {
  std::fprintf(stderr, "relief_image_io_bench: %s\n", what.c_str());
  std::exit(1);
}

// Decodes `path` and checks it against round(scale * clamp(pixels)).
void Check(const std::string& path, const stimuli::RenderResult& r,
           stimuli::SampleFormat stored) {
  stimuli::Image back;
  const Status s = stimuli::ReadImageFile(path, {}, &back);
  if (!s.ok()) Fail(s.message());
  const double scale = stored == stimuli::SampleFormat::kUInt8 ? 255 : 65535;
  for (size_t i = 0; i < r.pixels.size(); ++i) {
    const float p = std::clamp(r.pixels[i], 0.0f, 1.0f);
    if (back.Value(i) != std::lround(scale * p) / scale) {
      Fail(path + ": sample " + std::to_string(i) + " differs");
    }
  }
}

using Module = stimuli::internal::ImageModule;

struct Case {
  std::string name, texture;
  stimuli::SampleFormat format;
};

// Rounds as before (std::lround) into `bytes` (8-bit) or `words`.
void RoundAsBefore(const stimuli::RenderResult& r, bool eight,
                   std::vector<uint8_t>* bytes, std::vector<uint16_t>* words) {
  const size_t n = r.pixels.size();
  if (eight) {
    for (size_t i = 0; i < n; ++i) {
      (*bytes)[i] =
          uint8_t(std::lround(255.0 * std::clamp(r.pixels[i], 0.0f, 1.0f)));
    }
  } else {
    for (size_t i = 0; i < n; ++i) {
      (*words)[i] =
          uint16_t(std::lround(65535.0 * std::clamp(r.pixels[i], 0.0f, 1.0f)));
    }
  }
}

// Before: OpenImageIO's PNG writer (libpng, zlib at its default level), from
// samples rounded with std::lround as before. Its best time, in seconds.
double WriteWithOpenImageIo(const Module* module,
                            const stimuli::RenderResult& r, bool eight,
                            const std::string& path, int repeat) {
  const size_t n = r.pixels.size();
  std::vector<uint8_t> bytes(n);
  std::vector<uint16_t> words(n);
  char why[512] = "";
  const double t = Fastest(repeat, [&] {
    RoundAsBefore(r, eight, &bytes, &words);
    const int sample = eight ? RELIEF_IMAGE_SAMPLE_U8 : RELIEF_IMAGE_SAMPLE_U16;
    if (!module->write(path.c_str(), "png", r.width, r.height, 1, sample,
                       sample,
                       eight ? static_cast<const void*>(bytes.data())
                             : static_cast<const void*>(words.data()),
                       why, sizeof(why))) {
      Fail(why);
    }
  });
  Check(path, r,
        eight ? stimuli::SampleFormat::kUInt8 : stimuli::SampleFormat::kUInt16);
  return t;
}

// Relief's writer at a choice of levels, against OpenImageIO's time and size.
void WriteLevels(const Case& c, const stimuli::RenderResult& r,
                 const std::string& path, int repeat, double oiio,
                 int64_t oiio_bytes) {
  for (int level = stimuli::kMinPngLevel; level <= stimuli::kMaxPngLevel;
       ++level) {
    if (level > 4 && level != 6 && level != 9 && level != 12) continue;
    stimuli::ImageWriteOptions write;
    write.png_level = level;
    write.durability = Durability::kNoSync;
    const double t = Fastest(repeat, [&] {
      const Status s = stimuli::WriteImageFile(
          path, r.width, r.height, 1, r.pixels.data(), c.format, write);
      if (!s.ok()) Fail(s.message());
    });
    Check(path, r, c.format);
    const int64_t b = FileSize(path);
    std::printf(
        "| %s | Relief | %d%s | %.1f | %lld | %.2fx time, %.3fx size |\n",
        c.name.c_str(), level,
        level == stimuli::kDefaultPngLevel ? " (default)" : "", 1e3 * t,
        static_cast<long long>(b), t / oiio, double(b) / oiio_bytes);
  }
}

// Reading the last file written back, by Relief and by OpenImageIO.
void ReadBack(const Module* module, const Case& c, const std::string& path,
              size_t n, bool eight, int repeat) {
  char why[512] = "";
  stimuli::Image back;
  const double ours = Fastest(repeat, [&] {
    if (!stimuli::ReadImageFile(path, {}, &back).ok()) Fail("read");
  });
  const double theirs = Fastest(repeat, [&] {
    relief_image_header h{};
    void* reader = module->open(path.c_str(), "", &h, why, sizeof(why));
    if (!reader) Fail(why);
    std::vector<uint8_t> buf(n * (eight ? 1 : 2));
    if (!module->read(reader,
                      eight ? RELIEF_IMAGE_SAMPLE_U8 : RELIEF_IMAGE_SAMPLE_U16,
                      buf.data(), buf.size(), why, sizeof(why))) {
      Fail(why);
    }
    module->close(reader);
  });
  std::printf("| %s | read: Relief %.1f ms, OpenImageIO %.1f ms | | | | |\n",
              c.name.c_str(), 1e3 * ours, 1e3 * theirs);
}

// Rounding alone, the loop of every write.
void Rounding(const Case& c, const stimuli::RenderResult& r, int repeat) {
  const size_t n = r.pixels.size();
  std::vector<uint8_t> bytes(n);
  std::vector<uint16_t> words;
  const double q = Fastest(repeat, [&] {
    stimuli::internal::QuantizeTo8(r.pixels.data(), n, bytes.data());
  });
  const double l =
      Fastest(repeat, [&] { RoundAsBefore(r, true, &bytes, &words); });
  std::printf(
      "| %s | rounding to 8 bits: %.2f ms (std::lround loop %.2f ms) | | | | "
      "|\n",
      c.name.c_str(), 1e3 * q, 1e3 * l);
}

void RunCase(const Module* module, const Case& c, int size, int repeat,
             const std::string& dir) {
  std::string error;
  const stimuli::TexturePtr texture =
      stimuli::LoadTexture(c.texture, {}, &error);
  if (!texture) Fail(error);
  stimuli::RenderOptions options;
  options.scene.width = options.scene.height = size;
  stimuli::Renderer renderer;
  stimuli::RenderResult r;
  if (!renderer.Render(texture, options, &r, &error)) Fail(error);
  r.format = c.format;
  const bool eight = c.format == stimuli::SampleFormat::kUInt8;
  const std::string oiio_path = dir + "/oiio.png";
  const double oiio = WriteWithOpenImageIo(module, r, eight, oiio_path, repeat);
  const int64_t oiio_bytes = FileSize(oiio_path);
  std::printf(
      "| %s | OpenImageIO (before) | zlib default | %.1f | %lld | 1.00x "
      "time, 1.000x size |\n",
      c.name.c_str(), 1e3 * oiio, static_cast<long long>(oiio_bytes));
  const std::string path = dir + "/relief.png";
  WriteLevels(c, r, path, repeat, oiio, oiio_bytes);
  // The file read back is the last one written (the highest level).
  ReadBack(module, c, path, r.pixels.size(), eight, repeat);
  Rounding(c, r, repeat);
}

// One stimulus of `relief stimuli` at this size, stage by stage on one
// thread: the render of a cached scene (what the ratio is taken against),
// the statistics, and writing the PNG at the default level.
void Stages(int size, int repeat, const std::string& dir) {
  std::string error;
  const stimuli::TexturePtr texture =
      stimuli::LoadTexture("builtin:plaster", {}, &error);
  stimuli::RenderOptions options;
  options.scene.width = options.scene.height = size;
  options.threads = 1;
  stimuli::Renderer renderer;
  stimuli::RenderResult r;
  if (!renderer.Render(texture, options, &r, &error)) Fail(error);
  const double render = Fastest(repeat, [&] {
    if (!renderer.Render(texture, options, &r, &error)) Fail(error);
  });
  const double stats = Fastest(repeat, [&] {
    (void)stimuli::ComputeStatistics(r.Gray(), r.mask(),
                                     stimuli::StatisticsOptions{});
  });
  stimuli::ImageWriteOptions write;
  write.durability = Durability::kNoSync;
  const std::string path = dir + "/stage.png";
  const double encode = Fastest(repeat, [&] {
    if (!stimuli::WriteImageFile(path, r.width, r.height, 1, r.pixels.data(),
                                 stimuli::SampleFormat::kUInt8, write)
             .ok()) {
      Fail("write");
    }
  });
  std::printf(
      "\n| stage (plaster 2.5d, %dx%d, one thread) | ms | x render |\n"
      "|---|---|---|\n| render (cached scene) | %.2f | 1.00 |\n"
      "| statistics | %.2f | %.2f |\n"
      "| PNG write, level %d | %.2f | %.2f |\n",
      size, size, 1e3 * render, 1e3 * stats, stats / render,
      stimuli::kDefaultPngLevel, 1e3 * encode, encode / render);
}

}  // namespace

int main(int argc, char** argv) {
  int repeat = 5, size = 1024;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--repeat") == 0) repeat = std::atoi(argv[i + 1]);
    if (std::strcmp(argv[i], "--size") == 0) size = std::atoi(argv[i + 1]);
  }
  std::string error;
  const Module* module = stimuli::internal::LoadImageModule(&error);
  if (module == nullptr) Fail(error);
  const std::string dir = std::filesystem::temp_directory_path() /
                          ("relief-image-bench-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::vector<Case> cases = {
      {"plaster 2.5d, 8-bit", "builtin:plaster", stimuli::SampleFormat::kUInt8},
      {"gaussian-high 2.5d, 8-bit", "builtin:gaussian-high",
       stimuli::SampleFormat::kUInt8},
      {"plaster 2.5d, 16-bit", "builtin:plaster",
       stimuli::SampleFormat::kUInt16}};
  std::printf(
      "| image (%dx%d) | writer | level | ms | bytes | vs OpenImageIO |\n",
      size, size);
  std::printf("|---|---|---|---|---|---|\n");
  for (const Case& c : cases) RunCase(module, c, size, repeat, dir);
  Stages(size, repeat, dir);
  std::filesystem::remove_all(dir);
  return 0;
}
