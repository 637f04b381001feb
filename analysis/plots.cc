#include "relief/analysis/plots.h"

#include <plstream.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>

namespace relief::analysis {
namespace {

struct Rgb {
  int r, g, b;
};
// Colour-blind friendly (Okabe-Ito).
constexpr Rgb kPalette[] = {{0, 114, 178},   {213, 94, 0},  {0, 158, 115},
                            {204, 121, 167}, {230, 159, 0}, {86, 180, 233},
                            {120, 120, 120}, {240, 228, 66}};
constexpr int kNumColors = 8;
constexpr int kFirstColor = 2;              // cmap0 index of palette entry 0
constexpr int kFirstBand = 2 + kNumColors;  // translucent twins

// PLplot treats '#' as its escape character.
std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '#') out += '#';
    out += c;
  }
  return out;
}

void SetColours(plstream& pls) {
  pls.scmap0n(2 + 2 * kNumColors);
  pls.scol0(0, 255, 255, 255);
  pls.scol0(1, 0, 0, 0);
  for (int i = 0; i < kNumColors; ++i) {
    pls.scol0(kFirstColor + i, kPalette[i].r, kPalette[i].g, kPalette[i].b);
    pls.scol0a(kFirstBand + i, kPalette[i].r, kPalette[i].g, kPalette[i].b,
               0.18);
  }
}

// Draws with `draw` on a PNG page (cairo) and an SVG page (PLplot's own
// SVG driver, which writes text as <text> elements, not glyph outlines).
// Each file is drawn under a temporary name and renamed when whole.
bool Render(const std::string& stem, const std::function<void(plstream&)>& draw,
            std::string* error) {
  if (!PlottingAvailable()) {
    *error = "PLplot's pngcairo and svg devices are not available";
    return false;
  }
  for (const char* dev : {"pngcairo", "svg"}) {
    const bool png = std::strcmp(dev, "pngcairo") == 0;
    const std::string file = stem + (png ? ".png" : ".svg");
    const std::string partial = file + ".partial";
    auto pls = std::make_unique<plstream>();
    pls->sdev(dev);
    pls->sfnam(partial.c_str());
    pls->spage(0, 0, 1000, 680, 0, 0);
    SetColours(*pls);
    pls->init();
    pls->schr(0, 1.1);
    pls->adv(0);
    draw(*pls);
    pls.reset();  // closes and writes the file
    std::error_code ec;
    const auto size = std::filesystem::file_size(partial, ec);
    if (ec || size == 0) {
      std::filesystem::remove(partial, ec);
      *error = file + ": the plot was not written";
      return false;
    }
    std::filesystem::rename(partial, file, ec);
    if (ec) {
      std::filesystem::remove(partial, ec);
      *error = file + ": cannot write the plot";
      return false;
    }
  }
  return true;
}

void Range(const std::vector<double>& v, double* lo, double* hi) {
  for (double x : v) {
    if (std::isfinite(x)) {
      *lo = std::min(*lo, x);
      *hi = std::max(*hi, x);
    }
  }
}

void Pad(double* lo, double* hi, double frac) {
  if (!(*hi > *lo)) {
    const double c = std::isfinite(*lo) ? *lo : 0.0;
    *lo = c - 0.5;
    *hi = c + 0.5;
    return;
  }
  const double d = (*hi - *lo) * frac;
  *lo -= d;
  *hi += d;
}

// Widens [*lo, *hi] (the estimates' range) to take in the intervals, but
// never beyond twice the estimates' own span on either side: one interval
// of a nearly separated fit can be 10^6 times wider than the others, and
// the estimates must stay readable. Bars beyond the frame are clipped there
// (drawn without their end cap).
void RangeWithIntervals(const std::vector<std::optional<double>>& lo_bars,
                        const std::vector<std::optional<double>>& hi_bars,
                        double* lo, double* hi) {
  double span = *hi - *lo;
  if (!(span > 0)) {
    span = std::isfinite(*hi) ? std::max(std::abs(*hi), 1e-3) : 1.0;
  }
  const double floor = *lo - 2 * span, ceiling = *hi + 2 * span;
  for (const auto* bars : {&lo_bars, &hi_bars}) {
    for (const std::optional<double>& b : *bars) {
      if (!b || !std::isfinite(*b)) continue;
      const double v = std::clamp(*b, floor, ceiling);
      *lo = std::min(*lo, v);
      *hi = std::max(*hi, v);
    }
  }
}

// An interval bar at x: with end caps where it ends inside [y0, y1], cut
// at the frame (no cap) where it runs beyond.
void Bar(plstream& pls, double x, double lo, double hi, double y0, double y1) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return;
  if (lo >= y0 && hi <= y1) {
    pls.erry(1, &x, &lo, &hi);
    return;
  }
  const double a = std::clamp(lo, y0, y1), b = std::clamp(hi, y0, y1);
  pls.join(x, a, x, b);
  if (lo >= y0) pls.erry(1, &x, &lo, &lo);
  if (hi <= y1) pls.erry(1, &x, &hi, &hi);
}

void Frame(plstream& pls, double x0, double x1, double y0, double y1,
           const std::string& xl, const std::string& yl,
           const std::string& title, const std::string& note, bool x_numbers) {
  pls.vpor(0.11, 0.76, 0.19, 0.91);
  pls.wind(x0, x1, y0, y1);
  pls.col0(1);
  pls.width(1.0);
  pls.box(x_numbers ? "bcnst" : "bc", 0, 0, "bcnstv", 0, 0);
  pls.lab(Escape(xl).c_str(), Escape(yl).c_str(), Escape(title).c_str());
  if (!note.empty()) {
    pls.schr(0, 0.75);
    pls.mtex("b", 8.0, 0.0, 0.0, Escape(note).c_str());
    pls.schr(0, 1.1);
  }
}

void Legend(plstream& pls, const std::vector<std::string>& labels,
            const std::vector<int>& colours, bool symbols, bool lines,
            bool inside = false) {
  const int n = static_cast<int>(labels.size());
  if (n == 0) return;
  std::vector<PLINT> opt(
      n, (lines ? PL_LEGEND_LINE : 0) | (symbols ? PL_LEGEND_SYMBOL : 0));
  std::vector<const char*> text(n);
  std::vector<const char*> sym(n, "•");
  std::vector<std::string> escaped(n);
  for (int i = 0; i < n; ++i) {
    escaped[i] = Escape(labels[i]);
    text[i] = escaped[i].c_str();
  }
  std::vector<PLINT> col(colours.begin(), colours.end());
  std::vector<PLINT> styles(n, 1);
  std::vector<PLFLT> widths(n, 2.0);
  std::vector<PLFLT> scales(n, 1.0);
  std::vector<PLINT> numbers(n, 1);
  PLFLT w = 0, h = 0;
  pls.col0(1);
  pls.legend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
             inside ? PL_POSITION_RIGHT | PL_POSITION_TOP | PL_POSITION_INSIDE
                    : PL_POSITION_RIGHT | PL_POSITION_OUTSIDE,
             0.02, inside ? 0.02 : 0.0, 0.06, 0, 1, 1, n, 1, n, opt.data(), 0.8,
             0.9, 2.0, 0.0, col.data(), text.data(), nullptr, nullptr, nullptr,
             nullptr, col.data(), styles.data(), widths.data(), col.data(),
             scales.data(), numbers.data(), sym.data());
}

// A filled disc of `scale` x 2 mm radius centred exactly on (x, y).
void Dot(plstream& pls, double x, double y, double scale) {
  PLFLT sx0, sx1, sy0, sy1, vx0, vx1, vy0, vy1, wx0, wx1, wy0, wy1;
  pls.gspa(sx0, sx1, sy0, sy1);
  pls.gvpd(vx0, vx1, vy0, vy1);
  pls.gvpw(wx0, wx1, wy0, wy1);
  const double mm_x = (sx1 - sx0) * (vx1 - vx0) / (wx1 - wx0);
  const double mm_y = (sy1 - sy0) * (vy1 - vy0) / (wy1 - wy0);
  const double r = 2.0 * scale;
  constexpr int kSides = 24;
  PLFLT px[kSides], py[kSides];
  for (int i = 0; i < kSides; ++i) {
    const double a = 2 * M_PI * i / kSides;
    px[i] = x + r * std::cos(a) / mm_x;
    py[i] = y + r * std::sin(a) / mm_y;
  }
  pls.fill(kSides, px, py);
}

}  // namespace

bool PlplotHasDevices(std::initializer_list<const char*> devices) {
  const char* menu_storage[128];
  const char* name_storage[128];
  const char** menus = menu_storage;
  const char** names = name_storage;
  int n = 128;
  plgDevs(&menus, &names, &n);
  for (const char* device : devices) {
    bool found = false;
    for (int i = 0; i < n && !found; ++i) {
      found = std::strcmp(names[i], device) == 0;
    }
    if (!found) return false;
  }
  return true;
}

bool PlottingAvailable() {
  static const bool available = PlplotHasDevices({"pngcairo", "svg"});
  return available;
}

bool WriteCurvePlot(const CurvePlot& plot, const std::string& stem,
                    std::string* error) {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0;
  int nmax = 1;
  for (const CurveSeries& s : plot.series) {
    Range(s.x, &x0, &x1);
    Range(s.fit_x, &x0, &x1);
    for (int n : s.n) nmax = std::max(nmax, n);
  }
  Pad(&x0, &x1, 0.02);
  return Render(
      stem,
      [&](plstream& pls) {
        Frame(pls, x0, x1, -0.02, 1.02, plot.x_label, plot.y_label, plot.title,
              plot.note, true);
        std::vector<std::string> labels;
        std::vector<int> colours;
        for (size_t i = 0; i < plot.series.size(); ++i) {
          const CurveSeries& s = plot.series[i];
          const int c = static_cast<int>(i % kNumColors);
          if (s.fit_x.size() >= 2 && s.band_lo.size() == s.fit_x.size()) {
            std::vector<double> px(s.fit_x), py(s.band_lo);
            for (size_t j = s.fit_x.size(); j-- > 0;) {
              px.push_back(s.fit_x[j]);
              py.push_back(s.band_hi[j]);
            }
            pls.col0(kFirstBand + c);
            pls.fill(static_cast<PLINT>(px.size()), px.data(), py.data());
          }
          pls.col0(kFirstColor + c);
          pls.width(2.0);
          if (s.fit_x.size() >= 2) {
            pls.line(static_cast<PLINT>(s.fit_x.size()), s.fit_x.data(),
                     s.fit_y.data());
          }
          for (size_t j = 0; j < s.x.size(); ++j) {
            Dot(pls, s.x[j], s.proportion[j],
                0.3 + 0.9 * std::sqrt(static_cast<double>(s.n[j]) / nmax));
          }
          labels.push_back(s.label);
          colours.push_back(kFirstColor + c);
        }
        Legend(pls, labels, colours, true, true);
      },
      error);
}

bool WriteThresholdPlot(const ThresholdPlot& plot, const std::string& stem,
                        std::string* error) {
  double x0 = 0, x1 = 90;
  double y0 = std::numeric_limits<double>::infinity(), y1 = -y0;
  Range(plot.threshold, &y0, &y1);
  Range(plot.fit_threshold, &y0, &y1);
  RangeWithIntervals(plot.lo, plot.hi, &y0, &y1);
  Pad(&y0, &y1, 0.05);
  return Render(
      stem,
      [&](plstream& pls) {
        Frame(pls, x0, x1, y0, y1, "illumination angle θ (degrees)",
              plot.y_label, plot.title, plot.note, true);
        std::vector<std::string> labels = {"independent fits"};
        std::vector<int> colours = {kFirstColor};
        pls.col0(kFirstColor);
        pls.width(1.5);
        for (size_t i = 0; i < plot.theta_deg.size(); ++i) {
          if (plot.lo[i] && plot.hi[i]) {
            Bar(pls, plot.theta_deg[i], *plot.lo[i], *plot.hi[i], y0, y1);
          }
          Dot(pls, plot.theta_deg[i], plot.threshold[i], 1.4);
        }
        if (plot.fit_theta_deg.size() >= 2) {
          pls.col0(kFirstColor + 1);
          pls.width(2.0);
          pls.line(static_cast<PLINT>(plot.fit_theta_deg.size()),
                   plot.fit_theta_deg.data(), plot.fit_threshold.data());
          labels.push_back(plot.fit_label);
          colours.push_back(kFirstColor + 1);
        }
        Legend(pls, labels, colours, true, true, true);
      },
      error);
}

bool WriteScalePlot(const ScalePlot& plot, const std::string& stem,
                    std::string* error) {
  const int m = static_cast<int>(plot.items.size());
  double y0 = std::numeric_limits<double>::infinity(), y1 = -y0;
  Range(plot.value, &y0, &y1);
  RangeWithIntervals(plot.lo, plot.hi, &y0, &y1);
  Pad(&y0, &y1, 0.08);
  return Render(
      stem,
      [&](plstream& pls) {
        Frame(pls, -0.5, m - 0.5, y0, y1, "item", plot.y_label, plot.title,
              plot.note, false);
        pls.col0(1);
        for (int i = 0; i < m; ++i) {
          pls.mtex("b", 1.5, (i + 0.5) / m, 0.5, Escape(plot.items[i]).c_str());
        }
        pls.col0(kFirstColor);
        pls.width(1.5);
        for (int i = 0; i < m; ++i) {
          double x = i;
          if (plot.lo[i] && plot.hi[i]) {
            Bar(pls, x, *plot.lo[i], *plot.hi[i], y0, y1);
          }
          Dot(pls, x, plot.value[i], 1.4);
        }
        Legend(pls, {"scale value"}, {kFirstColor}, true, false, true);
      },
      error);
}

// ---- The population model's plot (analysis/population.h). ----------------

namespace {

// log10 of the positive values; NaN for the others.
std::vector<double> Log10s(const std::vector<double>& v) {
  std::vector<double> out;
  for (double x : v) out.push_back(x > 0 ? std::log10(x) : NAN);
  return out;
}

// The window of the population plot: angles in degrees, log10 thresholds.
struct LogWindow {
  double x0, x1, y0, y1;
};

// A window that spans every positive threshold and band end (padded, and
// 5 degrees beyond the angles within [0, 90]); false when nothing is
// positive.
bool PopulationWindow(const PopulationPlot& plot, LogWindow* w) {
  double y0 = std::numeric_limits<double>::infinity(), y1 = -y0;
  double x0 = 90, x1 = 0;
  auto take = [&](const std::vector<double>& th, const std::vector<double>& y) {
    for (size_t i = 0; i < y.size() && i < th.size(); ++i) {
      if (!(y[i] > 0) || !std::isfinite(y[i])) continue;
      y0 = std::min(y0, std::log10(y[i]));
      y1 = std::max(y1, std::log10(y[i]));
      x0 = std::min(x0, th[i]);
      x1 = std::max(x1, th[i]);
    }
  };
  for (const PopulationPlotObserver& o : plot.observers) {
    take(o.theta_deg, o.threshold);
    take(o.curve_theta_deg, o.curve_threshold);
  }
  take(plot.theta_deg, plot.threshold);
  take(plot.theta_deg, plot.band_lo);
  take(plot.theta_deg, plot.band_hi);
  if (!std::isfinite(y0)) return false;
  Pad(&y0, &y1, 0.05);
  *w = {std::max(0.0, x0 - 5), std::min(90.0, x1 + 5), y0, y1};
  return true;
}

// The axes (log y), labels and note of the population plot.
void PopulationAxes(plstream& pls, const PopulationPlot& plot,
                    const LogWindow& w) {
  pls.vpor(0.11, 0.95, 0.19, 0.91);
  pls.wind(w.x0, w.x1, w.y0, w.y1);
  pls.col0(1);
  pls.width(1.0);
  pls.box("bcnst", 0, 0, "bcnstlv", 0, 0);
  pls.lab("illumination angle θ (degrees)", Escape(plot.y_label).c_str(),
          Escape(plot.title).c_str());
  if (!plot.note.empty()) {
    pls.schr(0, 0.75);
    pls.mtex("b", 8.0, 0.0, 0.0, Escape(plot.note).c_str());
    pls.schr(0, 1.1);
  }
}

// The between-observer band, filled and clipped to the window, with its
// legend entry.
void PopulationBand(plstream& pls, const PopulationPlot& plot,
                    const LogWindow& w, std::vector<std::string>* labels,
                    std::vector<int>* colours) {
  const size_t m = plot.theta_deg.size();
  if (!(m >= 2 && plot.band_lo.size() == m && plot.band_hi.size() == m)) {
    return;
  }
  std::vector<double> px, py;
  const std::vector<double> lo = Log10s(plot.band_lo);
  const std::vector<double> hi = Log10s(plot.band_hi);
  for (size_t j = 0; j < m; ++j) {
    if (!std::isfinite(lo[j])) continue;
    px.push_back(plot.theta_deg[j]);
    py.push_back(std::clamp(lo[j], w.y0, w.y1));
  }
  for (size_t j = m; j-- > 0;) {
    if (!std::isfinite(hi[j])) continue;
    px.push_back(plot.theta_deg[j]);
    py.push_back(std::clamp(hi[j], w.y0, w.y1));
  }
  if (px.size() >= 3) {
    pls.col0(kFirstBand + 6);
    pls.fill(static_cast<PLINT>(px.size()), px.data(), py.data());
    labels->push_back(plot.band_label);
    colours->push_back(kFirstColor + 6);
  }
}

// Each observer's curve and threshold dots; a legend entry each for up to
// 7 observers, else one for them all.
void PopulationObservers(plstream& pls, const PopulationPlot& plot,
                         const LogWindow& w, std::vector<std::string>* labels,
                         std::vector<int>* colours) {
  // Colours cycle over the palette without its grey.
  const int observer_colours[] = {0, 1, 2, 3, 4, 5, 7};
  const bool each = plot.observers.size() <= 7;
  for (size_t i = 0; i < plot.observers.size(); ++i) {
    const PopulationPlotObserver& o = plot.observers[i];
    const int c = kFirstColor + observer_colours[i % 7];
    pls.col0(c);
    pls.width(1.0);
    const std::vector<double> cy = Log10s(o.curve_threshold);
    if (o.curve_theta_deg.size() >= 2) {
      pls.line(static_cast<PLINT>(o.curve_theta_deg.size()),
               o.curve_theta_deg.data(), cy.data());
    }
    const std::vector<double> dy = Log10s(o.threshold);
    for (size_t j = 0; j < o.theta_deg.size() && j < dy.size(); ++j) {
      if (std::isfinite(dy[j]) && dy[j] >= w.y0 && dy[j] <= w.y1) {
        Dot(pls, o.theta_deg[j], dy[j], 0.8);
      }
    }
    if (each) {
      labels->push_back(o.label);
      colours->push_back(c);
    }
  }
  if (!each) {
    labels->push_back(std::to_string(plot.observers.size()) + " observers");
    colours->push_back(kFirstColor);
  }
}

}  // namespace

bool WritePopulationPlot(const PopulationPlot& plot, const std::string& stem,
                         std::string* error) {
  LogWindow w;
  if (!PopulationWindow(plot, &w)) {
    *error = stem + ": nothing positive to plot";
    return false;
  }
  return Render(
      stem,
      [&](plstream& pls) {
        PopulationAxes(pls, plot, w);
        std::vector<std::string> labels;
        std::vector<int> colours;
        // The between-observer band, the observers, then the population
        // curve over them.
        PopulationBand(pls, plot, w, &labels, &colours);
        PopulationObservers(pls, plot, w, &labels, &colours);
        const size_t m = plot.theta_deg.size();
        if (m >= 2) {
          const std::vector<double> py = Log10s(plot.threshold);
          pls.col0(1);
          pls.width(3.0);
          pls.line(static_cast<PLINT>(m), plot.theta_deg.data(), py.data());
          labels.push_back(plot.population_label);
          colours.push_back(1);
        }
        Legend(pls, labels, colours, false, true, true);
      },
      error);
}

}  // namespace relief::analysis
