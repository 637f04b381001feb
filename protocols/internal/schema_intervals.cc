// [test], [reference] and [paired]: the modes of the intervals
// (schema_parser.h).
#include "schema_parser.h"

#include <algorithm>
#include <optional>
#include <string>
#include <vector>

namespace relief::protocols::internal {

using stimuli::Mode;
using stimuli::ParseMode;

std::optional<Mode> SchemaParser::ReadMode(TableReader& t,
                                           const std::string& key,
                                           bool allow_physical) {
  auto v = t.String(key);
  if (!v) return std::nullopt;
  const std::optional<Mode> mode = ParseMode(*v);
  if (!mode || (!allow_physical && *mode == Mode::kPhysical)) {
    t.Error(key, std::string("must be 'warp', 'diffuse', 'blackshot', "
                             "'2.5d'") +
                     (allow_physical ? " or 'physical'" : "") + ", got " +
                     Quote(*v) +
                     (mode ? " (physical is only for references)" : ""));
    return std::nullopt;
  }
  return mode;
}

void SchemaParser::ReadTest(TableReader& t) {
  if (auto m = ReadMode(t, "mode", false)) p_->test_mode = *m;
  if (type_ == DesignType::kStaircase && p_->test_mode != Mode::k25D) {
    t.Error("mode",
            "staircase designs adapt s, so the test mode must be "
            "'2.5d'");
  }
  t.Finish();
}

void SchemaParser::ReadReference(TableReader& t) {
  if (auto m = ReadMode(t, "mode", true)) p_->reference_mode = *m;
  const Mode mode = p_->reference_mode;
  if (mode == Mode::k25D) {
    if (auto v = t.Number("s", Range{0, 1})) p_->reference_s = *v;
  } else {
    t.Forbid("s", "only used when reference.mode is '2.5d'");
  }
  if (mode == Mode::kPhysical) {
    ReadPhysicalSurface(t);
  } else {
    t.Forbid("preset", "only used when reference.mode is 'physical'");
    t.Forbid("surface_seed", "only used when reference.mode is 'physical'");
  }
  t.Finish();
}

void SchemaParser::ReadPhysicalSurface(TableReader& t) {
  if (auto v = t.String("preset")) {
    if (*v != "low" && *v != "high") {
      t.Error("preset", "must be 'low' or 'high', got " + Quote(*v));
    } else {
      p_->reference_preset = *v;
    }
  }
  if (auto v = t.Integer("surface_seed", 0, kMaxSeed)) {
    p_->reference_surface_seed = static_cast<uint64_t>(*v);
  }
}

void SchemaParser::ReadPaired(TableReader& t) {
  if (auto v = t.StringList("modes", false, 2, 5, true)) {
    const toml::node* node = t.Node("modes");
    std::vector<Mode> modes;
    bool ok = true;
    for (size_t i = 0; i < v->size(); ++i) {
      const std::optional<Mode> mode = ParseMode((*v)[i]);
      if (!mode) {
        const toml::node* element = node->as_array()->get(i);
        sink_->Add(internal::LineOf(*element),
                   t.KeyPath("modes[" + std::to_string(i) + "]"),
                   "must be 'warp', 'diffuse', 'blackshot', '2.5d' or "
                   "'physical', got " +
                       Quote((*v)[i]));
        ok = false;
      } else {
        modes.push_back(*mode);
      }
    }
    if (ok) p_->paired_modes = modes;
  } else if (t.present() && !t.Has("modes")) {
    t.Missing("modes");
  }
  if (UsesPhysical()) {
    ReadPhysicalSurface(t);
  } else {
    t.Forbid("preset", "only used when a paired mode is 'physical'");
    t.Forbid("surface_seed", "only used when a paired mode is 'physical'");
  }
  t.Finish();
}

bool SchemaParser::UsesFactorS() const {
  if (type_ == DesignType::kConstant) return p_->test_mode == Mode::k25D;
  if (type_ == DesignType::kPaired) {
    return std::find(p_->paired_modes.begin(), p_->paired_modes.end(),
                     Mode::k25D) != p_->paired_modes.end();
  }
  return false;
}

bool SchemaParser::UsesPhysical() const {
  if (type_ == DesignType::kPaired) {
    return std::find(p_->paired_modes.begin(), p_->paired_modes.end(),
                     Mode::kPhysical) != p_->paired_modes.end();
  }
  return p_->reference_mode == Mode::kPhysical;
}

}  // namespace relief::protocols::internal
