// Plots of the analysis, drawn with PLplot, each written as PNG (cairo) and
// SVG (PLplot's SVG driver: text as text) (`<stem>.png`, `<stem>.svg`).
#ifndef RELIEF_ANALYSIS_PLOTS_H_
#define RELIEF_ANALYSIS_PLOTS_H_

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

/// True when PLplot has its pngcairo and svg devices.
bool PlottingAvailable();

/// Each writes stem.png and stem.svg; false with `error` if it cannot.
bool WriteCurvePlot(const CurvePlot& plot, const std::string& stem,
                    std::string* error);
bool WriteThresholdPlot(const ThresholdPlot& plot, const std::string& stem,
                        std::string* error);
bool WriteScalePlot(const ScalePlot& plot, const std::string& stem,
                    std::string* error);

}  // namespace relief::analysis

#endif  // RELIEF_ANALYSIS_PLOTS_H_
