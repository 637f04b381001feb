#include "relief/protocols/stimulus_export.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <unordered_map>
#include <utility>

#include "relief/base/file.h"
#include "relief/base/format.h"
#include "relief/protocols/stimulus_manifest.h"
#include "relief/protocols/trial_list.h"

namespace relief::protocols {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

// One row of an export: a trial (or a condition at one placement) and the
// files of its two intervals.
struct Row {
  int trial = 0;  // per trial: the trial-list slot; 0 otherwise
  int block = 0;
  bool practice = false;
  const Condition* condition = nullptr;
  std::optional<double> s;            // the log's s column
  std::optional<double> reference_s;  // the log's reference_s column
  int test_interval = 0;              // 0: image 1 (left, first)
  std::string test_image, reference_image;
  std::string test_hash, reference_hash;
  Offset test_offset, reference_offset;
};

using ItemIndex = std::unordered_map<std::string, const StimulusItem*>;

// The rows' source: what a row needs besides its trial.
struct Context {
  const Protocol& protocol;
  const std::vector<Condition>& conditions;  // outlive the rows
  const ItemIndex& items;
  const ExportOptions& options;
};

Result<Row> MakeRow(const Context& x, const Condition& c,
                    std::optional<double> level, int test_interval,
                    const Offset& test_offset, const Offset& reference_offset) {
  Row row;
  row.condition = &c;
  const IntervalLevels levels = LevelsOfTrial(x.protocol, c, level);
  row.s = levels.test_s;
  row.reference_s = levels.reference_s;
  row.test_interval = test_interval;
  row.test_offset = test_offset;
  row.reference_offset = reference_offset;
  const StimulusSpec specs[2] = {
      MakeStimulusSpec(x.protocol, c, c.test_mode, levels.test_s.value_or(0),
                       test_offset),
      MakeStimulusSpec(x.protocol, c, c.reference_mode,
                       levels.reference_s.value_or(0), reference_offset)};
  std::string* files[2] = {&row.test_image, &row.reference_image};
  std::string* hashes[2] = {&row.test_hash, &row.reference_hash};
  for (int i = 0; i < 2; ++i) {
    const std::string hash = specs[i].ContentHash();
    const auto it = x.items.find(hash);
    if (it == x.items.end()) {
      return Status::Internal("condition " + std::to_string(c.index) +
                              ": stimulus " + hash +
                              " is not in the generated set");
    }
    *hashes[i] = hash;
    *files[i] = x.options.path_prefix +
                StimulusFileName(*it->second, x.options.image_extension);
  }
  return row;
}

// The s levels practice trials of condition `c` take, as ProtocolStimuli
// generates them.
std::vector<std::optional<double>> PracticeLevels(const Protocol& p,
                                                  const Condition& c) {
  const bool uses_s =
      p.design == DesignType::kStaircase ||
      (p.design == DesignType::kConstant && !p.factors.s.empty());
  std::vector<std::optional<double>> out;
  if (uses_s && !p.practice.s.empty()) {
    for (double s : p.practice.s) out.emplace_back(s);
  } else {
    out.push_back(c.s);
  }
  return out;
}

// Rows per condition (and level) and placement; `practice` for the
// practice trials' levels.
Result<std::vector<Row>> ConditionRows(const Context& x, bool practice) {
  const Protocol& p = x.protocol;
  std::vector<Row> rows;
  const std::vector<double> candidates =
      StaircaseCandidateLevels(p, x.options.staircase_levels);
  for (const Condition& c : x.conditions) {
    std::vector<std::optional<double>> levels;
    if (practice) {
      levels = PracticeLevels(p, c);
    } else if (p.design == DesignType::kStaircase) {
      for (double v : candidates) levels.emplace_back(v);
    } else {
      levels.push_back(c.s);
    }
    for (const std::optional<double>& level : levels) {
      for (int interval = 0; interval < 2; ++interval) {
        RELIEF_ASSIGN_OR_RETURN(Row row,
                                MakeRow(x, c, level, interval, {}, {}));
        row.practice = practice;
        rows.push_back(std::move(row));
      }
    }
  }
  return rows;
}

// The rows of one observer's session, in trial-list order.
Result<std::vector<Row>> TrialRows(const Context& x) {
  const Protocol& p = x.protocol;
  RELIEF_RETURN_IF_ERROR(CheckExportable(p, x.options));
  std::vector<Row> rows;
  const TrialList list = GenerateTrialList(
      p, SessionSeed(p.experiment.seed, x.options.observer, x.options.session));
  for (const PlannedTrial& t : list.trials) {
    const Condition& c = x.conditions[static_cast<size_t>(t.condition - 1)];
    RELIEF_ASSIGN_OR_RETURN(
        Row row,
        MakeRow(x, c, t.s, t.test_interval, t.test_offset, t.reference_offset));
    row.trial = t.slot;
    row.block = t.block;
    row.practice = t.practice;
    rows.push_back(std::move(row));
  }
  return rows;
}

std::string Side(const Protocol& p, int interval) {
  if (p.layout == Layout::kSequential)
    return interval == 0 ? "first" : "second";
  return interval == 0 ? "left" : "right";
}

// A row's values by column (strings, numbers or null).
Json RowJson(const Context& x, ExportFormat format, const Row& r,
             bool per_trial) {
  const Protocol& p = x.protocol;
  const Condition& c = *r.condition;
  auto number = [](const std::optional<double>& v) {
    return v ? Json(*v) : Json(nullptr);
  };
  const std::string key_1 = PresenterKeyName(format, p.response.keys[0]);
  const std::string key_2 = PresenterKeyName(format, p.response.keys[1]);
  Json j = Json::object();
  if (per_trial) {
    j["trial"] = r.trial;
    j["block"] = r.block;
    j["practice"] = r.practice ? 1 : 0;
  }
  j["condition"] = c.index;
  j["test_mode"] = std::string(ModeName(c.test_mode));
  j["reference_mode"] = std::string(ModeName(c.reference_mode));
  j["s"] = number(r.s);
  j["reference_s"] = number(r.reference_s);
  j["theta_deg"] = c.theta_deg;
  j["phi_deg"] = c.phi_deg;
  j["object_name"] = c.object;
  j["texture"] = c.texture;
  j["test_side"] = Side(p, r.test_interval);
  j["image_1"] = r.test_interval == 0 ? r.test_image : r.reference_image;
  j["image_2"] = r.test_interval == 0 ? r.reference_image : r.test_image;
  j["test_image"] = r.test_image;
  j["reference_image"] = r.reference_image;
  j["key_1"] = key_1;
  j["key_2"] = key_2;
  j["test_key"] = r.test_interval == 0 ? key_1 : key_2;
  j["test_hash"] = r.test_hash;
  j["reference_hash"] = r.reference_hash;
  j["test_offset_x"] = r.test_offset.x;
  j["test_offset_y"] = r.test_offset.y;
  j["reference_offset_x"] = r.reference_offset.x;
  j["reference_offset_y"] = r.reference_offset.y;
  return j;
}

// RFC 4180: fields with a comma, quote or line break are quoted, quotes
// doubled.
std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string out = "\"";
  for (char ch : text) {
    if (ch == '"') out += '"';
    out += ch;
  }
  out += '"';
  return out;
}

std::string Csv(const Context& x, const std::vector<Row>& rows,
                bool per_trial) {
  const std::vector<std::string> columns = ExportColumns(per_trial);
  std::string out;
  for (size_t i = 0; i < columns.size(); ++i) {
    if (i > 0) out += ',';
    out += columns[i];
  }
  out += '\n';
  for (const Row& r : rows) {
    const Json j = RowJson(x, ExportFormat::kPsychoPy, r, per_trial);
    for (size_t i = 0; i < columns.size(); ++i) {
      if (i > 0) out += ',';
      const Json& v = j[columns[i]];
      // Missing values are empty cells (PsychoPy reads them as None).
      if (v.is_string()) {
        out += CsvField(v.get<std::string>());
      } else if (v.is_number_float()) {
        out += FormatNumber(v.get<double>());
      } else if (v.is_number()) {
        out += std::to_string(v.get<long long>());
      }
    }
    out += '\n';
  }
  return out;
}

double Milliseconds(const Duration& d, double refresh_hz) {
  return d.unit == Duration::Unit::kMilliseconds ? d.value
                                                 : d.value * 1000 / refresh_hz;
}

// The PNG tag that declares `encoding`.
std::string EncodingTag(const stimuli::ImageEncoding& encoding) {
  using Kind = stimuli::ImageEncoding::Kind;
  switch (encoding.kind()) {
    case Kind::kNone:
      return "none";
    case Kind::kLinear:
      return "gAMA 1.0";
    case Kind::kGamma:
      return "gAMA 1/" + FormatShortest(encoding.gamma());
    case Kind::kSrgb:
      return "sRGB";
    case Kind::kCalibration:
      return "iCCP";
  }
  return "none";
}

Json Timeline(const Context& x, const std::vector<Row>& trials,
              const std::vector<Row>& practice, bool per_trial) {
  const Protocol& p = x.protocol;
  const double hz = p.display.refresh_hz;
  Json j = Json::object();
  j["generator"] = {
      {"software", "Relief"},
      {"version", x.options.software_version},
      {"protocol", fs::path(p.file).filename().string()},
      {"protocol_sha256", p.sha256},
      {"task", p.experiment.task},
      {"rows", per_trial
                   ? "one per trial of sub-" + x.options.observer + " ses-" +
                         std::to_string(x.options.session)
                   : std::string("one per condition and test placement")}};
  const stimuli::ImageEncoding& encoding = x.options.encoding;
  j["image_encoding"] = {
      {"values", encoding.is_none() ? "linear" : encoding.Name()},
      {"tag", EncodingTag(encoding)},
      {"description", encoding.Description() + " (docs/INTEROP.md)."}};
  j["design"] = std::string(DesignName(p.design));
  j["layout"] = std::string(LayoutName(p.layout));
  j["question"] = p.experiment.question;
  j["instructions"] = p.instructions.text;
  j["keys"] = Json::array(
      {PresenterKeyName(ExportFormat::kJsPsych, p.response.keys[0]),
       PresenterKeyName(ExportFormat::kJsPsych, p.response.keys[1])});
  const TimingSettings& t = p.timing;
  j["timing"] = {
      {"fixation_ms", Milliseconds(t.fixation, hz)},
      {"stimulus_ms",
       t.stimulus ? Json(Milliseconds(*t.stimulus, hz)) : Json(nullptr)},
      {"isi_ms", p.layout == Layout::kSequential ? Json(Milliseconds(t.isi, hz))
                                                 : Json(nullptr)},
      {"iti_ms", Milliseconds(t.iti, hz)},
      {"response_timeout_ms", t.response_timeout
                                  ? Json(Milliseconds(*t.response_timeout, hz))
                                  : Json(nullptr)}};
  j["image_size_px"] = {p.stimulus.width_px, p.stimulus.height_px};
  j["gap_px"] = p.stimulus.gap_px;
  j["background"] = p.display.background;
  j["condition_repetitions"] =
      p.design == DesignType::kStaircase ? Json(nullptr) : Json(p.repetitions);
  j["practice_trials"] = p.practice.trials;
  Json preload = Json::array();
  std::unordered_map<std::string, bool> seen;
  for (const std::vector<Row>* rows : {&trials, &practice}) {
    for (const Row& r : *rows) {
      for (const std::string* f : {&r.test_image, &r.reference_image}) {
        if (seen.emplace(*f, true).second) preload.push_back(*f);
      }
    }
  }
  j["preload"] = std::move(preload);
  Json rows = Json::array();
  for (const Row& r : trials) {
    rows.push_back(RowJson(x, ExportFormat::kJsPsych, r, per_trial));
  }
  j["trials"] = std::move(rows);
  if (!per_trial) {
    Json practice_rows = Json::array();
    for (const Row& r : practice) {
      practice_rows.push_back(RowJson(x, ExportFormat::kJsPsych, r, false));
    }
    j["practice"] = std::move(practice_rows);
  }
  return j;
}

}  // namespace

std::string_view ExportFormatName(ExportFormat format) {
  return format == ExportFormat::kPsychoPy ? "psychopy" : "jspsych";
}

std::optional<ExportFormat> ParseExportFormat(std::string_view name) {
  if (name == "psychopy") return ExportFormat::kPsychoPy;
  if (name == "jspsych") return ExportFormat::kJsPsych;
  return std::nullopt;
}

std::vector<std::string> ExportColumns(bool per_trial) {
  std::vector<std::string> columns;
  if (per_trial) columns = {"trial", "block", "practice"};
  for (const char* name : {"condition",
                           "test_mode",
                           "reference_mode",
                           "s",
                           "reference_s",
                           "theta_deg",
                           "phi_deg",
                           "object_name",
                           "texture",
                           "test_side",
                           "image_1",
                           "image_2",
                           "test_image",
                           "reference_image",
                           "key_1",
                           "key_2",
                           "test_key",
                           "test_hash",
                           "reference_hash",
                           "test_offset_x",
                           "test_offset_y",
                           "reference_offset_x",
                           "reference_offset_y"}) {
    columns.emplace_back(name);
  }
  return columns;
}

std::string PresenterKeyName(ExportFormat format, const std::string& key) {
  const bool keypad = key.rfind("kp_", 0) == 0 && key.size() == 4;
  if (format == ExportFormat::kPsychoPy) {
    if (keypad) return "num_" + key.substr(3);
    static const std::unordered_map<std::string, std::string> kNames = {
        {"enter", "return"},
        {"kp_enter", "num_enter"},
        {"left_shift", "lshift"},
        {"right_shift", "rshift"}};
    const auto it = kNames.find(key);
    return it == kNames.end() ? key : it->second;
  }
  if (keypad) return key.substr(3);
  static const std::unordered_map<std::string, std::string> kNames = {
      {"left", "arrowleft"},   {"right", "arrowright"}, {"up", "arrowup"},
      {"down", "arrowdown"},   {"space", " "},          {"kp_enter", "enter"},
      {"comma", ","},          {"period", "."},         {"slash", "/"},
      {"semicolon", ";"},      {"minus", "-"},          {"equal", "="},
      {"left_shift", "shift"}, {"right_shift", "shift"}};
  const auto it = kNames.find(key);
  return it == kNames.end() ? key : it->second;
}

Status CheckExportable(const Protocol& protocol, const ExportOptions& options) {
  if (!options.observer.empty() && protocol.design == DesignType::kStaircase) {
    return Status::InvalidInput(
        "--export with --observer: " + protocol.file +
        " is a staircase design, whose levels are decided at run time, so "
        "its trials have no fixed images; export without --observer (one "
        "row per condition, level and placement)");
  }
  return Status::Ok();
}

Result<std::vector<std::string>> ExportStimulusSet(
    const Protocol& protocol, const std::vector<StimulusItem>& items,
    ExportFormat format, const ExportOptions& options) {
  ItemIndex index;
  for (const StimulusItem& item : items) index.emplace(item.hash, &item);
  const std::vector<Condition> conditions = Conditions(protocol);
  const Context x{protocol, conditions, index, options};
  const bool per_trial = !options.observer.empty();
  std::vector<Row> trials, practice;
  if (per_trial) {
    RELIEF_ASSIGN_OR_RETURN(trials, TrialRows(x));
  } else {
    RELIEF_ASSIGN_OR_RETURN(trials, ConditionRows(x, false));
    if (protocol.practice.trials > 0) {
      RELIEF_ASSIGN_OR_RETURN(practice, ConditionRows(x, true));
    }
  }
  const std::string stem = per_trial ? "sub-" + options.observer + "_ses-" +
                                           std::to_string(options.session)
                                     : "";
  std::vector<std::pair<std::string, std::string>> files;
  if (format == ExportFormat::kPsychoPy) {
    files.emplace_back(
        per_trial ? "psychopy-" + stem + ".csv" : "psychopy-conditions.csv",
        Csv(x, trials, per_trial));
    if (!practice.empty()) {
      files.emplace_back("psychopy-practice.csv", Csv(x, practice, false));
    }
  } else {
    const std::string name = per_trial ? "jspsych-" + stem : "jspsych-timeline";
    const std::string json = Timeline(x, trials, practice, per_trial).dump(2);
    files.emplace_back(name + ".json", json + "\n");
    files.emplace_back(name + ".js",
                       "// Written by relief stimuli --export "
                       "jspsych: the timeline of " +
                           name + ".json.\nconst reliefTimeline = " + json +
                           ";\n");
  }
  std::vector<std::string> written;
  for (const auto& [name, content] : files) {
    const std::string path = options.out_dir + "/" + name;
    RELIEF_RETURN_IF_ERROR(WriteFileAtomic(path, content));
    written.push_back(path);
  }
  return written;
}

}  // namespace relief::protocols
