#include "presentation.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace relief::app {

namespace {

bool ValidTable(const std::vector<std::pair<int, double>>& table) {
  if (table.size() < 2) return false;
  if (table.front().first != 0 || table.back().first != 255) return false;
  for (size_t i = 0; i < table.size(); ++i) {
    if (!std::isfinite(table[i].second)) return false;
    if (i > 0 && (table[i].first <= table[i - 1].first ||
                  table[i].second <= table[i - 1].second)) {
      return false;
    }
  }
  return true;
}

}  // namespace

DisplayTransfer DisplayTransfer::FromDisplay(
    const protocols::DisplaySettings& display) {
  DisplayTransfer t;
  if (!display.calibration.empty()) {
    t = Calibration(display.calibration);
  } else if (display.gamma) {
    t = Gamma(*display.gamma);
  }
  t.WithDither(display.dither_bits);
  return t;
}

DisplayTransfer DisplayTransfer::Identity() { return DisplayTransfer(); }

DisplayTransfer DisplayTransfer::Gamma(double gamma) {
  DisplayTransfer t;
  t.kind_ = Kind::kGamma;
  t.gamma_ = std::isfinite(gamma) ? std::clamp(gamma, 0.5, 5.0) : 1.0;
  return t;
}

DisplayTransfer DisplayTransfer::Calibration(
    std::vector<std::pair<int, double>> table) {
  DisplayTransfer t;
  if (!ValidTable(table)) return t;
  t.kind_ = Kind::kCalibration;
  t.table_ = std::move(table);
  return t;
}

DisplayTransfer& DisplayTransfer::WithDither(int bits) {
  dither_bits_ = bits >= 9 && bits <= 16 ? bits : 0;
  return *this;
}

double DisplayTransfer::Map(double linear) const {
  if (!(linear >= 0)) return 0;  // negative or NaN
  linear = std::min(linear, 1.0);
  switch (kind_) {
    case Kind::kIdentity:
      return linear;
    case Kind::kGamma:
      return std::pow(linear, 1.0 / gamma_);
    case Kind::kCalibration: {
      const double lo = table_.front().second, hi = table_.back().second;
      const double want = lo + linear * (hi - lo);
      size_t i = 1;
      while (i + 1 < table_.size() && table_[i].second < want) ++i;
      const auto& [d0, l0] = table_[i - 1];
      const auto& [d1, l1] = table_[i];
      const double f = std::clamp((want - l0) / (l1 - l0), 0.0, 1.0);
      return (d0 + f * (d1 - d0)) / 255.0;
    }
  }
  return linear;
}

double DisplayTransfer::Luminance(double drive) const {
  if (!(drive >= 0)) drive = 0;
  drive = std::min(drive, 1.0);
  switch (kind_) {
    case Kind::kIdentity:
      return drive;
    case Kind::kGamma:
      return std::pow(drive, gamma_);
    case Kind::kCalibration: {
      const double d = drive * 255.0;
      size_t i = 1;
      while (i + 1 < table_.size() && table_[i].first < d) ++i;
      const auto& [d0, l0] = table_[i - 1];
      const auto& [d1, l1] = table_[i];
      const double f = std::clamp((d - d0) / double(d1 - d0), 0.0, 1.0);
      return l0 + f * (l1 - l0);
    }
  }
  return drive;
}

double BayerThreshold(int x, int y) {
  static constexpr int kBayer[4][4] = {
      {0, 8, 2, 10}, {12, 4, 14, 6}, {3, 11, 1, 9}, {15, 7, 13, 5}};
  const int i = ((y % 4) + 4) % 4, j = ((x % 4) + 4) % 4;
  return (kBayer[i][j] + 0.5) / 16.0;
}

int DisplayTransfer::Quantize(double drive, int x, int y) const {
  if (!(drive >= 0)) drive = 0;
  drive = std::min(drive, 1.0);
  if (dither_bits_ == 0) return static_cast<int>(std::lround(drive * 255.0));
  const double levels = double((1 << dither_bits_) - 1);
  const double fine = std::round(drive * levels) / levels;
  const double v = std::floor(fine * 255.0 + BayerThreshold(x, y));
  return static_cast<int>(std::clamp(v, 0.0, 255.0));
}

std::vector<float> DisplayTransfer::Table(int n) const {
  n = std::max(n, 2);
  std::vector<float> table(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    table[static_cast<size_t>(i)] =
        static_cast<float>(Map(double(i) / (n - 1)));
  }
  return table;
}

std::string DisplayTransfer::Description() const {
  char buf[160];
  switch (kind_) {
    case Kind::kIdentity:
      std::snprintf(buf, sizeof buf, "identity");
      break;
    case Kind::kGamma:
      std::snprintf(buf, sizeof buf, "gamma %g", gamma_);
      break;
    case Kind::kCalibration:
      std::snprintf(buf, sizeof buf,
                    "calibration table (%zu points, %g-%g cd/m2)",
                    table_.size(), table_.front().second, table_.back().second);
      break;
  }
  std::string text = buf;
  if (dither_bits_ > 0) {
    text += ", dithering to " + std::to_string(dither_bits_) + " bits";
  }
  return text;
}

int DroppedFrames(double interval_s, double period_s) {
  if (!std::isfinite(interval_s) || !std::isfinite(period_s) ||
      interval_s <= 0 || period_s <= 0) {
    return 0;
  }
  if (interval_s <= 1.5 * period_s) return 0;
  const double frames = std::round(interval_s / period_s) - 1;
  return static_cast<int>(std::clamp(frames, 1.0, 1e9));
}

std::optional<double> MedianSwapInterval(const std::vector<double>& times) {
  std::vector<double> d;
  for (size_t i = 1; i < times.size(); ++i) {
    const double v = times[i] - times[i - 1];
    if (std::isfinite(v) && v > 0) d.push_back(v);
  }
  if (d.empty()) return std::nullopt;
  const size_t mid = d.size() / 2;
  std::nth_element(d.begin(), d.begin() + static_cast<long>(mid), d.end());
  if (d.size() % 2 == 1) return d[mid];
  const double upper = d[mid];
  const double lower =
      *std::max_element(d.begin(), d.begin() + static_cast<long>(mid));
  return 0.5 * (lower + upper);
}

bool PlausibleRefreshHz(double hz) {
  return std::isfinite(hz) && hz >= 20 && hz <= 500;
}

std::optional<int> GlfwKeyForName(std::string_view name) {
  if (name.size() == 1) {
    const char c = name[0];
    if (c >= 'a' && c <= 'z') return GLFW_KEY_A + (c - 'a');
    if (c >= '0' && c <= '9') return GLFW_KEY_0 + (c - '0');
    return std::nullopt;
  }
  if (name.size() == 4 && name.substr(0, 3) == "kp_" && name[3] >= '0' &&
      name[3] <= '9') {
    return GLFW_KEY_KP_0 + (name[3] - '0');
  }
  static constexpr std::pair<std::string_view, int> kNamed[] = {
      {"left", GLFW_KEY_LEFT},
      {"right", GLFW_KEY_RIGHT},
      {"up", GLFW_KEY_UP},
      {"down", GLFW_KEY_DOWN},
      {"space", GLFW_KEY_SPACE},
      {"enter", GLFW_KEY_ENTER},
      {"kp_enter", GLFW_KEY_KP_ENTER},
      {"tab", GLFW_KEY_TAB},
      {"backspace", GLFW_KEY_BACKSPACE},
      {"escape", GLFW_KEY_ESCAPE},
      {"comma", GLFW_KEY_COMMA},
      {"period", GLFW_KEY_PERIOD},
      {"slash", GLFW_KEY_SLASH},
      {"semicolon", GLFW_KEY_SEMICOLON},
      {"minus", GLFW_KEY_MINUS},
      {"equal", GLFW_KEY_EQUAL},
      {"left_shift", GLFW_KEY_LEFT_SHIFT},
      {"right_shift", GLFW_KEY_RIGHT_SHIFT},
  };
  for (const auto& [n, key] : kNamed) {
    if (n == name) return key;
  }
  return std::nullopt;
}

int SimulatedObserverIndex(std::string_view observer) {
  if (observer.size() < 4 || observer.substr(0, 3) != "sim") return 1;
  int index = 0;
  const char* begin = observer.data() + 3;
  const char* end = observer.data() + observer.size();
  const auto r = std::from_chars(begin, end, index);
  if (r.ec != std::errc() || r.ptr != end || index < 1) return 1;
  return index;
}

}  // namespace relief::app
