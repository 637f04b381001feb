// Plots of the analysis, drawn with PLplot, each written as PNG (cairo) and
// SVG (PLplot's SVG driver: text as text) (`<stem>.png`, `<stem>.svg`).
#ifndef RELIEF_ANALYSIS_PLOTS_H_
#define RELIEF_ANALYSIS_PLOTS_H_

#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

namespace relief::analysis {

/// One psychometric curve: data points (x, proportion, trials) and the
/// fitted curve with its band, all on the same x axis.
struct CurveSeries {
  std::string label;
  std::vector<double> x, proportion;
  std::vector<int> n;
  std::vector<double> fit_x, fit_y, band_lo, band_hi;
};

struct CurvePlot {
  std::string title;
  std::string x_label;
  std::string y_label = "proportion chose test";
  std::string note;  // one line under the plot (e.g. what the band is)
  std::vector<CurveSeries> series;
};

/// Thresholds against angle with intervals, and an optional fitted law.
struct ThresholdPlot {
  std::string title;
  std::string y_label;
  std::string note;
  std::vector<double> theta_deg, threshold;
  std::vector<std::optional<double>> lo, hi;  // interval, may be missing
  std::string fit_label;
  std::vector<double> fit_theta_deg, fit_threshold;
};

/// Scale values of items with intervals.
struct ScalePlot {
  std::string title;
  std::string y_label;
  std::string note;
  std::vector<std::string> items;
  std::vector<double> value;
  std::vector<std::optional<double>> lo, hi;
};

/// True when PLplot has every one of the named output devices ("pngcairo",
/// "svg", "svgcairo", ...).
bool PlplotHasDevices(std::initializer_list<const char*> devices);

/// True when PLplot has its pngcairo and svg devices (the analysis plots).
bool PlottingAvailable();

/// Each writes stem.png and stem.svg; false with `error` if it cannot.
bool WriteCurvePlot(const CurvePlot& plot, const std::string& stem,
                    std::string* error);
bool WriteThresholdPlot(const ThresholdPlot& plot, const std::string& stem,
                        std::string* error);
bool WriteScalePlot(const ScalePlot& plot, const std::string& stem,
                    std::string* error);

/// The population model: every observer's thresholds against angle (dots:
/// its own per-angle fits; thin line: its conditional tan-power curve) and
/// the population curve with a band (the between-observer range). The
/// threshold axis is logarithmic (the tan-power law is a straight line in
/// log threshold against log tan theta); non-positive values are left out.
struct PopulationPlotObserver {
  std::string label;
  std::vector<double> theta_deg, threshold;  // dots
  std::vector<double> curve_theta_deg, curve_threshold;
};
struct PopulationPlot {
  std::string title;
  std::string y_label;
  std::string note;
  std::vector<PopulationPlotObserver> observers;
  std::string population_label, band_label;
  std::vector<double> theta_deg, threshold, band_lo, band_hi;
};
bool WritePopulationPlot(const PopulationPlot& plot, const std::string& stem,
                         std::string* error);

}  // namespace relief::analysis

#endif  // RELIEF_ANALYSIS_PLOTS_H_
