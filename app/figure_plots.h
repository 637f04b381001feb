// A page of a figure (relief figures): images and text drawn with Cairo,
// every plot (axes, ticks, lines, histograms, legends) drawn with PLplot
// through its extcairo device on the same Cairo surface, so that one
// drawing makes the PNG and the vector (PDF, SVG) versions alike.
//
// Coordinates are page units from the top-left corner: pixels for PNG,
// points for PDF and SVG (the same numbers). Not thread-safe (PLplot keeps
// global state); one canvas at a time.
#ifndef RELIEF_APP_FIGURE_PLOTS_H_
#define RELIEF_APP_FIGURE_PLOTS_H_

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace relief::app {

enum class FigureFormat { kPng, kPdf, kSvg };

/// PLplot's colour map 0 as the figures set it.
enum PlotColor : int {
  kWhite = 0,
  kBlack = 1,
  kGray = 2,
  kLightGray = 3,
  kBlue = 4,
  kOrange = 5,
  kDarkGray = 6,
};

struct PlotSeries {
  std::vector<double> x, y;
  int color = kBlack;
  int style = 1;  // PLplot line style: 1 solid, 2 and up dashed
  double width = 1.5;
  int marker = -1;    // PLplot symbol code (e.g. 17 dot, 4 circle), -1 none
  std::string label;  // legend entry; empty: not in the legend
};

struct PlotAxes {
  double xmin = 0, xmax = 1, ymin = 0, ymax = 1;
  double xtick = 0, ytick = 0;  // 0: PLplot chooses
  std::string xlabel, ylabel, title;
  /// Legend corner: 0 none, 1 top left, 2 top right, 3 bottom left, 4
  /// bottom right.
  int legend = 2;
  double text_scale = 1.0;
};

class FigureCanvas {
 public:
  FigureCanvas(FigureFormat format, int width, int height);
  ~FigureCanvas();
  FigureCanvas(const FigureCanvas&) = delete;
  FigureCanvas& operator=(const FigureCanvas&) = delete;

  int width() const { return width_; }
  int height() const { return height_; }

  /// Text with its baseline at (x, y); align 0 left, 0.5 centre, 1 right;
  /// size in page units; angle in degrees, counter-clockwise.
  void Text(double x, double y, const std::string& text, double size,
            double align = 0.0, bool bold = false, double angle_deg = 0.0);

  /// A gray image (values in [0, 1], row-major, row 0 on top) scaled into
  /// the box, with a thin frame.
  void GrayImage(double x, double y, double w, double h,
                 const std::vector<float>& pixels, int width, int height);

  /// Axes with ticks, labels, title and the series, in the box of the
  /// plot's frame (labels are drawn outside it).
  void LinePlot(double x, double y, double w, double h, const PlotAxes& axes,
                const std::vector<PlotSeries>& series);

  /// A histogram of gray values over [0, 1] from the 256 bins of the image
  /// statistics (docs/STIMULI.md "Statistics")
  /// (bin k: round(255 v) = k), shown as 64 bins of 4 levels, bars scaled
  /// to the largest bin above the first; the first (black) bar is clipped
  /// at the top when it is larger, its share written beside it.
  void Histogram(double x, double y, double w, double h,
                 const std::array<int64_t, 256>& counts, bool x_labels,
                 double text_scale = 1.0);

  /// Ends the page and returns the encoded file (PNG, PDF or SVG bytes).
  std::string Finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int width_ = 0;
  int height_ = 0;
};

/// Box-filters a square gray image by an integer factor (for thumbnails).
std::vector<float> Downsample(const std::vector<float>& pixels, int width,
                              int height, int factor);

}  // namespace relief::app

#endif  // RELIEF_APP_FIGURE_PLOTS_H_
