// [staircase], [staircase.updown] and [staircase.quest]
// (schema_parser.h).
#include "schema_parser.h"

#include <algorithm>
#include <string>

#include "relief/analysis/psychometric_function.h"
#include "relief/base/format.h"

namespace relief::protocols::internal {

using ::relief::FormatNumber;

void SchemaParser::ReadStaircase(TableReader& t) {
  StaircaseSettings& sc = p_->staircase;
  if (auto v = t.String("method")) {
    if (*v == "updown") {
      sc.method = StaircaseMethod::kUpDown;
      method_known_ = true;
    } else if (*v == "quest") {
      sc.method = StaircaseMethod::kQuest;
      method_known_ = true;
    } else {
      t.Error("method", "must be 'updown' or 'quest', got " + Quote(*v));
    }
  } else if (t.present() && !t.Has("method")) {
    t.Missing("method");
  }
  if (auto v = t.Number("min", Range{0, 1})) sc.min = *v;
  if (auto v = t.Number("max", Range{0, 1})) sc.max = *v;
  if (!(sc.min < sc.max)) {
    t.Error(t.Has("max") ? "max" : "min",
            "staircase.min (" + FormatNumber(sc.min) +
                ") must be below staircase.max (" + FormatNumber(sc.max) + ")");
  }
  if (auto v =
          t.NumberList("start", Range{sc.min, sc.max}, true, 1, 100, true)) {
    sc.start = *v;
  } else if (t.present() && !t.Has("start")) {
    t.Missing("start");
  }
  if (auto v = t.Integer("max_trials", 1, 10000)) {
    sc.max_trials = static_cast<int>(*v);
  } else if (t.present() && !t.Has("max_trials")) {
    t.Missing("max_trials");
  }
  if (auto v = t.Integer("min_trials", 0, 10000)) {
    sc.min_trials = static_cast<int>(*v);
    if (sc.max_trials > 0 && sc.min_trials > sc.max_trials) {
      t.Error("min_trials", "must not exceed staircase.max_trials (" +
                                std::to_string(sc.max_trials) + ")");
    }
  }
  TableReader updown = t.Table("updown");
  TableReader quest = t.Table("quest");
  if (method_known_ && sc.method == StaircaseMethod::kUpDown) {
    t.Forbid("quest", "only used when staircase.method is 'quest'");
    if (!updown.present() && !t.Has("updown")) t.Missing("updown");
    ReadUpDown(updown);
  } else if (method_known_) {
    t.Forbid("updown", "only used when staircase.method is 'updown'");
    ReadQuest(quest);
  }
  t.Finish();
}

void SchemaParser::ReadUpDown(TableReader& t) {
  StaircaseSettings& sc = p_->staircase;
  if (auto v = t.Integer("up", 1, 10)) sc.up = static_cast<int>(*v);
  if (auto v = t.Integer("down", 1, 10)) sc.down = static_cast<int>(*v);
  if (auto v = t.NumberList("step_sizes", Range{0, 1e6, true, false}, true, 1,
                            100, false)) {
    sc.step_sizes = *v;
  } else if (t.present() && !t.Has("step_sizes")) {
    t.Missing("step_sizes");
  }
  if (auto v = t.String("step_type")) {
    if (*v == "linear") {
      sc.step_type = StepType::kLinear;
    } else if (*v == "log") {
      sc.step_type = StepType::kLog;
    } else if (*v == "db") {
      sc.step_type = StepType::kDecibel;
    } else {
      t.Error("step_type", "must be 'linear', 'log' or 'db', got " + Quote(*v));
    }
  }
  if (sc.step_type != StepType::kLinear) {
    const bool bad_start = std::any_of(sc.start.begin(), sc.start.end(),
                                       [](double s) { return s <= 0; });
    if (sc.min <= 0 || bad_start) {
      t.Error("step_type",
              "multiplicative steps ('log', 'db') need staircase.min > 0 "
              "and every staircase.start > 0");
    }
  }
  if (auto v = t.Integer("max_reversals", 0, 10000)) {
    sc.max_reversals = static_cast<int>(*v);
  }
  t.Finish();
}

void SchemaParser::ReadQuest(TableReader& t) {
  StaircaseSettings& sc = p_->staircase;
  if (auto v = t.String("family")) {
    if (!analysis::ParseFamily(*v)) {
      t.Error("family",
              "must be 'normal', 'logistic', 'weibull' or 'gumbel', got " +
                  Quote(*v));
    } else {
      sc.quest_family = *v;
    }
  }
  if (auto v = t.Number("beta", Range{0, 100, true, false})) {
    sc.quest_beta = *v;
  }
  if (auto v = t.Number("lapse", Range{0, 0.5, false, true})) {
    sc.quest_lapse = *v;
  }
  if (auto v = t.Number("prior_sd", Range{0, 10, true, false})) {
    sc.prior_sd = *v;
  }
  if (auto v = t.Integer("grid_points", 11, 100001)) {
    sc.grid_points = static_cast<int>(*v);
  }
  if (auto v = t.String("placement")) {
    if (*v == "mean") {
      sc.placement = QuestPlacement::kMean;
    } else if (*v == "mode") {
      sc.placement = QuestPlacement::kMode;
    } else {
      t.Error("placement", "must be 'mean' or 'mode', got " + Quote(*v));
    }
  }
  if (auto v = t.Number("stop_sd", Range{0, 10})) sc.stop_sd = *v;
  t.Finish();
}

}  // namespace relief::protocols::internal
