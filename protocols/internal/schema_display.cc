// [display] (with its calibration table) and [stimulus]
// (schema_parser.h).
#include "schema_parser.h"

#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "relief/base/format.h"

namespace relief::protocols::internal {

using ::relief::FormatNumber;
using stimuli::Fiducial;
using stimuli::Profile;

namespace {

constexpr char kGeometryNeeded[] =
    "needs display.viewing_distance_cm, display.screen_width_cm and "
    "display.screen_width_px";

}  // namespace

void SchemaParser::ReadDisplay(TableReader& t) {
  DisplaySettings& d = p_->display;
  if (auto v = t.Number("background", Range{0, 1})) d.background = *v;
  const bool has_gamma = t.Has("gamma");
  const bool has_table = t.Has("calibration");
  if (has_gamma && has_table) {
    t.Error("calibration",
            "give display.gamma or display.calibration, "
            "not both");
  }
  if (auto v = t.Number("gamma", Range{0.5, 5})) d.gamma = *v;
  if (has_table) {
    d.gamma.reset();
    ReadCalibration(t);
  }
  if (auto v = t.Number("viewing_distance_cm", Range{0, 10000, true})) {
    d.viewing_distance_cm = *v;
  }
  if (auto v = t.Number("screen_width_cm", Range{0, 10000, true})) {
    d.screen_width_cm = *v;
  }
  if (auto v = t.Integer("screen_width_px", 1, 100000)) {
    d.screen_width_px = static_cast<int>(*v);
  }
  if (auto v = t.Integer("screen_height_px", 1, 100000)) {
    d.screen_height_px = static_cast<int>(*v);
  }
  if (auto v = t.Number("refresh_hz", Range{1, 1000})) d.refresh_hz = *v;
  if (auto v = t.Integer("dither_bits", 0, 16)) {
    if (*v != 0 && *v < 9) {
      t.Error("dither_bits",
              "must be 0 (off) or 9 to 16, got " + std::to_string(*v));
    } else {
      d.dither_bits = static_cast<int>(*v);
    }
  }
  if (auto v = t.Integer("screen", 0, 63)) d.screen = static_cast<int>(*v);
  t.Finish();
}

void SchemaParser::ReadCalibration(TableReader& t) {
  const toml::node* node = t.Node("calibration");
  const auto* array = node->as_array();
  if (array == nullptr) {
    t.Error("calibration",
            "expected an array of [digital value, cd/m²] pairs, got " +
                internal::TypeName(*node));
    return;
  }
  if (array->size() < 2 || array->size() > 65536) {
    t.Error("calibration",
            "expected at least 2 [digital value, cd/m²] "
            "pairs, got " +
                std::to_string(array->size()));
    return;
  }
  std::vector<std::pair<int, double>> table;
  for (size_t i = 0; i < array->size(); ++i) {
    const toml::node& entry = *array->get(i);
    const std::string key = t.KeyPath("calibration[" + std::to_string(i) + "]");
    const int line = internal::LineOf(entry);
    const auto* pair = entry.as_array();
    if (pair == nullptr || pair->size() != 2 || !pair->get(0)->is_integer() ||
        !(pair->get(1)->is_integer() || pair->get(1)->is_floating_point())) {
      sink_->Add(line, key,
                 "expected [digital value (integer), luminance in cd/m²]");
      return;
    }
    const int64_t value = pair->get(0)->as_integer()->get();
    const double luminance =
        pair->get(1)->is_integer()
            ? static_cast<double>(pair->get(1)->as_integer()->get())
            : pair->get(1)->as_floating_point()->get();
    if (value < 0 || value > 255) {
      sink_->Add(
          line, key,
          "digital value must be in [0, 255], got " + std::to_string(value));
      return;
    }
    if (!(luminance >= 0 && luminance <= 100000)) {
      sink_->Add(line, key,
                 "luminance must be in [0, 100000] cd/m², got " +
                     FormatNumber(luminance));
      return;
    }
    if (!table.empty() &&
        (value <= table.back().first || luminance <= table.back().second)) {
      sink_->Add(line, key,
                 "digital values and luminances must both "
                 "increase strictly from entry to entry");
      return;
    }
    table.emplace_back(static_cast<int>(value), luminance);
  }
  if (table.front().first != 0 || table.back().first != 255) {
    t.Error("calibration", "must start at digital value 0 and end at 255");
    return;
  }
  p_->display.calibration = table;
}

std::optional<std::pair<int, int>> SchemaParser::ReadPixelSize(
    TableReader& t, const std::string& key, int lo, int hi) {
  const toml::node* node = t.Node(key);
  if (node == nullptr) return std::nullopt;
  if (node->is_integer()) {
    auto v = t.Integer(key, lo, hi);
    if (!v) return std::nullopt;
    return std::make_pair(static_cast<int>(*v), static_cast<int>(*v));
  }
  if (!node->is_array()) {
    t.Error(key, "expected an integer or [width, height], got " +
                     internal::TypeName(*node));
    return std::nullopt;
  }
  auto v =
      t.NumberList(key, Range{static_cast<double>(lo), static_cast<double>(hi)},
                   false, 2, 2, false);
  if (!v) return std::nullopt;
  if ((*v)[0] != std::floor((*v)[0]) || (*v)[1] != std::floor((*v)[1])) {
    t.Error(key, "expected whole pixels");
    return std::nullopt;
  }
  return std::make_pair(static_cast<int>((*v)[0]), static_cast<int>((*v)[1]));
}

std::optional<std::pair<double, double>> SchemaParser::ReadDegreeSize(
    TableReader& t, const std::string& key, const Range& range) {
  const toml::node* node = t.Node(key);
  if (node == nullptr) return std::nullopt;
  auto v = t.NumberList(key, range, true, 1, 2, false);
  if (!v) return std::nullopt;
  if (v->size() == 1) return std::make_pair((*v)[0], (*v)[0]);
  return std::make_pair((*v)[0], (*v)[1]);
}

bool SchemaParser::HasVisualAngleGeometry() const {
  const DisplaySettings& d = p_->display;
  return d.viewing_distance_cm && d.screen_width_cm && d.screen_width_px;
}

void SchemaParser::ReadStimulus(TableReader& t) {
  ReadStimulusSize(t);
  ReadStimulusGap(t);
  CheckStimulusFitsScreen(t);
  ReadStimulusShading(t);
  t.Finish();
}

void SchemaParser::ReadStimulusSize(TableReader& t) {
  StimulusSettings& s = p_->stimulus;
  const DisplaySettings& d = p_->display;
  if (t.Has("size_px") && t.Has("size_deg")) {
    t.Error("size_deg",
            "give stimulus.size_px or stimulus.size_deg, not "
            "both");
  }
  if (auto v = ReadPixelSize(t, "size_px", 16, 8192)) {
    s.width_px = v->first;
    s.height_px = v->second;
  }
  if (auto v = ReadDegreeSize(t, "size_deg", Range{0, 120, true, false})) {
    if (!HasVisualAngleGeometry()) {
      t.Error("size_deg", kGeometryNeeded);
    } else {
      s.size_source = SizeSource::kDegrees;
      s.width_deg = v->first;
      s.height_deg = v->second;
      s.width_px = PixelsForDegrees(v->first, *d.viewing_distance_cm,
                                    *d.screen_width_cm, *d.screen_width_px);
      s.height_px = PixelsForDegrees(v->second, *d.viewing_distance_cm,
                                     *d.screen_width_cm, *d.screen_width_px);
      if (s.width_px < 16 || s.height_px < 16 || s.width_px > 8192 ||
          s.height_px > 8192) {
        t.Error("size_deg", "gives " + std::to_string(s.width_px) + "x" +
                                std::to_string(s.height_px) +
                                " pixels; stimuli must be 16 to 8192 pixels");
      }
    }
  }
}

void SchemaParser::ReadStimulusGap(TableReader& t) {
  StimulusSettings& s = p_->stimulus;
  const DisplaySettings& d = p_->display;
  if (p_->layout == Layout::kSideBySide) {
    if (t.Has("gap_px") && t.Has("gap_deg")) {
      t.Error("gap_deg",
              "give stimulus.gap_px or stimulus.gap_deg, not "
              "both");
    }
    if (auto v = t.Integer("gap_px", 0, 8192)) s.gap_px = static_cast<int>(*v);
    if (auto v = t.Number("gap_deg", Range{0, 120})) {
      if (!HasVisualAngleGeometry()) {
        t.Error("gap_deg", kGeometryNeeded);
      } else {
        s.gap_deg = *v;
        s.gap_px = PixelsForDegrees(*v, *d.viewing_distance_cm,
                                    *d.screen_width_cm, *d.screen_width_px);
      }
    }
  } else {
    t.Forbid("gap_px", "only used by side_by_side presentation");
    t.Forbid("gap_deg", "only used by side_by_side presentation");
  }
}

void SchemaParser::CheckStimulusFitsScreen(TableReader& t) {
  StimulusSettings& s = p_->stimulus;
  const DisplaySettings& d = p_->display;
  if (d.screen_width_px) {
    const int needed = p_->layout == Layout::kSideBySide
                           ? 2 * s.width_px + s.gap_px
                           : s.width_px;
    if (needed > *d.screen_width_px) {
      const std::string key = t.Has("size_deg") ? "size_deg" : "size_px";
      t.Error(key, "the stimuli need " + std::to_string(needed) +
                       " pixels across but display.screen_width_px is " +
                       std::to_string(*d.screen_width_px));
    }
  }
  if (d.screen_height_px && s.height_px > *d.screen_height_px) {
    const std::string key = t.Has("size_deg") ? "size_deg" : "size_px";
    t.Error(key, "the stimuli are " + std::to_string(s.height_px) +
                     " pixels high but display.screen_height_px is " +
                     std::to_string(*d.screen_height_px));
  }
}

void SchemaParser::ReadStimulusShading(TableReader& t) {
  StimulusSettings& s = p_->stimulus;
  if (auto v = t.Number("texture_scale", Range{0, 1000, true, false})) {
    s.texture_scale = *v;
  }
  if (const toml::node* node = t.Node("fiducial")) {
    if (const auto* str = node->as_string()) {
      if (str->get() == "median") {
        s.fiducial.kind = Fiducial::Kind::kMedian;
      } else if (str->get() == "mean") {
        s.fiducial.kind = Fiducial::Kind::kMean;
      } else {
        t.Error("fiducial",
                "must be 'median', 'mean' or a gray value in "
                "(0, 1], got " +
                    Quote(str->get()));
      }
    } else if (auto v = t.Number("fiducial", Range{0, 1, true, false})) {
      s.fiducial.kind = Fiducial::Kind::kValue;
      s.fiducial.value = *v;
    }
  }
  if (auto v = t.String("profile")) {
    if (const std::optional<Profile> profile = stimuli::ParseProfile(*v)) {
      s.profile = *profile;
    } else {
      t.Error("profile", "must be 'paper' or 'smooth', got " + Quote(*v));
    }
  }
  if (auto v = t.Number("roughness", Range{0, 10, true, false})) {
    s.roughness = *v;
  }
  if (auto v = t.Integer("offset_range", 2, 1 << 20)) {
    s.offset_range = static_cast<int>(*v);
  }
}

}  // namespace relief::protocols::internal
