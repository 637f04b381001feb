#include "relief/protocols/protocol.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "internal/schema_reader.h"
#include "internal/sha256.h"
#include "relief/analysis/psychometric_function.h"
#include "relief/base/file.h"
#include "relief/base/format.h"
#include "relief/base/text.h"
#include "relief/stimuli/mesh.h"
#include "relief/stimuli/texture.h"

namespace relief::protocols {

using stimuli::Fiducial;
using stimuli::Mode;
using stimuli::ParseMode;
using stimuli::Profile;

using internal::DiagnosticSink;
using internal::Range;
using internal::TableReader;
using ::relief::FormatNumber;

namespace {

constexpr int64_t kMaxSeed = INT64_MAX;
constexpr size_t kMaxTrials = 100000;

std::string Quote(const std::string& s) { return "'" + s + "'"; }

std::string JoinQuoted(const std::vector<std::string>& items) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += ", ";
    out += Quote(items[i]);
  }
  return out;
}

bool IsAlphanumeric(const std::string& s) {
  if (s.empty()) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
           (c >= '0' && c <= '9');
  });
}

bool EndsWithObj(const std::string& s) {
  if (s.size() < 4) return false;
  std::string tail = s.substr(s.size() - 4);
  std::transform(tail.begin(), tail.end(), tail.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return tail == ".obj";
}

// The validator: one pass over the document, filling the protocol.
class SchemaParser {
 public:
  SchemaParser(DiagnosticSink* sink, Protocol* protocol,
               const LoadOptions& options)
      : sink_(sink), p_(protocol), options_(options) {}

  void Run(const toml::table& root_table) {
    TableReader root(sink_, &root_table, "", 1);
    if (auto v = root.Integer("schema", 1, 1000)) {
      if (*v != kSchemaVersion) {
        root.Error("schema", "unsupported schema version " +
                                 std::to_string(*v) + " (this relief reads " +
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
    if (auto v = breaks.Integer("every_trials", 0, 100000)) {
      p_->break_every = static_cast<int>(*v);
    }
    breaks.Finish();
    TableReader instructions = root.Table("instructions");
    ReadInstructions(instructions);
    CheckTotals(design);
    root.Finish();
  }

 private:
  TableReader Required(TableReader& root, const std::string& key) {
    TableReader table = root.Table(key);
    if (!table.present() && !root.Has(key)) root.Missing(key);
    return table;
  }

  void ReadExperiment(TableReader& t) {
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

  void ReadDesign(TableReader& t) {
    if (auto v = t.String("type")) {
      if (*v == "constant") {
        type_ = DesignType::kConstant;
      } else if (*v == "paired") {
        type_ = DesignType::kPaired;
      } else if (*v == "staircase") {
        type_ = DesignType::kStaircase;
      } else {
        t.Error("type", "must be 'constant', 'paired' or 'staircase', got " +
                            Quote(*v));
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
    if (auto v = t.Integer("blocks", 1, 1000))
      p_->blocks = static_cast<int>(*v);
    if (t.Has("guess_rate")) {
      if (auto v = t.Number("guess_rate", Range{0, 1, false, true})) {
        guess_rate_ = *v;
      }
    }
    t.Finish();
  }

  void ReadPresentation(TableReader& t) {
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

  std::optional<Mode> ReadMode(TableReader& t, const std::string& key,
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

  void ReadTest(TableReader& t) {
    if (auto m = ReadMode(t, "mode", false)) p_->test_mode = *m;
    if (type_ == DesignType::kStaircase && p_->test_mode != Mode::k25D) {
      t.Error("mode",
              "staircase designs adapt s, so the test mode must be "
              "'2.5d'");
    }
    t.Finish();
  }

  void ReadReference(TableReader& t) {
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

  void ReadPhysicalSurface(TableReader& t) {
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

  void ReadPaired(TableReader& t) {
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

  void ReadStaircase(TableReader& t) {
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
                  ") must be below staircase.max (" + FormatNumber(sc.max) +
                  ")");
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

  void ReadUpDown(TableReader& t) {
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
        t.Error("step_type",
                "must be 'linear', 'log' or 'db', got " + Quote(*v));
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

  void ReadQuest(TableReader& t) {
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

  void CheckAsset(TableReader& t, const std::string& element_key, int line,
                  const std::string& name, bool is_mesh) {
    const std::string key = t.KeyPath(element_key);
    if (name.empty()) {
      sink_->Add(line, key, "must not be empty");
      return;
    }
    if (!is_mesh && name.rfind("builtin:", 0) == 0) {
      std::vector<std::string> known;
      for (const std::string& n : stimuli::BuiltinTextureNames()) {
        known.push_back("builtin:" + n);
      }
      if (std::find(known.begin(), known.end(), name) == known.end()) {
        sink_->Add(line, key,
                   "unknown built-in texture " + Quote(name) +
                       " (built in: " + JoinQuoted(known) + ")");
      }
      return;
    }
    if (is_mesh) {
      const auto& known = BuiltinObjects();
      if (std::find(known.begin(), known.end(), name) != known.end()) return;
      if (!EndsWithObj(name)) {
        sink_->Add(line, key,
                   "unknown object " + Quote(name) + " (" + JoinQuoted(known) +
                       ", or the path of an .obj mesh)");
        return;
      }
    }
    namespace fs = std::filesystem;
    fs::path path(name);
    if (path.is_relative()) path = fs::path(p_->directory) / path;
    const std::string absolute = path.lexically_normal().string();
    if (!options_.require_assets) return;
    std::error_code ec;
    const fs::file_status status = fs::status(path, ec);
    if (ec || !fs::exists(status)) {
      sink_->Add(line, key,
                 std::string(is_mesh ? "mesh" : "texture") +
                     " file not found: " + absolute);
      return;
    }
    if (!fs::is_regular_file(status)) {
      sink_->Add(line, key, "not a regular file: " + absolute);
      return;
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      sink_->Add(line, key, "cannot read " + absolute);
      return;
    }
    if (is_mesh) {
      // Read now, within the mesh reader's limits (cached for the render):
      // a run must not find out at its first trial.
      std::string why;
      if (!stimuli::LoadObjMesh(absolute, &why)) {
        sink_->Add(line, key, why);
        return;
      }
    }
    if (options_.check_asset) {
      const std::string problem = options_.check_asset(absolute, is_mesh);
      if (!problem.empty()) sink_->Add(line, key, problem);
    }
  }

  void CheckAssets(TableReader& t, const std::string& key,
                   const std::vector<std::string>& names, bool is_mesh) {
    const toml::node* node = t.Node(key);
    for (size_t i = 0; i < names.size(); ++i) {
      int line = t.LineOf(key);
      std::string element_key = key;
      if (const auto* array = node->as_array()) {
        line = internal::LineOf(*array->get(i));
        element_key = key + "[" + std::to_string(i) + "]";
      }
      CheckAsset(t, element_key, line, names[i], is_mesh);
    }
  }

  bool UsesFactorS() const {
    if (type_ == DesignType::kConstant) return p_->test_mode == Mode::k25D;
    if (type_ == DesignType::kPaired) {
      return std::find(p_->paired_modes.begin(), p_->paired_modes.end(),
                       Mode::k25D) != p_->paired_modes.end();
    }
    return false;
  }

  bool UsesPhysical() const {
    if (type_ == DesignType::kPaired) {
      return std::find(p_->paired_modes.begin(), p_->paired_modes.end(),
                       Mode::kPhysical) != p_->paired_modes.end();
    }
    return p_->reference_mode == Mode::kPhysical;
  }

  void ReadFactors(TableReader& t) {
    FactorLevels& f = p_->factors;
    if (type_ == DesignType::kPaired && p_->paired_modes.empty()) {
      t.Accept("s");  // [paired] was invalid; s cannot be judged
    } else if (type_ == DesignType::kStaircase) {
      t.Forbid("s", "staircase designs set s adaptively (staircase.start)");
    } else if (type_ && !UsesFactorS()) {
      t.Forbid("s", "no interval of this design is rendered in '2.5d'");
    } else if (type_) {
      if (auto v = t.NumberList("s", Range{0, 1}, true, 1, 1000, true)) {
        f.s = *v;
      } else if (t.present() && !t.Has("s")) {
        t.Missing("s");
      }
    } else {
      t.Accept("s");
    }
    if (auto v = t.NumberList("theta_deg", Range{0, 90}, true, 1, 1000, true)) {
      f.theta_deg = *v;
    } else if (t.present() && !t.Has("theta_deg")) {
      t.Missing("theta_deg");
    }
    f.phi_deg = {0};
    if (auto v =
            t.NumberList("phi_deg", Range{-360, 360}, true, 1, 1000, true)) {
      f.phi_deg = *v;
    }
    if (auto v = t.StringList("object", true, 1, 100, true)) {
      f.object = *v;
      CheckAssets(t, "object", f.object, true);
      if (UsesPhysical()) {
        for (const std::string& o : f.object) {
          if (o != "plane") {
            t.Error("object",
                    "the physical reference is rendered on planes "
                    "only (SPEC §3), got " +
                        Quote(o));
            break;
          }
        }
      }
    } else if (t.present() && !t.Has("object")) {
      t.Missing("object");
    }
    if (auto v = t.StringList("texture", true, 1, 100, true)) {
      f.texture = *v;
      CheckAssets(t, "texture", f.texture, false);
    } else if (t.present() && !t.Has("texture")) {
      t.Missing("texture");
    }
    t.Finish();
  }

  void ReadDisplay(TableReader& t) {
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

  void ReadCalibration(TableReader& t) {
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
      const std::string key =
          t.KeyPath("calibration[" + std::to_string(i) + "]");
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

  // Reads an integer or a [width, height] pair of integers.
  std::optional<std::pair<int, int>> ReadPixelSize(TableReader& t,
                                                   const std::string& key,
                                                   int lo, int hi) {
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
    auto v = t.NumberList(
        key, Range{static_cast<double>(lo), static_cast<double>(hi)}, false, 2,
        2, false);
    if (!v) return std::nullopt;
    if ((*v)[0] != std::floor((*v)[0]) || (*v)[1] != std::floor((*v)[1])) {
      t.Error(key, "expected whole pixels");
      return std::nullopt;
    }
    return std::make_pair(static_cast<int>((*v)[0]), static_cast<int>((*v)[1]));
  }

  std::optional<std::pair<double, double>> ReadDegreeSize(
      TableReader& t, const std::string& key, const Range& range) {
    const toml::node* node = t.Node(key);
    if (node == nullptr) return std::nullopt;
    auto v = t.NumberList(key, range, true, 1, 2, false);
    if (!v) return std::nullopt;
    if (v->size() == 1) return std::make_pair((*v)[0], (*v)[0]);
    return std::make_pair((*v)[0], (*v)[1]);
  }

  bool HasVisualAngleGeometry() const {
    const DisplaySettings& d = p_->display;
    return d.viewing_distance_cm && d.screen_width_cm && d.screen_width_px;
  }

  void ReadStimulus(TableReader& t) {
    StimulusSettings& s = p_->stimulus;
    const DisplaySettings& d = p_->display;
    const std::string geometry_needed =
        "needs display.viewing_distance_cm, display.screen_width_cm and "
        "display.screen_width_px";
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
        t.Error("size_deg", geometry_needed);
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
    if (p_->layout == Layout::kSideBySide) {
      if (t.Has("gap_px") && t.Has("gap_deg")) {
        t.Error("gap_deg",
                "give stimulus.gap_px or stimulus.gap_deg, not "
                "both");
      }
      if (auto v = t.Integer("gap_px", 0, 8192))
        s.gap_px = static_cast<int>(*v);
      if (auto v = t.Number("gap_deg", Range{0, 120})) {
        if (!HasVisualAngleGeometry()) {
          t.Error("gap_deg", geometry_needed);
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
    t.Finish();
  }

  std::optional<Duration> ReadDuration(TableReader& t, const std::string& name,
                                       bool positive) {
    const std::string ms = name + "_ms";
    const std::string frames = name + "_frames";
    if (t.Has(ms) && t.Has(frames)) {
      t.Error(frames,
              "give timing." + ms + " or timing." + frames + ", not both");
    }
    std::optional<Duration> out;
    if (auto v = t.Number(ms, Range{0, 600000, positive, false})) {
      out = Duration{Duration::Unit::kMilliseconds, *v};
    }
    if (auto v = t.Integer(frames, positive ? 1 : 0, 100000)) {
      out = Duration{Duration::Unit::kFrames, static_cast<double>(*v)};
    }
    return out;
  }

  void ReadTiming(TableReader& t) {
    TimingSettings& tm = p_->timing;
    if (auto v = ReadDuration(t, "fixation", false)) tm.fixation = *v;
    tm.stimulus = ReadDuration(t, "stimulus", true);
    if (p_->layout == Layout::kSequential) {
      if (auto v = ReadDuration(t, "isi", false)) tm.isi = *v;
      if (!tm.stimulus && !t.Has("stimulus_ms") && !t.Has("stimulus_frames")) {
        sink_->Add(t.line(), "timing.stimulus_ms",
                   "sequential presentation needs a stimulus duration "
                   "(timing.stimulus_ms or timing.stimulus_frames): the first "
                   "interval cannot last until the response");
      }
    } else {
      t.Forbid("isi_ms", "only used by sequential presentation");
      t.Forbid("isi_frames", "only used by sequential presentation");
    }
    if (auto v = ReadDuration(t, "iti", false)) tm.iti = *v;
    tm.response_timeout = ReadDuration(t, "response_timeout", true);
    t.Finish();
  }

  std::optional<std::string> ReadKeyName(TableReader& t, const std::string& key,
                                         const std::string& name, int line) {
    const auto& known = KeyNames();
    if (std::find(known.begin(), known.end(), name) == known.end()) {
      sink_->Add(line, t.KeyPath(key),
                 "unknown key name " + Quote(name) +
                     " (letters a-z, digits 0-9, kp_0-kp_9, left, right, up, "
                     "down, space, enter, ...; see protocols/README.md)");
      return std::nullopt;
    }
    return name;
  }

  void ReadResponse(TableReader& t) {
    ResponseSettings& r = p_->response;
    if (p_->layout == Layout::kSequential) r.keys = {"1", "2"};
    if (auto v = t.StringList("keys", false, 2, 2, true)) {
      const toml::node* node = t.Node("keys");
      bool ok = true;
      for (size_t i = 0; i < 2; ++i) {
        const std::string element = "keys[" + std::to_string(i) + "]";
        if (!ReadKeyName(t, element, (*v)[i],
                         internal::LineOf(*node->as_array()->get(i)))) {
          ok = false;
        }
      }
      if (ok) r.keys = *v;
    }
    if (auto v = t.String("pause_key")) {
      if (ReadKeyName(t, "pause_key", *v, t.LineOf("pause_key"))) {
        r.pause_key = *v;
      }
    }
    if (std::find(r.keys.begin(), r.keys.end(), r.pause_key) != r.keys.end()) {
      t.Error(
          t.Has("pause_key") ? "pause_key" : "keys",
          "the pause key " + Quote(r.pause_key) + " is also a response key");
    }
    t.Finish();
  }

  void ReadPractice(TableReader& t) {
    PracticeSettings& pr = p_->practice;
    if (auto v = t.Integer("trials", 0, 1000)) pr.trials = static_cast<int>(*v);
    if (type_ == DesignType::kPaired ||
        (type_ == DesignType::kConstant && !UsesFactorS())) {
      t.Forbid("s", "practice trials of this design use its own conditions");
    } else if (type_) {
      if (auto v = t.NumberList("s", Range{0, 1}, true, 1, 100, true)) {
        pr.s = *v;
      }
    } else {
      t.Accept("s");
    }
    if (pr.s.empty()) {
      pr.s =
          type_ == DesignType::kStaircase ? p_->staircase.start : p_->factors.s;
    }
    t.Finish();
  }

  void ReadInstructions(TableReader& t) {
    InstructionSettings& in = p_->instructions;
    const bool sequential = p_->layout == Layout::kSequential;
    in.text = p_->experiment.question + " Press '" + p_->response.keys[0] +
              "' for the " + (sequential ? "first" : "left") + " one and '" +
              p_->response.keys[1] + "' for the " +
              (sequential ? "second" : "right") + " one. Press space to begin.";
    for (auto [key, field] :
         {std::pair<const char*, std::string*>{"text", &in.text},
          {"break_text", &in.break_text},
          {"practice_end_text", &in.practice_end_text},
          {"end_text", &in.end_text}}) {
      if (auto v = t.String(key)) {
        if (v->size() > 20000) {
          t.Error(key, "longer than 20000 characters");
        } else {
          *field = *v;
        }
      }
    }
    t.Finish();
  }

  void CheckTotals(TableReader& design) {
    if (!type_) return;
    if (guess_rate_) {
      p_->guess_rate = *guess_rate_;
    } else {
      p_->guess_rate = (type_ == DesignType::kPaired ||
                        p_->reference_mode == Mode::kPhysical)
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
      sink_->Add(design.LineOf(type_ == DesignType::kStaircase ? "type"
                                                               : "repetitions"),
                 type_ == DesignType::kStaircase ? "design.type"
                                                 : "design.repetitions",
                 "the protocol plans " +
                     std::to_string(combos * per_condition) +
                     " trials; at most " + std::to_string(kMaxTrials) +
                     " are allowed");
    }
  }

  DiagnosticSink* sink_;
  Protocol* p_;
  const LoadOptions& options_;
  std::optional<DesignType> type_;
  std::optional<double> guess_rate_;
  bool method_known_ = false;
};

}  // namespace

std::string Diagnostic::ToString() const {
  if (line <= 0) return file + ": " + key + ": " + message;
  return file + ":" + std::to_string(line) + ": " + key + ": " + message;
}

std::string_view DesignName(DesignType type) {
  switch (type) {
    case DesignType::kConstant:
      return "constant";
    case DesignType::kPaired:
      return "paired";
    case DesignType::kStaircase:
      return "staircase";
  }
  return "constant";
}

std::string_view LayoutName(Layout layout) {
  return layout == Layout::kSequential ? "sequential" : "side_by_side";
}

std::string_view StepTypeName(StepType type) {
  switch (type) {
    case StepType::kLinear:
      return "linear";
    case StepType::kLog:
      return "log";
    case StepType::kDecibel:
      return "db";
  }
  return "linear";
}

std::string_view StaircaseMethodName(StaircaseMethod m) {
  return m == StaircaseMethod::kQuest ? "quest" : "updown";
}

int Duration::Frames(double refresh_hz) const {
  if (unit == Unit::kFrames) return static_cast<int>(value);
  if (value <= 0) return 0;
  const double frames = std::round(value * refresh_hz / 1000.0);
  return std::max(1, static_cast<int>(frames));
}

bool LoadOptions::IsValid(std::string* why) const {
  (void)why;
  return true;
}

const std::vector<std::string>& BuiltinObjects() {
  static const std::vector<std::string> kNames = {"plane", "cylinder", "sphere",
                                                  "torus"};
  return kNames;
}

const std::vector<std::string>& KeyNames() {
  static const std::vector<std::string> kNames = [] {
    std::vector<std::string> names;
    for (char c = 'a'; c <= 'z'; ++c) names.emplace_back(1, c);
    for (char c = '0'; c <= '9'; ++c) names.emplace_back(1, c);
    for (char c = '0'; c <= '9'; ++c) names.push_back(std::string("kp_") + c);
    for (const char* name :
         {"left", "right", "up", "down", "space", "enter", "kp_enter", "tab",
          "backspace", "escape", "comma", "period", "slash", "semicolon",
          "minus", "equal", "left_shift", "right_shift"}) {
      names.emplace_back(name);
    }
    return names;
  }();
  return kNames;
}

int PixelsForDegrees(double degrees, double viewing_distance_cm,
                     double screen_width_cm, int screen_width_px) {
  const double cm =
      2.0 * viewing_distance_cm * std::tan(degrees * M_PI / 360.0);
  const double px = cm * screen_width_px / screen_width_cm;
  if (!(px < 1e9)) return 1000000000;
  return static_cast<int>(std::lround(px));
}

LoadResult ParseProtocol(std::string_view text, const std::string& path,
                         const LoadOptions& options) {
  LoadResult result;
  DiagnosticSink sink(path, &result.diagnostics);
  Protocol protocol;
  protocol.file = path;
  protocol.text = std::string(text);
  protocol.sha256 = internal::Sha256Hex(text);
  {
    std::error_code ec;
    std::filesystem::path absolute = std::filesystem::absolute(path, ec);
    if (ec) absolute = std::filesystem::path(path);
    protocol.directory = absolute.lexically_normal().parent_path().string();
  }
  // Before the parser: it recurses once per level, so a deep enough text
  // would exhaust the stack.
  if (const auto deep = internal::FindExcessiveDepth(text)) {
    sink.Add(deep->line, "toml",
             "nests deeper than " + std::to_string(internal::kMaxTomlDepth) +
                 " levels (table-header and dotted-key parts, arrays and "
                 "inline tables together)");
    return result;
  }
  toml::table root;
#if TOML_EXCEPTIONS
  try {
    root = toml::parse(text, std::string_view(path));
  } catch (const toml::parse_error& e) {
    sink.Add(std::max(1, static_cast<int>(e.source().begin.line)), "toml",
             "syntax error: " + std::string(e.description()));
    return result;
  }
#else
  toml::parse_result parsed = toml::parse(text, std::string_view(path));
  if (!parsed) {
    const toml::parse_error& e = parsed.error();
    sink.Add(std::max(1, static_cast<int>(e.source().begin.line)), "toml",
             "syntax error: " + std::string(e.description()));
    return result;
  }
  root = std::move(parsed).table();
#endif
  SchemaParser parser(&sink, &protocol, options);
  parser.Run(root);
  std::stable_sort(
      result.diagnostics.begin(), result.diagnostics.end(),
      [](const Diagnostic& a, const Diagnostic& b) { return a.line < b.line; });
  if (sink.dropped() > 0) {
    result.diagnostics.push_back(
        {path, 0, "file",
         "and " + std::to_string(sink.dropped()) +
             " more problems (the first " +
             std::to_string(internal::kMaxDiagnostics) + " are listed)"});
  }
  if (result.diagnostics.empty()) result.protocol = std::move(protocol);
  return result;
}

LoadResult LoadProtocol(const std::string& path, const LoadOptions& options) {
  // A regular file of at most kMaxProtocolBytes: a FIFO, a device such as
  // /dev/zero or a folder is refused before anything blocks or grows.
  Result<std::string> text = ::relief::ReadFile(path, kMaxProtocolBytes);
  if (!text.ok()) {
    std::string why = text.status().message();
    for (const std::string& prefix :
         {path + ": ", "cannot read " + path + ": "}) {
      if (why.rfind(prefix, 0) == 0) why = why.substr(prefix.size());
    }
    LoadResult result;
    result.diagnostics.push_back({path, 0, "file", "cannot read: " + why});
    return result;
  }
  return ParseProtocol(*text, path, options);
}

}  // namespace relief::protocols
