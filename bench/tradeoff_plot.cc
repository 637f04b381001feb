// The Pareto plot of relief_tradeoff, drawn with PLplot's cairo devices.
#include <plstream.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include "bench/tradeoff.h"
#include "relief/analysis/plots.h"

namespace relief::bench {
namespace {

struct Rgb {
  int r, g, b;
};
// Okabe-Ito, then black: one colour per method.
constexpr Rgb kPalette[] = {{230, 159, 0},   {86, 180, 233}, {0, 158, 115},
                            {213, 94, 0},    {0, 114, 178},  {204, 121, 167},
                            {120, 120, 120}, {150, 110, 0},  {0, 0, 0}};
constexpr int kNumColors = 9;
constexpr int kFirstColor = 3;  // cmap0: 0 white, 1 black, 2 light gray

const char* const kSurfaceGlyph[] = {"●", "▲"};

using Getter = std::optional<double> (*)(const TradeoffRow&);

struct Panel {
  const char* title;
  const char* ylabel;
  Getter get;
};

std::optional<double> Contrast(const TradeoffRow& r) {
  return r.contrast_error;
}
std::optional<double> Percentile(const TradeoffRow& r) {
  return r.percentile_error;
}
std::optional<double> Histogram(const TradeoffRow& r) {
  return r.histogram_distance;
}

void DrawPanel(plstream& pls, const Panel& panel,
               const std::vector<TradeoffRow>& rows,
               const std::vector<std::string>& methods,
               const std::vector<std::string>& surfaces, double vx0,
               double vx1) {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0;
  double y0 = x0, y1 = -x0;
  for (const TradeoffRow& r : rows) {
    x0 = std::min(x0, r.ns_per_pixel);
    x1 = std::max(x1, r.ns_per_pixel);
    const std::optional<double> e = panel.get(r);
    if (e && *e > 0) {
      y0 = std::min(y0, *e);
      y1 = std::max(y1, *e);
    }
  }
  if (!(x1 >= x0)) x0 = 1, x1 = 10;
  if (!(y1 >= y0)) y0 = 1, y1 = 10;
  // Log axes: world coordinates are log10 values. Errors of exactly 0 sit
  // on a floor half a decade below the smallest positive one.
  const double lx0 = std::floor(std::log10(x0) - 0.15);
  const double lx1 = std::ceil(std::log10(x1) + 0.15);
  const double floor_y = std::floor(std::log10(y0)) - 0.5;
  const double ly0 = floor_y - 0.3;
  const double ly1 = std::ceil(std::log10(y1) + 0.1);
  pls.vpor(vx0, vx1, 0.27, 0.87);
  pls.wind(lx0, lx1, ly0, ly1);
  pls.col0(1);
  pls.width(1.0);
  pls.schr(0, 0.55);
  pls.box("bcnstl", 0, 0, "bcnstvl", 0, 0);
  pls.schr(0, 0.6);
  pls.mtex("b", 3.2, 0.5, 0.5, "ns per pixel, one thread (log)");
  pls.mtex("l", 5.0, 0.5, 0.5, panel.ylabel);
  pls.schr(0, 0.7);
  pls.mtex("t", 1.5, 0.5, 0.5, panel.title);
  // The floor of exact (zero-error) methods.
  {
    const PLFLT fx[2] = {lx0, lx1};
    const PLFLT fy[2] = {floor_y, floor_y};
    pls.col0(2);
    pls.lsty(3);
    pls.line(2, fx, fy);
    pls.lsty(1);
    pls.col0(1);
    pls.schr(0, 0.5);
    pls.ptex(lx0 + 0.03 * (lx1 - lx0), floor_y + 0.04 * (ly1 - ly0), 1, 0, 0,
             "0: identical to brute force");
  }
  // Each surface's Pareto front: the points no faster point beats.
  for (size_t si = 0; si < surfaces.size(); ++si) {
    std::vector<std::pair<double, double>> pts;
    for (const TradeoffRow& r : rows) {
      const std::optional<double> e = panel.get(r);
      if (r.surface != surfaces[si] || !e) continue;
      pts.push_back(
          {std::log10(r.ns_per_pixel), *e > 0 ? std::log10(*e) : floor_y});
    }
    std::sort(pts.begin(), pts.end());
    std::vector<PLFLT> fx, fy;
    double best = std::numeric_limits<double>::infinity();
    for (const auto& [x, y] : pts) {
      if (y < best) {
        if (!fx.empty()) {  // a staircase: across, then down
          fx.push_back(x);
          fy.push_back(best);
        }
        fx.push_back(x);
        fy.push_back(y);
        best = y;
      }
    }
    pls.col0(2);
    pls.lsty(si == 0 ? 1 : 2);
    pls.width(2.0);
    pls.line(int(fx.size()), fx.data(), fy.data());
    pls.lsty(1);
    pls.width(1.0);
  }
  pls.schr(0, 0.65);
  for (const TradeoffRow& r : rows) {
    const std::optional<double> e = panel.get(r);
    if (!e) continue;
    const auto m = std::find(methods.begin(), methods.end(), r.method);
    const auto s = std::find(surfaces.begin(), surfaces.end(), r.surface);
    if (m == methods.end() || s == surfaces.end()) continue;
    const int mi = int(m - methods.begin()) % kNumColors;
    const int si = int(s - surfaces.begin()) % 2;
    PLFLT x = std::log10(r.ns_per_pixel);
    PLFLT y = *e > 0 ? std::log10(*e) : floor_y;
    pls.col0(kFirstColor + mi);
    pls.string(1, &x, &y, kSurfaceGlyph[si]);
  }
  pls.col0(1);
  pls.schr(0, 1.0);
}

// Below the panels: the methods' colours in a row, then the surfaces'
// markers and front lines.
void DrawLegend(plstream& pls, const std::vector<std::string>& methods,
                const std::vector<std::string>& surfaces) {
  pls.vpor(0.03, 0.97, 0.02, 0.12);
  pls.wind(0, 1, 0, 1);
  const int n = int(methods.size());
  const double col = 0.76 / std::max(1, (n + 1) / 2);
  for (int i = 0; i < n; ++i) {
    const double x = 0.02 + (i / 2) * col;
    PLFLT y = i % 2 == 0 ? 0.75 : 0.25;
    PLFLT gx = x;
    pls.schr(0, 0.8);
    pls.col0(kFirstColor + i % kNumColors);
    pls.string(1, &gx, &y, "■");
    pls.col0(1);
    pls.schr(0, 0.6);
    pls.ptex(x + 0.012, y - 0.08, 1, 0, 0, methods[i].c_str());
  }
  const double x = 0.80;
  for (size_t i = 0; i < surfaces.size() && i < 2; ++i) {
    PLFLT y = i == 0 ? 0.75 : 0.25;
    PLFLT gx = x;
    pls.schr(0, 0.8);
    pls.string(1, &gx, &y, kSurfaceGlyph[i]);
    const PLFLT lx[2] = {x + 0.012, x + 0.05};
    const PLFLT ly[2] = {y, y};
    pls.col0(2);
    pls.lsty(i == 0 ? 1 : 2);
    pls.width(2.0);
    pls.line(2, lx, ly);
    pls.lsty(1);
    pls.width(1.0);
    pls.col0(1);
    pls.schr(0, 0.6);
    pls.ptex(x + 0.056, y - 0.08, 1, 0, 0,
             (surfaces[i] + " (line: Pareto front)").c_str());
  }
}

}  // namespace

bool WriteParetoPlot(const std::vector<TradeoffRow>& rows,
                     const std::vector<std::string>& methods,
                     const std::string& title, const std::string& stem,
                     std::string* error) {
  if (!analysis::PlplotHasDevices({"pngcairo", "svgcairo"})) {
    *error = "PLplot's cairo devices are not available";
    return false;
  }
  std::vector<std::string> surfaces;
  for (const TradeoffRow& r : rows) {
    if (std::find(surfaces.begin(), surfaces.end(), r.surface) ==
        surfaces.end()) {
      surfaces.push_back(r.surface);
    }
  }
  const Panel panels[3] = {
      {"contrast curve", "contrast_error: RMS of ln(c / c_ref)", Contrast},
      {"percentile curves (p5, p50, p95)",
       "percentile_error: RMS, 8-bit levels", Percentile},
      {"histograms", "histogram_distance: EMD, 8-bit levels", Histogram}};
  for (const char* dev : {"pngcairo", "svgcairo"}) {
    const std::string file =
        stem + (std::strcmp(dev, "pngcairo") == 0 ? ".png" : ".svg");
    auto pls = std::make_unique<plstream>();
    pls->sdev(dev);
    pls->sfnam(file.c_str());
    pls->spage(0, 0, 1800, 700, 0, 0);
    pls->scmap0n(kFirstColor + kNumColors);
    pls->scol0(0, 255, 255, 255);
    pls->scol0(1, 0, 0, 0);
    pls->scol0(2, 170, 170, 170);
    for (int i = 0; i < kNumColors; ++i) {
      pls->scol0(kFirstColor + i, kPalette[i].r, kPalette[i].g, kPalette[i].b);
    }
    pls->init();
    pls->adv(0);
    for (int p = 0; p < 3; ++p) {
      const double w = 0.26, gap = 0.07;
      const double vx0 = 0.06 + p * (w + gap);
      DrawPanel(*pls, panels[p], rows, methods, surfaces, vx0, vx0 + w);
    }
    DrawLegend(*pls, methods, surfaces);
    pls->vpor(0, 1, 0, 1);
    pls->wind(0, 1, 0, 1);
    pls->schr(0, 0.75);
    pls->ptex(0.5, 0.96, 1, 0, 0.5, title.c_str());
    pls.reset();  // closes and writes the file
    FILE* f = std::fopen(file.c_str(), "rb");
    if (!f) {
      *error = file + ": the plot was not written";
      return false;
    }
    std::fclose(f);
  }
  return true;
}

}  // namespace relief::bench
