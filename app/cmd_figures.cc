// relief figures: the paper's Figure 1 and Figure 3 regenerated from the
// project's own renders, with the numbers behind them, the Smith
// comparison and the calibration of s.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "calibration_fit.h"
#include "command.h"
#include "figure_plots.h"
#include "reference_flags.h"
#include "relief/base/format.h"
#include "relief/stimuli/calibration.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/shading.h"
#include "relief/stimuli/statistics.h"
#include "util.h"

namespace relief::app {

namespace {

struct FiguresFlags {
  std::string out;
  ReferenceFlags reference;
  std::string theta = "10:80:10";
  double s = 0.09;
  std::string profile = "paper";
  std::string fiducial = "median";
  std::string vector = "pdf";
  double figure1_theta = 60.0;
  double figure1_phi = 150.0;
  int figure1_size = 400;
  double figure1_tilt = 0.0;
};

using stimuli::FormatStatistic;

// Six significant digits (printf's %g), for titles.
std::string Num(double v) { return FormatSignificant(v, 6); }

// One method's images and statistics over theta.
struct MethodSet {
  std::string method;  // reference, 2d, 2.5d
  std::string title;   // for the figure
  std::vector<std::vector<float>> thumbs;
  int thumb_size = 0;
  std::vector<stimuli::ImageStatistics> stats;
};

struct SurfaceSet {
  std::string surface;  // low, high
  std::string source;   // the 40-degree texture's name
  stimuli::TexturePtr texture;
  MethodSet methods[3];
  std::vector<double> shadowed;  // of the reference, per theta
};

std::vector<float> Thumb(const std::vector<float>& pixels, int size,
                         int* thumb_size) {
  const int factor = std::max(1, size / 256);
  *thumb_size = size / factor;
  return factor == 1 ? pixels : Downsample(pixels, size, size, factor);
}

SurfaceSet MakeSurfaceSet(const FiguresFlags& f, const std::string& preset,
                          const std::vector<double>& thetas,
                          const stimuli::ShadingParams& shading) {
  SurfaceSet set;
  set.surface = preset;
  ReferenceSetup setup = MakeReferenceSetup(f.reference, preset);
  set.texture = FortyDegreeTexture(setup, &set.source);
  const stimuli::TexturePtr& texture = set.texture;
  set.methods[0].method = "reference";
  set.methods[0].title = "reference";
  set.methods[1].method = "2d";
  set.methods[1].title = "2D (diffuse)";
  set.methods[2].method = "2.5d";
  set.methods[2].title = "2\u00bdD, s = " + Num(shading.s);
  stimuli::Renderer renderer;
  for (double theta : thetas) {
    const stimuli::ReferenceResult r = RenderReference(setup, theta);
    set.methods[0].thumbs.push_back(
        Thumb(r.pixels, r.width, &set.methods[0].thumb_size));
    set.methods[0].stats.push_back(
        stimuli::ComputeStatistics(r.pixels, {}, {}));
    set.shadowed.push_back(r.ShadowedFraction());
    for (int k = 1; k <= 2; ++k) {
      stimuli::RenderOptions o;  // the plane contract
      o.scene.theta_deg = theta;
      o.shading = shading;
      o.shading.mode = k == 1 ? stimuli::Mode::kDiffuse : stimuli::Mode::k25D;
      stimuli::RenderResult rr;
      std::string error;
      if (!renderer.Render(texture, o, &rr, &error)) throw UsageError(error);
      for (const std::string& w : rr.warnings) WarnOnce(w);
      const std::vector<float> gray = rr.Gray();
      set.methods[k].thumbs.push_back(
          Thumb(gray, rr.width, &set.methods[k].thumb_size));
      set.methods[k].stats.push_back(
          stimuli::ComputeStatistics(gray, rr.mask(), {}));
    }
  }
  return set;
}

std::vector<double> Values(const std::vector<stimuli::ImageStatistics>& st,
                           std::optional<double> stimuli::ImageStatistics::*m,
                           const std::vector<double>& thetas,
                           std::vector<double>* x) {
  std::vector<double> y;
  x->clear();
  for (size_t i = 0; i < st.size(); ++i) {
    if ((st[i].*m).has_value()) {
      x->push_back(thetas[i]);
      y.push_back(*(st[i].*m));
    }
  }
  return y;
}

// Where DrawFigure3 puts things, in pixels.
struct Figure3Layout {
  explicit Figure3Layout(int angles) : plot_x(left + angles * col + 70) {}
  double left = 190, thumb = 150, col = 160, hist_h = 58;
  double top = 96, row_h = 252;
  double plot_x, plot_w = 300, plot_gap = 90;
};

// The two plots of a row of figure 3 at height `y`: the percentiles of
// method `m` against the angle (gray values up to `gmax`), and its contrast
// with the reference's (`ref`) for comparison (`show_ref`).
void DrawFigure3Plots(FigureCanvas& c, const Figure3Layout& l,
                      const MethodSet& m, const MethodSet& ref, bool show_ref,
                      const std::vector<double>& thetas, double gmax,
                      double y) {
  // Percentiles.
  std::vector<double> x5, x50, x95;
  const auto p5 = Values(m.stats, &stimuli::ImageStatistics::p5, thetas, &x5);
  const auto p50 =
      Values(m.stats, &stimuli::ImageStatistics::p50, thetas, &x50);
  const auto p95 =
      Values(m.stats, &stimuli::ImageStatistics::p95, thetas, &x95);
  PlotAxes pa;
  pa.xmin = 0, pa.xmax = 90, pa.ymin = 0, pa.ymax = gmax;
  pa.xtick = 20, pa.ytick = gmax > 0.6 ? 0.2 : 0.1;
  pa.xlabel = "\u03b8 (deg)";
  pa.ylabel = "gray value";
  pa.legend = 3;
  pa.text_scale = 0.85;
  c.LinePlot(l.plot_x, y + 4, l.plot_w, 170, pa,
             {{x50, p50, kBlack, 1, 2.0, 17, "p50 (median)"},
              {x5, p5, kGray, 1, 1.5, -1, "p5, p95"},
              {x95, p95, kGray, 1, 1.5, -1, ""}});
  // Contrast, with the reference's for comparison.
  std::vector<double> xc, xr;
  const auto con =
      Values(m.stats, &stimuli::ImageStatistics::contrast, thetas, &xc);
  const auto rcon =
      Values(ref.stats, &stimuli::ImageStatistics::contrast, thetas, &xr);
  double cmax = 0;
  for (double v : con) cmax = std::max(cmax, v);
  for (double v : rcon) cmax = std::max(cmax, v);
  PlotAxes ca;
  ca.xmin = 0, ca.xmax = 90, ca.ymin = 0, ca.ymax = 1.1 * cmax;
  ca.xtick = 20;
  ca.xlabel = "\u03b8 (deg)";
  ca.ylabel = "contrast (p95\u2212p5)/(2 p50)";
  ca.legend = 1;
  ca.text_scale = 0.85;
  std::vector<PlotSeries> series;
  if (show_ref) {
    series.push_back({xr, rcon, kBlue, 2, 1.5, -1, "reference"});
  }
  series.push_back({xc, con, kBlack, 1, 2.0, 17, m.title});
  c.LinePlot(l.plot_x + l.plot_w + l.plot_gap, y + 4, l.plot_w, 170, ca,
             series);
}

// A row of figure 3 at height `y`: method `k` (0: the reference) of `set`,
// its title, a thumbnail and histogram per angle, and its plots.
void DrawFigure3Row(FigureCanvas& c, const Figure3Layout& l,
                    const SurfaceSet& set, int k,
                    const std::vector<double>& thetas, double gmax, double y) {
  const MethodSet& m = set.methods[k];
  c.Text(16, y + 62, m.title, 19, 0, true);
  c.Text(16, y + 88, set.surface + " relief", 17);
  if (k > 0) {
    c.Text(16, y + 112, "input: the " + set.surface + " 40\u00b0", 14);
    c.Text(16, y + 130, "reference image", 14);
  }
  for (size_t i = 0; i < thetas.size(); ++i) {
    const double x = l.left + double(i) * l.col;
    c.GrayImage(x, y, l.thumb, l.thumb, m.thumbs[i], m.thumb_size,
                m.thumb_size);
    c.Histogram(x, y + l.thumb + 6, l.thumb, l.hist_h, m.stats[i].histogram,
                true, 0.8);
  }
  DrawFigure3Plots(c, l, m, set.methods[0], k > 0, thetas, gmax, y);
}

void DrawFigure3(FigureCanvas& c, const std::vector<SurfaceSet>& sets,
                 const std::vector<double>& thetas, double s) {
  const int n = int(thetas.size());
  const Figure3Layout l(n);
  c.Text(24, 36,
         "Figure 3, regenerated: Gaussian random surfaces lit from 10\u00b0 "
         "to 80\u00b0 \u2014 physical reference, 2D and 2\u00bdD texture "
         "mapping (both fed with the 40\u00b0 reference image)",
         22, 0, true);
  for (int i = 0; i < n; ++i) {
    c.Text(l.left + i * l.col + l.thumb / 2, l.top - 14,
           "\u03b8 = " + Num(thetas[i]) + "\u00b0", 17, 0.5, true);
  }
  c.Text(l.plot_x + l.plot_w / 2, l.top - 14, "median, p5, p95 against \u03b8",
         17, 0.5, true);
  c.Text(l.plot_x + l.plot_w + l.plot_gap + l.plot_w / 2, l.top - 14,
         "contrast against \u03b8", 17, 0.5, true);
  // Common y ranges: gray values for all, contrast per surface.
  double gmax = 0;
  for (const SurfaceSet& set : sets) {
    for (const MethodSet& m : set.methods) {
      for (const auto& st : m.stats) gmax = std::max(gmax, st.p95.value_or(0));
    }
  }
  gmax = std::ceil(gmax * 10 + 0.5) / 10;
  int row = 0;
  for (int k = 0; k < 3; ++k) {
    for (const SurfaceSet& set : sets) {
      DrawFigure3Row(c, l, set, k, thetas, gmax, l.top + row * l.row_h);
      ++row;
    }
  }
  const double cy = l.top + 6 * l.row_h + 14;
  c.Text(24, cy,
         "Images: the physical reference of each surface (docs/REFERENCE.md: "
         "alpha 0.15 and 0.40, l = 12 texels, albedo 0.8, fixed exposure) at "
         "each angle; 2D = t cos \u03b8 and 2\u00bdD = t cos(\u03b8 \u2212 "
         "\u0394(t)), s = " +
             Num(s) +
             ", both from the 40\u00b0 reference image through the CPU "
             "renderer's plane contract.",
         14);
  c.Text(24, cy + 20,
         "Histograms: gray value 0\u20131 in 64 bins of 4 levels, each scaled "
         "to its largest bin above the first; a taller first bar (shadow) is "
         "clipped and its "
         "share printed in orange. Contrast = (p95 \u2212 p5) / (2 p50); the "
         "blue dashed line repeats the reference's. Numbers: figure3.tsv.",
         14);
}

void DrawSmith(FigureCanvas& c, const std::vector<std::string>& names,
               const std::vector<std::vector<double>>& theta,
               const std::vector<std::vector<double>>& measured,
               const std::vector<std::vector<double>>& attached,
               const std::vector<std::vector<double>>& smith,
               const std::vector<std::vector<double>>& smith_attached,
               const std::vector<double>& alphas) {
  c.Text(24, 34,
         "Shadowed fraction of the reference surfaces against Smith's "
         "prediction",
         20, 0, true);
  for (size_t k = 0; k < names.size(); ++k) {
    PlotAxes a;
    a.xmin = 0, a.xmax = 90, a.ymin = 0, a.ymax = 1;
    a.xtick = 10, a.ytick = 0.2;
    a.xlabel = "\u03b8 (deg)";
    a.ylabel = "fraction of the surface in shadow";
    a.title = names[k] + " relief, \u03b1 = " + FormatFixed(alphas[k], 4) +
              " along the light";
    a.legend = 1;
    a.text_scale = 1.6;
    c.LinePlot(90 + k * 560, 90, 440, 380, a,
               {{theta[k], measured[k], kBlack, 1, 2.0, 17,
                 "measured: attached or cast"},
                {theta[k], smith[k], kBlue, 2, 2.0, -1, "Smith f(\u03b8)"},
                {theta[k], attached[k], kGray, 1, 1.5, 4,
                 "measured: attached (n\u00b7l \u2264 0)"},
                {theta[k], smith_attached[k], kOrange, 3, 1.5, -1,
                 "Smith: erfc(a)/2"}});
  }
}

void DrawCalibration(FigureCanvas& c, const std::vector<std::string>& names,
                     const std::vector<double>& thetas,
                     const std::vector<std::vector<double>>& ref,
                     const std::vector<std::vector<double>>& paper,
                     const std::vector<std::vector<double>>& fitted,
                     const std::vector<CalibrationResult>& fits) {
  c.Text(24, 34,
         "Calibration of s: 2\u00bdD contrast from the 40\u00b0 image against "
         "the reference's",
         20, 0, true);
  for (size_t k = 0; k < names.size(); ++k) {
    double cmax = 0;
    for (const auto* v : {&ref[k], &paper[k], &fitted[k]}) {
      for (double x : *v) cmax = std::max(cmax, x);
    }
    PlotAxes a;
    a.xmin = 0, a.xmax = 90, a.ymin = 0, a.ymax = 1.1 * cmax;
    a.xtick = 10;
    a.xlabel = "\u03b8 (deg)";
    a.ylabel = "contrast (p95\u2212p5)/(2 p50)";
    a.title = names[k] + " relief: fitted s = " + FormatFixed(fits[k].s, 4) +
              (fits[k].s_se ? " \u00b1 " + FormatFixed(*fits[k].s_se, 4) : "");
    a.legend = 1;
    a.text_scale = 1.6;
    c.LinePlot(90 + k * 560, 90, 440, 380, a,
               {{thetas, ref[k], kBlack, 1, 2.0, 17, "reference"},
                {thetas, fitted[k], kBlue, 1, 2.0, 4,
                 "2\u00bdD, fitted s = " + FormatFixed(fits[k].s, 3)},
                {thetas, paper[k], kOrange, 2, 1.5, -1, "2\u00bdD, s = 0.09"}});
  }
}

void WriteFigure(FigureCanvas& canvas, const std::filesystem::path& path) {
  WriteFileAtomic(path.string(), canvas.Finish());
}

template <typename Draw>
void WriteFigureSet(const std::filesystem::path& dir, const std::string& stem,
                    int width, int height, const std::string& vector,
                    Draw&& draw, std::vector<std::string>* written) {
  {
    FigureCanvas png(FigureFormat::kPng, width, height);
    draw(png);
    WriteFigure(png, dir / (stem + ".png"));
    written->push_back(stem + ".png");
  }
  for (const char* fmt : {"pdf", "svg"}) {
    if (vector != fmt && vector != "both") continue;
    FigureCanvas v(
        std::string(fmt) == "pdf" ? FigureFormat::kPdf : FigureFormat::kSvg,
        width, height);
    draw(v);
    WriteFigure(v, dir / (stem + "." + fmt));
    written->push_back(stem + "." + fmt);
  }
}

// The flags that no figure checks itself; the shading of the 2\u00bdD
// figures.
stimuli::ShadingParams FiguresShading(const FiguresFlags& f) {
  if (f.vector != "pdf" && f.vector != "svg" && f.vector != "both" &&
      f.vector != "none") {
    throw UsageError("--vector '" + f.vector +
                     "' is not pdf, svg, both or none");
  }
  if (f.figure1_size < 16 || f.figure1_size > 2048) {
    throw UsageError("--figure1-size " + std::to_string(f.figure1_size) +
                     " is outside [16, 2048]");
  }
  stimuli::ShadingParams shading;
  shading.mode = stimuli::Mode::k25D;
  shading.s = f.s;
  std::string why;
  const auto fiducial = stimuli::ParseFiducial(f.fiducial, &why);
  if (!fiducial) throw UsageError("--fiducial: " + why);
  shading.fiducial = *fiducial;
  const auto profile = stimuli::ParseProfile(f.profile);
  if (!profile) {
    throw UsageError("--profile '" + f.profile + "' is not paper or smooth");
  }
  shading.profile = *profile;
  if (!shading.IsValid(&why)) throw UsageError("--" + why);
  return shading;
}

// Figure 1: four cylinders, orthographically projected plaster texture.
void WriteFigure1(const FiguresFlags& f, const std::filesystem::path& dir,
                  std::vector<std::string>* written) {
  std::string error;
  const stimuli::TexturePtr plaster =
      stimuli::LoadTexture("builtin:plaster", {}, &error);
  if (!plaster) throw UsageError(error);
  stimuli::Renderer renderer;
  const int size = f.figure1_size;
  struct Panel {
    stimuli::Mode mode;
    std::string label;
  };
  const Panel panels[] = {{stimuli::Mode::kWarp, "warp (texture only)"},
                          {stimuli::Mode::kDiffuse, "diffuse (2D)"},
                          {stimuli::Mode::kBlackshot, "blackshot"},
                          {stimuli::Mode::k25D, "2\u00bdD, s = 0.09"}};
  std::vector<std::vector<float>> images;
  for (const Panel& p : panels) {
    stimuli::RenderOptions o;
    o.scene.object = stimuli::ObjectKind::kCylinder;
    o.scene.mapping = stimuli::Mapping::kOrthographic;
    o.scene.width = size;
    o.scene.height = size;
    o.scene.theta_deg = f.figure1_theta;
    o.scene.phi_deg = f.figure1_phi;
    o.scene.background = 1.0;
    o.scene.rotate_x_deg = f.figure1_tilt;
    o.scene.supersample = 2;
    o.shading.mode = p.mode;
    o.shading.s = 0.09;
    if (!o.IsValid(&error)) throw UsageError("--figure1-" + error);
    stimuli::RenderResult r;
    if (!renderer.Render(plaster, o, &r, &error)) throw UsageError(error);
    images.push_back(r.Gray());
  }
  const double cell = 400, gap = 24;
  const int width = int(4 * cell + 5 * gap);
  const int height = int(cell + 130);
  WriteFigureSet(
      dir, "figure1", width, height, f.vector,
      [&](FigureCanvas& c) {
        c.Text(gap, 34,
               "Figure 1, regenerated: cylinders with an "
               "orthographically projected plaster texture, "
               "one light (\u03b8 = " +
                   Num(f.figure1_theta) +
                   "\u00b0, \u03c6 = " + Num(f.figure1_phi) + "\u00b0)" +
                   (f.figure1_tilt != 0
                        ? ", tilted " + Num(f.figure1_tilt) + "\u00b0"
                        : std::string()),
               20, 0, true);
        for (int k = 0; k < 4; ++k) {
          const double x = gap + k * (cell + gap);
          c.GrayImage(x, 60, cell, cell, images[k], size, size);
          c.Text(x + cell / 2, 60 + cell + 32, panels[k].label, 20, 0.5, true);
        }
      },
      written);
}

// Figure 3 and its numbers (figure3.tsv).
void WriteFigure3(const FiguresFlags& f, const std::filesystem::path& dir,
                  const std::vector<double>& thetas,
                  const std::vector<SurfaceSet>& sets,
                  std::vector<std::string>* written) {
  std::string tsv =
      "surface\tmethod\ttheta_deg\tp5\tp50\tp95\tcontrast\tblackshot\t"
      "bimodality\n";
  for (const SurfaceSet& set : sets) {
    for (const MethodSet& m : set.methods) {
      for (size_t i = 0; i < thetas.size(); ++i) {
        const stimuli::ImageStatistics& st = m.stats[i];
        tsv += set.surface + "\t" + m.method + "\t" +
               FormatStatistic(thetas[i]) + "\t" + FormatStatistic(st.p5) +
               "\t" + FormatStatistic(st.p50) + "\t" + FormatStatistic(st.p95) +
               "\t" + FormatStatistic(st.contrast) + "\t" +
               FormatStatistic(st.blackshot) + "\t" +
               FormatStatistic(st.bimodality) + "\n";
      }
    }
  }
  WriteFileAtomic((dir / "figure3.tsv").string(), tsv);
  written->push_back("figure3.tsv");
  {
    const int n = int(thetas.size());
    const int width = int(190 + n * 160 + 70 + 300 + 90 + 300 + 40);
    const int height = 96 + 6 * 252 + 50;
    WriteFigureSet(
        dir, "figure3", width, height, f.vector,
        [&](FigureCanvas& c) { DrawFigure3(c, sets, thetas, f.s); }, written);
  }
}

// The Smith comparison: every 5 degrees from 5 to 85 (smith.tsv).
void WriteSmith(const FiguresFlags& f, const std::filesystem::path& dir,
                std::vector<std::string>* written) {
  std::vector<std::string> names;
  std::vector<std::vector<double>> th, meas, att, sm, sma;
  std::vector<double> alphas;
  std::string smith_tsv =
      "surface\ttheta_deg\tshadowed\tattached\tcast\tsmith\t"
      "smith_attached\talpha_along_light\n";
  for (const char* preset : {"low", "high"}) {
    ReferenceSetup setup = MakeReferenceSetup(f.reference, preset);
    const double alpha =
        std::sqrt(2.0) * setup.field->RmsSlopeAlong(setup.options.phi_deg);
    names.push_back(preset);
    alphas.push_back(alpha);
    th.emplace_back(), meas.emplace_back(), att.emplace_back();
    sm.emplace_back(), sma.emplace_back();
    for (double theta = 5; theta <= 85; theta += 5) {
      stimuli::ReferenceOptions o = setup.options;
      o.theta_deg = theta;
      stimuli::ReferenceResult r;
      std::string error;
      if (!setup.renderer->Shadows(o, &r, &error)) throw UsageError(error);
      const double rad = theta * M_PI / 180;
      const double smith = stimuli::SmithShadowFraction(rad, alpha);
      const double smith_att = 0.5 * std::erfc(1.0 / (alpha * std::tan(rad)));
      th.back().push_back(theta);
      meas.back().push_back(r.ShadowedFraction());
      att.back().push_back(r.AttachedFraction());
      sm.back().push_back(smith);
      sma.back().push_back(smith_att);
      smith_tsv += std::string(preset) + "\t" + FormatStatistic(theta) + "\t" +
                   FormatStatistic(r.ShadowedFraction()) + "\t" +
                   FormatStatistic(r.AttachedFraction()) + "\t" +
                   FormatStatistic(double(r.cast) / double(r.samples)) + "\t" +
                   FormatStatistic(smith) + "\t" + FormatStatistic(smith_att) +
                   "\t" + FormatStatistic(alpha) + "\n";
    }
  }
  WriteFileAtomic((dir / "smith.tsv").string(), smith_tsv);
  written->push_back("smith.tsv");
  WriteFigureSet(
      dir, "smith", 1160, 540, f.vector,
      [&](FigureCanvas& c) {
        DrawSmith(c, names, th, meas, att, sm, sma, alphas);
      },
      written);
}

// The calibration of s per surface (calibration.tsv).
void WriteCalibration(const FiguresFlags& f, const std::filesystem::path& dir,
                      const std::vector<double>& thetas,
                      const std::vector<SurfaceSet>& sets,
                      const stimuli::ShadingParams& shading,
                      std::vector<std::string>* written) {
  std::vector<std::string> names;
  std::vector<std::vector<double>> ref, paper, fitted;
  std::vector<CalibrationResult> fits;
  std::string cal_tsv =
      "surface\ttheta_deg\treference_contrast\tfitted_contrast\t"
      "paper_s_contrast\tfitted_s\tfitted_s_se\n";
  std::string error;
  for (const SurfaceSet& set : sets) {
    const stimuli::PlaneStatistics plane(set.texture);
    CalibrationOptions options;
    options.shading = shading;
    for (size_t i = 0; i < thetas.size(); ++i) {
      const auto& c = set.methods[0].stats[i].contrast;
      if (c) {
        options.theta_deg.push_back(thetas[i]);
        options.target_contrast.push_back(*c);
      }
    }
    if (!options.IsValid(&error)) throw UsageError(error);
    fits.push_back(FitCalibration(plane, options));
    for (const std::string& w : fits.back().warnings) {
      WarnOnce(set.surface + " calibration: " + w);
    }
    names.push_back(set.surface);
    ref.push_back(options.target_contrast);
    fitted.push_back(fits.back().fitted_contrast);
    stimuli::ShadingParams at_paper = shading;
    at_paper.s = 0.09;
    paper.emplace_back();
    for (size_t i = 0; i < options.theta_deg.size(); ++i) {
      paper.back().push_back(
          plane.At(at_paper, options.theta_deg[i]).contrast.value_or(0));
      cal_tsv += set.surface + "\t" + FormatStatistic(options.theta_deg[i]) +
                 "\t" + FormatStatistic(options.target_contrast[i]) + "\t" +
                 FormatStatistic(fits.back().fitted_contrast[i]) + "\t" +
                 FormatStatistic(paper.back().back()) + "\t" +
                 FormatStatistic(fits.back().s) + "\t" +
                 FormatStatistic(fits.back().s_se) + "\n";
    }
  }
  WriteFileAtomic((dir / "calibration.tsv").string(), cal_tsv);
  written->push_back("calibration.tsv");
  const std::vector<double> cal_theta = thetas;
  WriteFigureSet(
      dir, "calibration", 1160, 540, f.vector,
      [&](FigureCanvas& c) {
        DrawCalibration(c, names, cal_theta, ref, paper, fitted, fits);
      },
      written);
}

int RunFigures(const FiguresFlags& f) {
  const std::vector<double> thetas = ParseNumberList(f.theta, "--theta");
  CheckReferenceAngles(thetas, "--theta");
  const stimuli::ShadingParams shading = FiguresShading(f);
  // Validates the reference flags before any work.
  MakeReferenceSetup(f.reference, "low");
  std::error_code ec;
  std::filesystem::create_directories(f.out, ec);
  if (!std::filesystem::is_directory(f.out)) {
    throw UsageError("--out " + f.out + ": cannot create the folder");
  }
  const std::filesystem::path dir(f.out);
  std::vector<std::string> written;

  WriteFigure1(f, dir, &written);
  std::vector<SurfaceSet> sets;
  for (const char* preset : {"low", "high"}) {
    sets.push_back(MakeSurfaceSet(f, preset, thetas, shading));
  }
  WriteFigure3(f, dir, thetas, sets, &written);
  WriteSmith(f, dir, &written);
  WriteCalibration(f, dir, thetas, sets, shading, &written);
  std::string list;
  for (const std::string& w : written) list += (list.empty() ? "" : ", ") + w;
  std::printf("relief figures: %s in %s\n", list.c_str(), f.out.c_str());
  return 0;
}

}  // namespace

Command AddFiguresCommand(CLI::App& parent) {
  auto flags = std::make_shared<FiguresFlags>();
  CLI::App* app = parent.add_subcommand(
      "figures",
      "The paper's Figure 1 (four cylinders: warp, diffuse, blackshot, 2.5d) "
      "and Figure 3 (the physical reference of the low and high presets, and "
      "2D and 2.5D mappings of their 40-degree images, with histograms, "
      "percentile and contrast curves) regenerated, with figure3.tsv, the "
      "Smith comparison and the calibration of s.");
  app->add_option("--out", flags->out, "output folder (created if missing)")
      ->required();
  AddReferenceFlags(app, &flags->reference, /*with_preset=*/false);
  app->add_option("--theta", flags->theta,
                  "Figure 3 angles, degrees in [0, 89.5]")
      ->capture_default_str();
  app->add_option("--s", flags->s, "2.5D magnitude s of Figure 3, in [0, 1]")
      ->capture_default_str();
  app->add_option("--profile", flags->profile, "Figure 3: paper or smooth")
      ->capture_default_str();
  app->add_option("--fiducial", flags->fiducial,
                  "Figure 3: median, mean or a value in [0, 1]")
      ->capture_default_str();
  app->add_option("--vector", flags->vector,
                  "vector versions: pdf, svg, both or none")
      ->capture_default_str();
  app->add_option("--figure1-theta", flags->figure1_theta,
                  "Figure 1 light angle, degrees")
      ->capture_default_str();
  app->add_option("--figure1-phi", flags->figure1_phi,
                  "Figure 1 light azimuth, degrees")
      ->capture_default_str();
  app->add_option("--figure1-tilt", flags->figure1_tilt,
                  "Figure 1 cylinder rotation about x, degrees (shows a cap)")
      ->capture_default_str();
  app->add_option("--figure1-size", flags->figure1_size,
                  "Figure 1 cylinder image size, pixels")
      ->capture_default_str();
  app->footer(
      "Writes figure1.png, figure3.png, figure3.tsv (surface, method, "
      "theta_deg, p5, p50, p95, contrast, blackshot, bimodality = Sarle's "
      "coefficient), smith.png/.tsv and calibration.png/.tsv, and the vector "
      "versions (--vector). The surfaces default to the presets at 512 "
      "texels, so the 2D and 2.5D sets are fed with builtin:gaussian-low and "
      "builtin:gaussian-high.\nExit status: 0 success, 2 bad input, 1 "
      "internal error.");
  return {app, [flags] { return RunFigures(*flags); }};
}

}  // namespace relief::app
