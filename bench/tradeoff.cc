// relief_tradeoff: run time against error (docs/PERFORMANCE.md
// "Run time against error").
//
// For both Gaussian presets, every way of rendering the rough surface at
// theta = 10..80 degrees (phi = 0), timed on one thread in the same run, and
// its error against the brute-force physical reference at the same angle:
//
//   warp, diffuse, blackshot, 2.5d-ab   the CPU renderer's plane contract on
//                                       the preset's 40-degree reference
//                                       image (builtin:gaussian-<preset>),
//                                       as Figure 3 feeds it
//   2.5d-direct                         the paper's equation per pixel in
//                                       double (stimuli::Shade25D)
//   normal-map, normal-map-horizon      the height field's normals,
//                                       Lambertian, without and with
//                                       horizon-mapped shadows
//                                       (relief/stimuli/normal_map.h)
//   reference-fast, reference-brute     the physical reference, accelerated
//                                       and brute-force shadows
//
// Writes DIR/tradeoff.tsv (one row per method and surface), DIR/curves.tsv
// (per angle), DIR/pareto.png and .svg, and DIR/run.txt (machine, load).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>
#include <thread>

#include "bench/tradeoff.h"
#include "relief/base/format.h"
#include "relief/stimuli/normal_map.h"
#include "relief/stimuli/reference.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/shading.h"
#include "relief/stimuli/statistics.h"
#include "relief/stimuli/tables.h"
#include "stimuli/internal/kernels.h"

namespace relief::bench {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// Best of `reps` timings of f, seconds.
template <typename F>
double BestOf(int reps, F&& f) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < reps; ++i) {
    const auto t0 = Clock::now();
    f();
    best = std::min(best, Seconds(t0, Clock::now()));
  }
  return best;
}

std::string Fmt(double v) { return FormatFull(v); }

std::string Fmt(const std::optional<double>& v) {
  return v ? Fmt(*v) : std::string("n/a");
}

std::string ReadFirstLine(const std::string& path, const std::string& key) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (key.empty() || line.rfind(key, 0) == 0) return line;
  }
  return "";
}

std::vector<double> ParseThetas(const std::string& text) {
  std::vector<double> out;
  const size_t c1 = text.find(':');
  if (c1 != std::string::npos) {
    const size_t c2 = text.find(':', c1 + 1);
    if (c2 == std::string::npos) throw CLI::ValidationError("--theta", text);
    const double a = std::stod(text.substr(0, c1));
    const double b = std::stod(text.substr(c1 + 1, c2 - c1 - 1));
    const double step = std::stod(text.substr(c2 + 1));
    if (!(step > 0)) throw CLI::ValidationError("--theta", "step <= 0");
    for (double t = a; t <= b + 1e-9; t += step) out.push_back(t);
  } else {
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) out.push_back(std::stod(item));
  }
  for (double t : out) {
    if (!(t > 0 && t <= 89.5)) {
      throw CLI::ValidationError("--theta", "angles must be in (0, 89.5]");
    }
  }
  if (out.empty()) throw CLI::ValidationError("--theta", "no angles");
  return out;
}

// A way of rendering the surface: one gray image per call, the same pixel
// grid as the reference (the field's size, squared).
struct Method {
  std::string name;
  // Statistics are taken of gain x the image (see Exposure in the doc).
  double gain = 1.0;
  double setup_ms = 0.0;
  std::function<void(double theta_deg, std::vector<float>* out)> render;
};

struct Options {
  std::string out;
  int repetitions = 5;
  int size = 0;  // 0: the presets'
  std::string theta = "10:80:10";
  int horizon_azimuths = 8;
  double horizon_distance = 128;
  double s = 0.09;
  bool replot = false;
};

void Fail(const std::string& what) {
  std::cerr << "relief_tradeoff: " << what << "\n";
  std::exit(1);
}

struct SurfaceRun {
  std::vector<TradeoffRow> rows;
  std::string curves;  // curves.tsv lines
};

// What every method of one surface renders from: the height field and the
// 40-degree reference image the texture methods are fed.
struct Surface {
  std::string name;
  std::shared_ptr<const stimuli::HeightField> field;
  stimuli::TexturePtr texture;
  stimuli::ReferenceOptions ref_options;
  double texture_theta = 0;
};

Surface MakeSurface(const Options& opt, stimuli::SurfacePreset preset) {
  Surface sf;
  sf.name = std::string(stimuli::PresetName(preset));
  std::string error;
  stimuli::SurfaceParams params = stimuli::PresetSurface(preset);
  if (opt.size > 0) params.size = opt.size;
  sf.field = stimuli::HeightField::Generate(params, &error);
  if (!sf.field) Fail(error);
  sf.ref_options = stimuli::BuiltinReferenceOptions();
  sf.ref_options.threads = 1;
  if (opt.size == 0) {
    sf.texture =
        stimuli::LoadTexture("builtin:gaussian-" + sf.name, {}, &error);
  } else {
    stimuli::ReferenceRenderer r(sf.field);
    stimuli::ReferenceResult rr;
    if (!r.Render(sf.ref_options, &rr, &error)) Fail(error);
    sf.texture = stimuli::ReferenceTexture(rr, sf.name + " at 40 deg", &error);
  }
  if (!sf.texture) Fail(error);
  sf.texture_theta = sf.ref_options.theta_deg;
  return sf;
}

// The CPU renderer's plane contract (pixel = texel, theta everywhere).
Method PlaneMethod(const Options& opt, const Surface& sf,
                   const std::string& name, stimuli::Mode mode) {
  auto renderer = std::make_shared<stimuli::Renderer>();
  auto result = std::make_shared<stimuli::RenderResult>();
  stimuli::RenderOptions o;
  o.shading.mode = mode;
  o.shading.s = opt.s;
  o.shading.roughness =
      std::sqrt(2.0) * sf.field->RmsSlopeAlong(sf.ref_options.phi_deg);
  o.threads = 1;
  Method m;
  m.name = name;
  // Texture methods reproduce the texture at its own angle: warp is the
  // texture, the shaded ones are scaled back by 1 / cos(40 deg).
  m.gain = mode == stimuli::Mode::kWarp
               ? 1.0
               : 1.0 / std::cos(sf.texture_theta * M_PI / 180.0);
  m.setup_ms = 1e3 * BestOf(3, [&] {
                 stimuli::BuildShadingTables(*sf.texture, o.shading);
               });
  m.render = [renderer, result, o, texture = sf.texture](
                 double theta, std::vector<float>* out) mutable {
    o.scene.theta_deg = theta;
    std::string err;
    if (!renderer->Render(texture, o, result.get(), &err)) Fail(err);
    out->swap(result->pixels);
  };
  return m;
}

// The paper's equation per pixel, in double: a straightforward loop.
Method DirectMethod(const Options& opt, const Surface& sf) {
  const stimuli::TexturePtr texture = sf.texture;
  Method m;
  m.name = "2.5d-direct";
  m.gain = 1.0 / std::cos(sf.texture_theta * M_PI / 180.0);
  std::string err;
  m.setup_ms = 1e3 * BestOf(3, [&] {
                 // The fiducial, which a fresh texture computes once.
                 auto copy = stimuli::Texture::FromGray(
                     "copy", texture->width(), texture->height(),
                     texture->gray(), texture->format(), &err);
                 volatile double median = copy->Median();
                 (void)median;
               });
  const double m_fid = texture->Median();
  const double s = opt.s;
  m.render = [texture, m_fid, s](double theta, std::vector<float>* out) {
    const std::vector<double>& t = texture->gray();
    out->resize(t.size());
    const double th = theta * M_PI / 180.0;
    for (size_t i = 0; i < t.size(); ++i) {
      (*out)[i] = float(
          stimuli::Shade25D(t[i], th, m_fid, s, stimuli::Profile::kPaper));
    }
  };
  return m;
}

// Normal mapping of the height field, without and with horizon shadows.
Method NormalMethod(const Options& opt, const Surface& sf,
                    const std::string& name, bool horizon) {
  std::shared_ptr<stimuli::NormalMapRenderer> r;
  std::optional<stimuli::HorizonMapOptions> h;
  if (horizon) {
    h = stimuli::HorizonMapOptions{};
    h->azimuths = opt.horizon_azimuths;
    h->max_distance = opt.horizon_distance;
    std::string why;
    if (!h->IsValid(&why)) Fail(why);
  }
  Method m;
  m.name = name;
  m.setup_ms = 1e3 * BestOf(1, [&] {
                 r = std::make_shared<stimuli::NormalMapRenderer>(sf.field, h);
               });
  auto result = std::make_shared<stimuli::NormalMapResult>();
  stimuli::NormalMapOptions o;
  o.albedo = sf.ref_options.albedo;
  o.exposure = sf.ref_options.exposure;
  o.phi_deg = sf.ref_options.phi_deg;
  o.horizon_shadows = horizon;
  o.threads = 1;
  m.render = [r, result, o](double theta, std::vector<float>* out) mutable {
    o.theta_deg = theta;
    std::string err;
    if (!r->Render(o, result.get(), &err)) Fail(err);
    out->swap(result->pixels);
  };
  return m;
}

// The physical reference.
Method ReferenceMethod(const Surface& sf, const std::string& name,
                       stimuli::ShadowMethod shadows) {
  auto r = std::make_shared<stimuli::ReferenceRenderer>(sf.field);
  auto result = std::make_shared<stimuli::ReferenceResult>();
  stimuli::ReferenceOptions o = sf.ref_options;
  o.shadows = shadows;
  Method m;
  m.name = name;
  // Setup: sampling the field at the supersampling (the first render's
  // extra time over a later one at the same angle).
  std::string err;
  const double first = BestOf(1, [&] {
    if (!r->Render(o, result.get(), &err)) Fail(err);
  });
  const double later = BestOf(2, [&] { r->Render(o, result.get(), &err); });
  m.setup_ms = 1e3 * std::max(0.0, first - later);
  m.render = [r, result, o](double theta, std::vector<float>* out) mutable {
    o.theta_deg = theta;
    std::string err;
    if (!r->Render(o, result.get(), &err)) Fail(err);
    out->swap(result->pixels);
  };
  return m;
}

// Statistics of every method at every angle (from the first round), and the
// best time of each (method, angle) over the rounds.
struct Timings {
  std::vector<std::vector<stimuli::ImageStatistics>> stats;
  std::vector<std::vector<double>> best;
};

// Rounds visit the methods in turn so that a change of load hits them all
// alike.
Timings TimeMethods(const Options& opt, const std::vector<Method>& methods,
                    const std::vector<double>& thetas, size_t pixels) {
  const size_t nm = methods.size(), nt = thetas.size();
  Timings tm;
  tm.stats.assign(nm, std::vector<stimuli::ImageStatistics>(nt));
  tm.best.assign(
      nm, std::vector<double>(nt, std::numeric_limits<double>::infinity()));
  std::vector<float> image;
  for (int rep = 0; rep < opt.repetitions; ++rep) {
    for (size_t m = 0; m < nm; ++m) {
      for (size_t t = 0; t < nt; ++t) {
        const auto t0 = Clock::now();
        methods[m].render(thetas[t], &image);
        tm.best[m][t] = std::min(tm.best[m][t], Seconds(t0, Clock::now()));
        if (rep > 0) continue;
        if (image.size() != pixels) Fail(methods[m].name + ": wrong size");
        std::vector<double> v(image.begin(), image.end());
        for (double& x : v) x *= methods[m].gain;
        tm.stats[m][t] = stimuli::ComputeStatistics(v, {}, {});
      }
    }
  }
  return tm;
}

// One row per method and its curves.tsv lines, each error against the
// method at `brute`.
SurfaceRun Summarize(const std::string& surface,
                     const std::vector<Method>& methods, size_t brute,
                     const Timings& tm, const std::vector<double>& thetas,
                     size_t pixels) {
  const size_t nt = thetas.size();
  SurfaceRun run;
  for (size_t m = 0; m < methods.size(); ++m) {
    TradeoffRow row;
    row.method = methods[m].name;
    row.surface = surface;
    double total = 0;
    for (size_t t = 0; t < nt; ++t) total += tm.best[m][t];
    row.ns_per_pixel = 1e9 * total / double(nt * pixels);
    row.contrast_error = ContrastError(tm.stats[m], tm.stats[brute]);
    row.percentile_error = PercentileError(tm.stats[m], tm.stats[brute]);
    double hd = 0;
    for (size_t t = 0; t < nt; ++t) {
      const double d = HistogramDistance(tm.stats[m][t].histogram,
                                         tm.stats[brute][t].histogram);
      hd += d;
      const stimuli::ImageStatistics& st = tm.stats[m][t];
      run.curves += row.method + "\t" + surface + "\t" + Fmt(thetas[t]) + "\t" +
                    Fmt(1e9 * tm.best[m][t] / double(pixels)) + "\t" +
                    Fmt(st.p5) + "\t" + Fmt(st.p50) + "\t" + Fmt(st.p95) +
                    "\t" + Fmt(st.contrast) + "\t" + Fmt(d) + "\n";
    }
    row.histogram_distance = hd / double(nt);
    row.setup_ms = methods[m].setup_ms;
    run.rows.push_back(row);
  }
  return run;
}

SurfaceRun RunSurface(const Options& opt, stimuli::SurfacePreset preset,
                      const std::vector<double>& thetas) {
  const Surface sf = MakeSurface(opt, preset);
  const size_t pixels = size_t(sf.field->size()) * sf.field->size();
  std::vector<Method> methods;
  methods.push_back(PlaneMethod(opt, sf, "warp", stimuli::Mode::kWarp));
  methods.push_back(PlaneMethod(opt, sf, "diffuse", stimuli::Mode::kDiffuse));
  methods.push_back(
      PlaneMethod(opt, sf, "blackshot", stimuli::Mode::kBlackshot));
  methods.push_back(DirectMethod(opt, sf));
  methods.push_back(PlaneMethod(opt, sf, "2.5d-ab", stimuli::Mode::k25D));
  methods.push_back(NormalMethod(opt, sf, "normal-map", false));
  methods.push_back(NormalMethod(opt, sf, "normal-map-horizon", true));
  methods.push_back(
      ReferenceMethod(sf, "reference-fast", stimuli::ShadowMethod::kFast));
  methods.push_back(
      ReferenceMethod(sf, "reference-brute", stimuli::ShadowMethod::kBrute));
  const size_t brute = methods.size() - 1;
  const Timings tm = TimeMethods(opt, methods, thetas, pixels);
  return Summarize(sf.name, methods, brute, tm, thetas, pixels);
}

std::vector<std::string> MethodOrder(const std::vector<TradeoffRow>& rows) {
  std::vector<std::string> names;
  for (const TradeoffRow& r : rows) {
    if (std::find(names.begin(), names.end(), r.method) == names.end()) {
      names.push_back(r.method);
    }
  }
  return names;
}

std::string PlotTitle(const std::string& thetas) {
  return "Run time against error: both Gaussian presets, theta " + thetas +
         " deg, errors against the brute-force reference";
}

// Reads tradeoff.tsv back (the columns this program writes).
int Replot(const Options& opt) {
  const fs::path dir(opt.out);
  std::ifstream in(dir / "tradeoff.tsv");
  std::string line;
  std::vector<TradeoffRow> rows;
  if (!std::getline(in, line)) {
    std::cerr << "relief_tradeoff: " << (dir / "tradeoff.tsv").string()
              << ": cannot read\n";
    return 2;
  }
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string item;
    while (std::getline(ss, item, '\t')) f.push_back(item);
    if (f.size() < 6) continue;
    TradeoffRow r;
    r.method = f[0];
    r.surface = f[1];
    r.ns_per_pixel = std::stod(f[2]);
    if (f[3] != "n/a") r.contrast_error = std::stod(f[3]);
    r.percentile_error = std::stod(f[4]);
    r.histogram_distance = std::stod(f[5]);
    rows.push_back(r);
  }
  std::string error;
  if (!WriteParetoPlot(rows, MethodOrder(rows), PlotTitle(opt.theta),
                       (dir / "pareto").string(), &error)) {
    std::cerr << "relief_tradeoff: " << error << "\n";
    return 1;
  }
  return 0;
}

int Main(int argc, char** argv) {
  Options opt;
  CLI::App app{
      "Run time against error: every way of rendering the Gaussian "
      "presets over theta, timed on one thread, with its error against the "
      "brute-force physical reference (docs/PERFORMANCE.md)."};
  app.add_option("--out", opt.out, "output folder")->required();
  app.add_option("--repetitions", opt.repetitions,
                 "timing rounds; the best of each is kept")
      ->check(CLI::Range(1, 100));
  app.add_option("--size", opt.size,
                 "field size in texels (0: the presets' 512; others render "
                 "the 40-degree texture on the spot)")
      ->check(CLI::Range(0, 2048));
  app.add_option("--theta", opt.theta, "angles: A:B:STEP or a comma list");
  app.add_option("--s", opt.s, "2.5D magnitude s")->check(CLI::Range(0.0, 1.0));
  app.add_option("--horizon-azimuths", opt.horizon_azimuths,
                 "azimuths of the horizon map");
  app.add_option("--horizon-distance", opt.horizon_distance,
                 "horizon search distance, texels");
  app.add_flag("--replot", opt.replot,
               "only redraw DIR/pareto.png and .svg from DIR/tradeoff.tsv");
  CLI11_PARSE(app, argc, argv);
  if (opt.replot) return Replot(opt);
  std::vector<double> thetas;
  try {
    thetas = ParseThetas(opt.theta);
  } catch (const std::exception& e) {
    std::cerr << "relief_tradeoff: --theta '" << opt.theta << "': " << e.what()
              << "\n";
    return 2;
  }
  std::error_code ec;
  fs::create_directories(opt.out, ec);
  if (ec) {
    std::cerr << "relief_tradeoff: " << opt.out << ": " << ec.message() << "\n";
    return 2;
  }
  const fs::path dir(opt.out);

  const std::string load_before = ReadFirstLine("/proc/loadavg", "");
  const auto start = Clock::now();
  std::vector<TradeoffRow> rows;
  std::string curves =
      "method\tsurface\ttheta_deg\tns_per_pixel\tp5\tp50\tp95\tcontrast\t"
      "histogram_distance\n";
  for (stimuli::SurfacePreset p :
       {stimuli::SurfacePreset::kLow, stimuli::SurfacePreset::kHigh}) {
    SurfaceRun run = RunSurface(opt, p, thetas);
    rows.insert(rows.end(), run.rows.begin(), run.rows.end());
    curves += run.curves;
  }
  const double wall = Seconds(start, Clock::now());
  const std::string load_after = ReadFirstLine("/proc/loadavg", "");

  std::string tsv =
      "method\tsurface\tns_per_pixel\tcontrast_error\tpercentile_error\t"
      "histogram_distance\tsetup_ms\n";
  for (const TradeoffRow& r : rows) {
    tsv += r.method + "\t" + r.surface + "\t" + Fmt(r.ns_per_pixel) + "\t" +
           Fmt(r.contrast_error) + "\t" + Fmt(r.percentile_error) + "\t" +
           Fmt(r.histogram_distance) + "\t" + Fmt(r.setup_ms) + "\n";
  }
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream f(dir / name);
    f << text;
    if (!f) Fail((dir / name).string() + ": cannot write");
  };
  write("tradeoff.tsv", tsv);
  write("curves.tsv", curves);
  std::string machine = ReadFirstLine("/proc/cpuinfo", "model name");
  write("run.txt",
        "cpu: " + machine + "\nhardware threads: " +
            std::to_string(std::thread::hardware_concurrency()) +
            "\nshading isa: " +
            stimuli::internal::IsaName(stimuli::internal::ActiveIsa()) +
            "\nrepetitions: " + std::to_string(opt.repetitions) +
            "\nangles: " + opt.theta + "\nwall seconds: " + Fmt(wall) +
            "\nloadavg before: " + load_before +
            "\nloadavg after: " + load_after + "\n");

  std::string error;
  if (!WriteParetoPlot(rows, MethodOrder(rows), PlotTitle(opt.theta),
                       (dir / "pareto").string(), &error)) {
    std::cerr << "relief_tradeoff: no plot: " << error << "\n";
  }
  std::cout << tsv;
  return 0;
}

}  // namespace
}  // namespace relief::bench

int main(int argc, char** argv) { return relief::bench::Main(argc, argv); }
