// The C++ side of bench/python_render_bench.py: the calls relief.render
// makes, timed in C++ on the same texture (docs/PERFORMANCE.md "Python").
//
//   python_render_harness TEXTURE.f64 WIDTH HEIGHT REPS MODE THREADS
//
// TEXTURE.f64 holds WIDTH x HEIGHT gray values as raw float64 (row 0
// first). Two timings, each the median over REPS calls after one warm-up,
// printed as "array SECONDS" and "texture SECONDS":
//   array    a texture built from the values (Texture::FromGray), then
//            rendered: what relief.render(array) does
//   texture  a render of a texture built once: relief.render(texture)
// Each render gets a fresh RenderResult, as each relief.render call returns
// a new image.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "relief/stimuli/renderer.h"
#include "relief/stimuli/texture.h"

namespace {

namespace st = relief::stimuli;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 7) {
    std::fprintf(stderr,
                 "usage: %s TEXTURE.f64 WIDTH HEIGHT REPS MODE THREADS\n",
                 argv[0]);
    return 2;
  }
  const int width = std::atoi(argv[2]), height = std::atoi(argv[3]);
  const int reps = std::atoi(argv[4]);
  const std::string mode_name = argv[5];
  std::vector<double> values(size_t(width) * height);
  std::ifstream in(argv[1], std::ios::binary);
  in.read(reinterpret_cast<char*>(values.data()),
          std::streamsize(values.size() * sizeof(double)));
  if (!in || reps < 1) {
    std::fprintf(stderr, "%s: cannot read %zu values\n", argv[1],
                 values.size());
    return 2;
  }
  const auto mode = st::ParseMode(mode_name);
  if (!mode || !st::IsShadingModel(*mode)) return 2;
  st::RenderOptions options;
  options.shading.mode = *mode;
  options.threads = std::atoi(argv[6]);
  std::string error;
  st::Renderer renderer;
  using Clock = std::chrono::steady_clock;
  auto seconds = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  };

  std::vector<double> array_times, texture_times;
  for (int i = 0; i <= reps; ++i) {  // the first of each is a warm-up
    const auto t0 = Clock::now();
    const st::TexturePtr texture = st::Texture::FromGray(
        "array", width, height, values, st::SampleFormat::kFloat, &error);
    st::RenderResult result;
    if (!texture || !renderer.Render(texture, options, &result, &error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return 1;
    }
    if (i > 0) array_times.push_back(seconds(t0, Clock::now()));
  }
  const st::TexturePtr texture = st::Texture::FromGray(
      "array", width, height, values, st::SampleFormat::kFloat, &error);
  for (int i = 0; i <= reps; ++i) {
    const auto t0 = Clock::now();
    st::RenderResult result;
    if (!renderer.Render(texture, options, &result, &error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return 1;
    }
    if (i > 0) texture_times.push_back(seconds(t0, Clock::now()));
  }
  std::printf("array %.9f\ntexture %.9f\n", Median(array_times),
              Median(texture_times));
  return 0;
}
