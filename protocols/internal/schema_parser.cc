// The document, [experiment], [design], [presentation], [breaks] and the
// totals across sections (schema_parser.h).
#include "schema_parser.h"

#include <algorithm>
#include <string>
#include <vector>

#include "relief/base/format.h"

namespace relief::protocols::internal {

using ::relief::FormatNumber;
using stimuli::Mode;

namespace {

bool IsAlphanumeric(const std::string& s) {
  if (s.empty()) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
           (c >= '0' && c <= '9');
  });
}

}  // namespace

std::string Quote(const std::string& s) { return "'" + s + "'"; }

std::string JoinQuoted(const std::vector<std::string>& items) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += ", ";
    out += Quote(items[i]);
  }
  return out;
}

void SchemaParser::Run(const toml::table& root_table) {
  TableReader root(sink_, &root_table, "", 1);
  if (auto v = root.Integer("schema", 1, 1000)) {
    if (*v != kSchemaVersion) {
      root.Error("schema", "unsupported schema version " + std::to_string(*v) +
                               " (this relief reads " +
                               std::to_string(kSchemaVersion) + ")");
    }
  }
  TableReader experiment = Required(root, "experiment");
  ReadExperiment(experiment);
  TableReader design = Required(root, "design");
  ReadDesign(design);
  TableReader presentation = root.Table("presentation");
  ReadPresentation(presentation);
  TableReader test = root.Table("test");
  TableReader reference = root.Table("reference");
  TableReader paired = root.Table("paired");
  TableReader staircase = root.Table("staircase");
  if (type_ == DesignType::kPaired) {
    root.Forbid("test", "paired designs list their items in [paired]");
    root.Forbid("reference", "paired designs list their items in [paired]");
    if (!root.Has("paired")) root.Missing("paired");
    ReadPaired(paired);
  } else if (type_) {
    root.Forbid("paired", "only used by paired designs");
    ReadTest(test);
    ReadReference(reference);
  }
  if (type_ == DesignType::kStaircase) {
    if (!root.Has("staircase")) root.Missing("staircase");
    ReadStaircase(staircase);
  } else if (type_) {
    root.Forbid("staircase", "only used by staircase designs");
  }
  TableReader factors = Required(root, "factors");
  ReadFactors(factors);
  TableReader display = root.Table("display");
  ReadDisplay(display);
  TableReader stimulus = root.Table("stimulus");
  ReadStimulus(stimulus);
  TableReader timing = root.Table("timing");
  ReadTiming(timing);
  TableReader response = root.Table("response");
  ReadResponse(response);
  TableReader practice = root.Table("practice");
  ReadPractice(practice);
  TableReader breaks = root.Table("breaks");
  ReadBreaks(breaks);
  TableReader instructions = root.Table("instructions");
  ReadInstructions(instructions);
  CheckTotals(design);
  root.Finish();
}

TableReader SchemaParser::Required(TableReader& root, const std::string& key) {
  TableReader table = root.Table(key);
  if (!table.present() && !root.Has(key)) root.Missing(key);
  return table;
}

void SchemaParser::ReadExperiment(TableReader& t) {
  if (auto v = t.String("task")) {
    if (!IsAlphanumeric(*v) || v->size() > 64) {
      t.Error("task",
              "must be 1 to 64 letters or digits (a BIDS label), "
              "got " +
                  Quote(*v));
    } else {
      p_->experiment.task = *v;
    }
  } else if (t.present() && !t.Has("task")) {
    t.Missing("task");
  }
  if (auto v = t.String("description")) p_->experiment.description = *v;
  if (auto v = t.Integer("seed", 0, kMaxSeed)) {
    p_->experiment.seed = static_cast<uint64_t>(*v);
  } else if (t.present() && !t.Has("seed")) {
    t.Missing("seed");
  }
  if (auto v = t.String("question")) {
    if (v->empty()) {
      t.Error("question", "must not be empty");
    } else {
      p_->experiment.question = *v;
    }
  }
  t.Finish();
}

void SchemaParser::ReadDesign(TableReader& t) {
  if (auto v = t.String("type")) {
    if (*v == "constant") {
      type_ = DesignType::kConstant;
    } else if (*v == "paired") {
      type_ = DesignType::kPaired;
    } else if (*v == "staircase") {
      type_ = DesignType::kStaircase;
    } else {
      t.Error("type",
              "must be 'constant', 'paired' or 'staircase', got " + Quote(*v));
    }
  } else if (t.present() && !t.Has("type")) {
    t.Missing("type");
  }
  if (type_) p_->design = *type_;
  if (type_ == DesignType::kStaircase) {
    t.Forbid("repetitions",
             "staircase designs run staircase.max_trials per staircase");
  } else {
    if (auto v = t.Integer("repetitions", 1, 10000)) {
      p_->repetitions = static_cast<int>(*v);
    } else if (t.present() && !t.Has("repetitions") && type_) {
      t.Missing("repetitions");
    }
  }
  if (auto v = t.Integer("blocks", 1, 1000)) p_->blocks = static_cast<int>(*v);
  if (t.Has("guess_rate")) {
    if (auto v = t.Number("guess_rate", Range{0, 1, false, true})) {
      guess_rate_ = *v;
    }
  }
  t.Finish();
}

void SchemaParser::ReadPresentation(TableReader& t) {
  if (auto v = t.String("layout")) {
    if (*v == "side_by_side") {
      p_->layout = Layout::kSideBySide;
    } else if (*v == "sequential") {
      p_->layout = Layout::kSequential;
    } else {
      t.Error("layout",
              "must be 'side_by_side' or 'sequential', got " + Quote(*v));
    }
  }
  t.Finish();
}

void SchemaParser::ReadBreaks(TableReader& t) {
  if (auto v = t.Integer("every_trials", 0, 100000)) {
    p_->break_every = static_cast<int>(*v);
  }
  t.Finish();
}

void SchemaParser::CheckTotals(TableReader& design) {
  if (!type_) return;
  ResolveGuessRate(design);
  CheckPlannedTrials(design);
}

void SchemaParser::ResolveGuessRate(TableReader& design) {
  if (guess_rate_) {
    p_->guess_rate = *guess_rate_;
  } else {
    p_->guess_rate =
        (type_ == DesignType::kPaired || p_->reference_mode == Mode::kPhysical)
            ? 0.0
            : 0.5;
  }
  if (type_ == DesignType::kStaircase && method_known_ &&
      p_->staircase.method == StaircaseMethod::kQuest &&
      p_->guess_rate + p_->staircase.quest_lapse >= 1) {
    sink_->Add(design.LineOf("guess_rate"), "design.guess_rate",
               "the guess rate (" + FormatNumber(p_->guess_rate) +
                   ") plus staircase.quest.lapse (" +
                   FormatNumber(p_->staircase.quest_lapse) +
                   ") must be below 1");
  }
}

void SchemaParser::CheckPlannedTrials(TableReader& design) {
  const FactorLevels& f = p_->factors;
  size_t combos = std::max<size_t>(1, f.theta_deg.size()) *
                  std::max<size_t>(1, f.phi_deg.size()) *
                  std::max<size_t>(1, f.object.size()) *
                  std::max<size_t>(1, f.texture.size());
  size_t per_condition = 0;
  if (type_ == DesignType::kStaircase) {
    combos *= std::max<size_t>(1, p_->staircase.start.size());
    per_condition = static_cast<size_t>(p_->staircase.max_trials);
    if (p_->staircase.max_trials % p_->blocks != 0) {
      sink_->Add(design.LineOf("blocks"), "design.blocks",
                 "staircase.max_trials (" +
                     std::to_string(p_->staircase.max_trials) +
                     ") must be a multiple of design.blocks (" +
                     std::to_string(p_->blocks) + ")");
    }
  } else {
    if (type_ == DesignType::kPaired) {
      // Pairs with a 2.5d item are crossed with the s levels.
      const std::vector<Mode>& m = p_->paired_modes;
      size_t pairs = 0;
      for (size_t i = 0; i < m.size(); ++i) {
        for (size_t j = i + 1; j < m.size(); ++j) {
          const bool has_2_5d = m[i] == Mode::k25D || m[j] == Mode::k25D;
          pairs += has_2_5d ? std::max<size_t>(1, f.s.size()) : 1;
        }
      }
      combos *= pairs;
    } else {
      combos *= std::max<size_t>(1, f.s.size());
    }
    per_condition = static_cast<size_t>(p_->repetitions);
    if (p_->repetitions % p_->blocks != 0) {
      sink_->Add(design.LineOf("blocks"), "design.blocks",
                 "design.repetitions (" + std::to_string(p_->repetitions) +
                     ") must be a multiple of design.blocks (" +
                     std::to_string(p_->blocks) + ")");
    }
  }
  if (combos > kMaxTrials ||
      combos * per_condition + p_->practice.trials > kMaxTrials) {
    sink_->Add(
        design.LineOf(type_ == DesignType::kStaircase ? "type" : "repetitions"),
        type_ == DesignType::kStaircase ? "design.type" : "design.repetitions",
        "the protocol plans " + std::to_string(combos * per_condition) +
            " trials; at most " + std::to_string(kMaxTrials) + " are allowed");
  }
}

}  // namespace relief::protocols::internal
