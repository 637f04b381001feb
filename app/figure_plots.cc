#include "figure_plots.h"

#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>
#include <plstream.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace relief::app {

namespace {

cairo_status_t Append(void* closure, const unsigned char* data,
                      unsigned int length) {
  static_cast<std::string*>(closure)->append(
      reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

// PLplot's character scale for text of about 12 page units (its default
// height is far larger on these pages).
constexpr double kPlotText = 0.36;

std::string Percent(double fraction) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f%%", 100.0 * fraction);
  return buf;
}

}  // namespace

struct FigureCanvas::Impl {
  FigureFormat format;
  std::string bytes;  // PDF and SVG stream into it
  cairo_surface_t* surface = nullptr;
  cairo_t* cr = nullptr;
  std::unique_ptr<plstream> pls;
  int width = 0, height = 0;

  // Normalised PLplot viewport of a page box.
  void Viewport(double x, double y, double w, double h) {
    pls->vpor(x / width, (x + w) / width, 1.0 - (y + h) / height,
              1.0 - y / height);
  }
};

FigureCanvas::FigureCanvas(FigureFormat format, int width, int height)
    : impl_(std::make_unique<Impl>()), width_(width), height_(height) {
  Impl& d = *impl_;
  d.format = format;
  d.width = width;
  d.height = height;
  switch (format) {
    case FigureFormat::kPng:
      d.surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
      break;
    case FigureFormat::kPdf:
      d.surface =
          cairo_pdf_surface_create_for_stream(Append, &d.bytes, width, height);
      break;
    case FigureFormat::kSvg:
      d.surface =
          cairo_svg_surface_create_for_stream(Append, &d.bytes, width, height);
      break;
  }
  if (cairo_surface_status(d.surface) != CAIRO_STATUS_SUCCESS) {
    throw std::runtime_error("cannot create a Cairo surface");
  }
  d.cr = cairo_create(d.surface);
  cairo_set_source_rgb(d.cr, 1, 1, 1);
  cairo_paint(d.cr);
  // PLplot draws on the same context (it sets its own transform; our own
  // drawing resets to device space).
  cairo_save(d.cr);
  d.pls = std::make_unique<plstream>();
  d.pls->sdev("extcairo");
  d.pls->spage(0, 0, width, height, 0, 0);
  const PLINT r[] = {255, 0, 128, 200, 31, 214, 70};
  const PLINT g[] = {255, 0, 128, 200, 119, 95, 70};
  const PLINT b[] = {255, 0, 128, 200, 180, 2, 70};
  d.pls->scmap0(r, g, b, 7);
  d.pls->init();
  d.pls->cmd(PLESC_DEVINIT, d.cr);
  d.pls->adv(0);
}

FigureCanvas::~FigureCanvas() {
  Impl& d = *impl_;
  d.pls.reset();
  if (d.cr) cairo_destroy(d.cr);
  if (d.surface) cairo_surface_destroy(d.surface);
}

void FigureCanvas::Text(double x, double y, const std::string& text,
                        double size, double align, bool bold,
                        double angle_deg) {
  cairo_t* cr = impl_->cr;
  cairo_save(cr);
  cairo_identity_matrix(cr);
  cairo_select_font_face(
      cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
      bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t ext;
  cairo_text_extents(cr, text.c_str(), &ext);
  cairo_translate(cr, x, y);
  cairo_rotate(cr, -angle_deg * M_PI / 180.0);
  cairo_move_to(cr, -align * ext.x_advance, 0);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_show_text(cr, text.c_str());
  cairo_restore(cr);
}

void FigureCanvas::GrayImage(double x, double y, double w, double h,
                             const std::vector<float>& pixels, int width,
                             int height) {
  cairo_t* cr = impl_->cr;
  cairo_surface_t* img =
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
  unsigned char* data = cairo_image_surface_get_data(img);
  const int stride = cairo_image_surface_get_stride(img);
  for (int row = 0; row < height; ++row) {
    uint32_t* line = reinterpret_cast<uint32_t*>(data + size_t(row) * stride);
    for (int col = 0; col < width; ++col) {
      const double v =
          std::clamp(double(pixels[size_t(row) * width + col]), 0.0, 1.0);
      const uint32_t k = uint32_t(std::lround(255.0 * v));
      line[col] = (k << 16) | (k << 8) | k;
    }
  }
  cairo_surface_mark_dirty(img);
  cairo_save(cr);
  cairo_identity_matrix(cr);
  cairo_rectangle(cr, x, y, w, h);
  cairo_clip(cr);
  cairo_translate(cr, x, y);
  cairo_scale(cr, w / width, h / height);
  cairo_set_source_surface(cr, img, 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_GOOD);
  cairo_paint(cr);
  cairo_restore(cr);
  cairo_save(cr);
  cairo_identity_matrix(cr);
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  cairo_set_line_width(cr, 0.8);
  cairo_rectangle(cr, x, y, w, h);
  cairo_stroke(cr);
  cairo_restore(cr);
  cairo_surface_destroy(img);
}

void FigureCanvas::LinePlot(double x, double y, double w, double h,
                            const PlotAxes& axes,
                            const std::vector<PlotSeries>& series) {
  plstream& pls = *impl_->pls;
  const double ts = axes.text_scale * kPlotText;
  pls.schr(0, 0.9 * ts);
  pls.col0(kBlack);
  pls.lsty(1);
  pls.width(1.0);
  impl_->Viewport(x, y, w, h);
  pls.wind(axes.xmin, axes.xmax, axes.ymin, axes.ymax);
  pls.box("bcnst", axes.xtick, 0, "bcnstv", axes.ytick, 0);
  pls.schr(0, 1.0 * ts);
  if (!axes.xlabel.empty()) pls.mtex("b", 2.8, 0.5, 0.5, axes.xlabel.c_str());
  if (!axes.ylabel.empty()) pls.mtex("l", 4.2, 0.5, 0.5, axes.ylabel.c_str());
  if (!axes.title.empty()) pls.mtex("t", 0.8, 0.5, 0.5, axes.title.c_str());
  for (const PlotSeries& s : series) {
    if (s.x.empty()) continue;
    pls.col0(s.color);
    pls.lsty(s.style);
    pls.width(s.width);
    pls.line(int(s.x.size()), s.x.data(), s.y.data());
    if (s.marker >= 0) {
      pls.ssym(0, 1.5 * ts);
      pls.poin(int(s.x.size()), s.x.data(), s.y.data(), s.marker);
    }
  }
  // The legend: a short sample of each line and its label, inside a corner.
  std::vector<const PlotSeries*> entries;
  for (const PlotSeries& s : series) {
    if (!s.label.empty()) entries.push_back(&s);
  }
  if (axes.legend > 0 && !entries.empty()) {
    pls.schr(0, 0.8 * ts);
    pls.ssym(0, 1.5 * ts);
    const double dx = axes.xmax - axes.xmin, dy = axes.ymax - axes.ymin;
    // About 1.5 text heights per entry (text of ~12 units at scale 1).
    const double row = dy * 16.0 * axes.text_scale / h;
    const bool left = axes.legend == 1 || axes.legend == 3;
    const bool top = axes.legend <= 2;
    const double x0 = left ? axes.xmin + 0.04 * dx : axes.xmin + 0.52 * dx;
    for (size_t i = 0; i < entries.size(); ++i) {
      const double yy = top ? axes.ymax - (i + 0.9) * row
                            : axes.ymin + (entries.size() - i - 0.4) * row;
      const PlotSeries& s = *entries[i];
      const double lx[2] = {x0, x0 + 0.08 * dx};
      const double ly[2] = {yy, yy};
      pls.col0(s.color);
      pls.lsty(s.style);
      pls.width(s.width);
      pls.line(2, lx, ly);
      if (s.marker >= 0) {
        const double mx = x0 + 0.04 * dx;
        pls.poin(1, &mx, &yy, s.marker);
      }
      pls.col0(kBlack);
      pls.lsty(1);
      pls.ptex(x0 + 0.1 * dx, yy, 1, 0, 0, s.label.c_str());
    }
  }
  pls.col0(kBlack);
  pls.lsty(1);
  pls.width(1.0);
}

void FigureCanvas::Histogram(double x, double y, double w, double h,
                             const std::array<int64_t, 256>& counts,
                             bool x_labels, double text_scale) {
  plstream& pls = *impl_->pls;
  // Shown in 64 bins of 4 levels: an 8-bit input scaled by cos(theta) fills
  // 256 bins unevenly (a comb) that says nothing about the distribution.
  constexpr int kBins = 64;
  std::array<int64_t, kBins> bins{};
  int64_t total = 0, top = 0;
  for (int k = 0; k < 256; ++k) {
    bins[k / 4] += counts[k];
    total += counts[k];
  }
  for (int k = 1; k < kBins; ++k) top = std::max(top, bins[k]);
  if (top == 0) top = std::max<int64_t>(1, bins[0]);
  const double ymax = 1.05 * double(top);
  impl_->Viewport(x, y, w, h);
  pls.wind(0.0, 1.0, 0.0, ymax);
  // One polygon: the outline of the bars, bin k covering levels 4k..4k+3.
  std::vector<double> px, py;
  px.push_back(0.0);
  py.push_back(0.0);
  for (int k = 0; k < kBins; ++k) {
    const double lo = std::max(0.0, (4 * k - 0.5) / 255.0);
    const double hi = std::min(1.0, (4 * k + 3.5) / 255.0);
    const double v = std::min(double(bins[k]), ymax);
    px.push_back(lo);
    py.push_back(v);
    px.push_back(hi);
    py.push_back(v);
  }
  px.push_back(1.0);
  py.push_back(0.0);
  pls.col0(kDarkGray);
  pls.fill(int(px.size()), px.data(), py.data());
  pls.col0(kBlack);
  pls.width(0.8);
  pls.schr(0, 0.75 * text_scale * kPlotText);
  pls.box("bc", 0, 0, "bc", 0, 0);
  if (x_labels) {
    pls.mtex("b", 1.4, 0.0, 0.0, "0");
    pls.mtex("b", 1.4, 0.5, 0.5, "0.5");
    pls.mtex("b", 1.4, 1.0, 1.0, "1");
  }
  if (bins[0] > top && total > 0) {
    pls.col0(kOrange);
    pls.schr(0, 0.9 * text_scale * kPlotText);
    pls.ptex(0.62, 0.8 * ymax, 1, 0, 0,
             ("0: " + Percent(double(bins[0]) / double(total))).c_str());
    pls.col0(kBlack);
  }
  pls.width(1.0);
}

std::string FigureCanvas::Finish() {
  Impl& d = *impl_;
  d.pls.reset();  // ends PLplot's page on the context
  cairo_restore(d.cr);
  cairo_surface_flush(d.surface);
  std::string out;
  if (d.format == FigureFormat::kPng) {
    cairo_surface_write_to_png_stream(d.surface, Append, &out);
  } else {
    cairo_destroy(d.cr);
    d.cr = nullptr;
    cairo_surface_finish(d.surface);
    out.swap(d.bytes);
  }
  return out;
}

std::vector<float> Downsample(const std::vector<float>& pixels, int width,
                              int height, int factor) {
  const int w = width / factor, h = height / factor;
  std::vector<float> out(size_t(w) * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      double sum = 0;
      for (int dy = 0; dy < factor; ++dy) {
        for (int dx = 0; dx < factor; ++dx) {
          sum += pixels[size_t(y * factor + dy) * width + x * factor + dx];
        }
      }
      out[size_t(y) * w + x] = float(sum / (factor * factor));
    }
  }
  return out;
}

}  // namespace relief::app
