#include "presentation.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "relief/base/format.h"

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

void DisplayTransfer::Sync() {
  auto& p = formula_.relief_transfer;
  p = {};
  p.kind = static_cast<int>(kind_);
  p.gamma = gamma_;
  p.table_n = 2;
  for (size_t i = 0; i < table_.size() && i < 256; ++i) {
    p.table_d[i] = table_[i].first;
    p.table_l[i] = table_[i].second;
    p.table_n = static_cast<int>(i + 1);
  }
  p.dither_bits = dither_bits_;
}

DisplayTransfer DisplayTransfer::Identity() {
  DisplayTransfer t;
  t.Sync();
  return t;
}

DisplayTransfer DisplayTransfer::Gamma(double gamma) {
  DisplayTransfer t;
  t.kind_ = Kind::kGamma;
  t.gamma_ = std::isfinite(gamma) ? std::clamp(gamma, 0.5, 5.0) : 1.0;
  t.Sync();
  return t;
}

DisplayTransfer DisplayTransfer::Calibration(
    std::vector<std::pair<int, double>> table) {
  DisplayTransfer t;
  if (ValidTable(table) && table.size() <= 256) {
    t.kind_ = Kind::kCalibration;
    t.table_ = std::move(table);
  }
  t.Sync();
  return t;
}

DisplayTransfer& DisplayTransfer::WithDither(int bits) {
  dither_bits_ = bits >= 9 && bits <= 16 ? bits : 0;
  Sync();
  return *this;
}

double DisplayTransfer::Map(double linear) const {
  return formula_.ReliefDisplayMap(linear);
}

double DisplayTransfer::Luminance(double drive) const {
  return formula_.ReliefDisplayLuminance(drive);
}

double BayerThreshold(int x, int y) {
  static const display_formula::Formula kFormula{};
  return kFormula.ReliefBayerThreshold(x, y);
}

int DisplayTransfer::Quantize(double drive, int x, int y) const {
  return static_cast<int>(formula_.ReliefDisplayQuantize(drive, x, y));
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

namespace {

std::string Ms(double seconds, int digits = 3) {
  return FormatFixed(seconds * 1e3, digits) + " ms";
}

}  // namespace

bool SyncSamplingDone(const std::vector<double>& times, double nominal_hz,
                      const SyncThresholds& th) {
  const int intervals = static_cast<int>(times.size()) - 1;
  if (intervals < 1) return false;
  if (intervals >= th.max_intervals) return true;
  if (times.back() - times.front() >= th.max_seconds) return true;
  if (!(nominal_hz > 0)) return true;
  // Stop as soon as the verdict is known: too many missed swaps, or
  // swaps that do not block.
  int missed = 0;
  for (size_t i = 1; i < times.size(); ++i) {
    if (DroppedFrames(times[i] - times[i - 1], 1.0 / nominal_hz) > 0) ++missed;
  }
  if (missed > th.max_missed) return true;
  if (intervals >= th.early_intervals) {
    const std::optional<double> median = MedianSwapInterval(times);
    if (median && *median < th.min_blocking / nominal_hz) return true;
  }
  return false;
}

SyncReport AnalyseSwaps(const std::vector<double>& times, double nominal_hz,
                        const SyncThresholds& th) {
  SyncReport r;
  r.thresholds = th;
  r.nominal_hz = nominal_hz;
  const double period = nominal_hz > 0 ? 1.0 / nominal_hz : 0;
  std::vector<double> valid;
  for (size_t i = 1; i < times.size(); ++i) {
    const double d = times[i] - times[i - 1];
    ++r.intervals;
    if (DroppedFrames(d, period) > 0) {
      ++r.missed;
    } else {
      valid.push_back(d);
    }
  }
  if (times.size() >= 2) r.seconds = times.back() - times.front();
  r.valid = static_cast<int>(valid.size());
  r.median_interval_s = MedianSwapInterval(times);
  r.blocks = r.median_interval_s && period > 0 &&
             *r.median_interval_s >= th.min_blocking * period;
  if (!valid.empty()) {
    double mean = 0;
    for (double v : valid) mean += v;
    mean /= double(valid.size());
    r.mean_interval_s = mean;
    if (mean > 0) r.measured_hz = 1.0 / mean;
    if (valid.size() >= 2) {
      double ss = 0;
      for (double v : valid) ss += (v - mean) * (v - mean);
      r.sd_s = std::sqrt(ss / double(valid.size() - 1));
    }
  }
  const std::string nominal =
      Ms(period) + " (" + FormatShortest(nominal_hz) + " Hz)";
  if (!(period > 0)) {
    r.failure = "no nominal refresh rate to test against";
  } else if (!r.blocks) {
    r.failure =
        "swaps do not block: the median swap interval is " +
        (r.median_interval_s ? Ms(*r.median_interval_s) : std::string("n/a")) +
        " where the display's period is " + nominal + " (vsync not in effect)";
  } else if (r.missed > th.max_missed) {
    r.failure = std::to_string(r.missed) + " of " +
                std::to_string(r.intervals) +
                " swaps missed a refresh (at most " +
                std::to_string(th.max_missed) + " at " + nominal +
                "; median interval " + Ms(*r.median_interval_s) + ")";
  } else if (r.valid < th.min_valid) {
    r.failure =
        "only " + std::to_string(r.valid) + " one-refresh swap intervals in " +
        FormatFixed(r.seconds, 3) + " s (at least " +
        std::to_string(th.min_valid) + " at " + nominal + "; median interval " +
        (r.median_interval_s ? Ms(*r.median_interval_s) : std::string("n/a")) +
        ")";
  } else if (std::abs(*r.mean_interval_s - period) >
             th.max_deviation * period) {
    r.failure = "the mean swap interval is " + Ms(*r.mean_interval_s) + ", " +
                FormatFixed(100 * (*r.mean_interval_s - period) / period, 1) +
                "% off the nominal " + nominal + " (at most " +
                FormatShortest(100 * th.max_deviation) + "%)";
  } else if (!r.sd_s || *r.sd_s > th.max_sd_s) {
    r.failure = "the swap intervals' SD is " +
                (r.sd_s ? Ms(*r.sd_s) : std::string("n/a")) + " (at most " +
                Ms(th.max_sd_s, 1) + ")";
  } else {
    r.passed = true;
  }
  return r;
}

SyncReport RunSyncTest(const std::function<double()>& show_frame,
                       double nominal_hz, const SyncThresholds& thresholds,
                       std::vector<double>* times) {
  for (int i = 0; i < thresholds.warmup_swaps; ++i) show_frame();
  std::vector<double> timed;
  while (!SyncSamplingDone(timed, nominal_hz, thresholds)) {
    timed.push_back(show_frame());
  }
  SyncReport report = AnalyseSwaps(timed, nominal_hz, thresholds);
  if (times != nullptr) *times = std::move(timed);
  return report;
}

std::string SyncReport::Describe() const {
  const double period = nominal_hz > 0 ? 1.0 / nominal_hz : 0;
  auto ms = [](const std::optional<double>& s) {
    return s ? Ms(*s) : std::string("n/a");
  };
  std::string out = "sync test: " + std::to_string(intervals) +
                    " swap intervals in " + FormatFixed(seconds, 3) +
                    " s against the nominal " + FormatShortest(nominal_hz) +
                    " Hz (" + Ms(period) + ")\n";
  out += "  swaps block:     " + std::string(blocks ? "yes" : "NO") +
         " (median interval " + ms(median_interval_s) + "; at least " +
         Ms(thresholds.min_blocking * period) + ")\n";
  out += "  missed swaps:    " + std::to_string(missed) + " (at most " +
         std::to_string(thresholds.max_missed) + ")\n";
  out += "  valid intervals: " + std::to_string(valid) + " (at least " +
         std::to_string(thresholds.min_valid) + ")\n";
  out += "  mean interval:   " + ms(mean_interval_s);
  if (mean_interval_s && period > 0) {
    out += ", " + FormatFixed(100 * (*mean_interval_s - period) / period, 2) +
           "% from nominal (at most " +
           FormatShortest(100 * thresholds.max_deviation) + "%); measured " +
           FormatFixed(*measured_hz, 3) + " Hz";
  }
  out += "\n  SD:              " + ms(sd_s) + " (at most " +
         Ms(thresholds.max_sd_s, 1) + ")\n";
  out +=
      passed ? "  verdict: passed\n" : "  verdict: FAILED: " + failure + "\n";
  return out;
}

std::string SyncReport::Json() const {
  using J = nlohmann::ordered_json;
  auto opt = [](const std::optional<double>& v, double scale) {
    return v ? J(*v * scale) : J(nullptr);
  };
  J j;
  j["passed"] = passed;
  j["failure"] = passed ? J(nullptr) : J(failure);
  j["nominal_hz"] = nominal_hz;
  j["intervals"] = intervals;
  j["seconds"] = seconds;
  j["blocks"] = blocks;
  j["median_interval_ms"] = opt(median_interval_s, 1e3);
  j["missed"] = missed;
  j["valid"] = valid;
  j["mean_interval_ms"] = opt(mean_interval_s, 1e3);
  j["sd_ms"] = opt(sd_s, 1e3);
  j["measured_hz"] = opt(measured_hz, 1);
  j["thresholds"] = {{"max_intervals", thresholds.max_intervals},
                     {"max_seconds", thresholds.max_seconds},
                     {"min_blocking_periods", thresholds.min_blocking},
                     {"max_missed", thresholds.max_missed},
                     {"min_valid", thresholds.min_valid},
                     {"max_deviation", thresholds.max_deviation},
                     {"max_sd_ms", thresholds.max_sd_s * 1e3}};
  return j.dump();
}

namespace {

using protocols::FrameContent;

// The marker's band (levels 16 k ... 16 k + 15) of each content.
constexpr std::pair<FrameContent, int> kMarkerBands[] = {
    {FrameContent::kSyncTest, 0},   {FrameContent::kInstructions, 1},
    {FrameContent::kBreak, 2},      {FrameContent::kPause, 3},
    {FrameContent::kEnd, 4},        {FrameContent::kFixation, 5},
    {FrameContent::kIsi, 6},        {FrameContent::kBlank, 7},
    {FrameContent::kIti, 8},        {FrameContent::kSideBySide, 10},
    {FrameContent::kInterval1, 12}, {FrameContent::kInterval2, 14},
};

}  // namespace

int MarkerLevel(FrameContent content, int trial) {
  for (const auto& [c, band] : kMarkerBands) {
    if (c == content) return 16 * band + ((trial % 16) + 16) % 16;
  }
  return 0;
}

std::optional<std::pair<FrameContent, int>> DecodeMarker(int level) {
  if (level < 0 || level > 255) return std::nullopt;
  for (const auto& [c, band] : kMarkerBands) {
    if (level / 16 == band) return std::make_pair(c, level % 16);
  }
  return std::nullopt;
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
