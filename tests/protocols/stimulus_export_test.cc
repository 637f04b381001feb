#include "relief/protocols/stimulus_export.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>

#include "relief/base/format.h"
#include "relief/base/text.h"
#include "relief/protocols/simulate.h"
#include "relief/protocols/stimulus_manifest.h"
#include "tests/protocols/test_util.h"

namespace relief::protocols {
namespace {

namespace fs = std::filesystem;
using testing::ReadFile;
using testing::TempDir;

Protocol Load(const std::string& text,
              const std::string& path = "/tmp/small.toml") {
  LoadOptions options;
  options.require_assets = false;
  LoadResult r = ParseProtocol(text, path, options);
  for (const Diagnostic& d : r.diagnostics) ADD_FAILURE() << d.ToString();
  return r.ok() ? *r.protocol : Protocol{};
}

std::vector<StimulusItem> Items(const Protocol& p,
                                const std::string& observer = "") {
  StimulusSetOptions options;
  options.observer = observer;
  Result<std::vector<StimulusItem>> items = ProtocolStimuli(p, options);
  EXPECT_TRUE(items.ok()) << items.status().message();
  return items.ok() ? std::move(items).value() : std::vector<StimulusItem>{};
}

std::vector<std::string> Export(const Protocol& p,
                                const std::vector<StimulusItem>& items,
                                ExportFormat format, const TempDir& dir,
                                const std::string& observer = "") {
  ExportOptions options;
  options.out_dir = dir.path();
  options.observer = observer;
  options.software_version = "1.2.3";
  const Result<std::vector<std::string>> written =
      ExportStimulusSet(p, items, format, options);
  EXPECT_TRUE(written.ok()) << written.status().message();
  return written.ok() ? *written : std::vector<std::string>{};
}

// A CSV without quoted fields as rows of fields, header first; every row
// must have the header's width.
std::vector<std::map<std::string, std::string>> ReadCsv(
    const std::string& path) {
  std::vector<std::string> lines = Split(ReadFile(path), '\n');
  EXPECT_FALSE(lines.empty());
  EXPECT_EQ(lines.back(), "");  // a final newline
  lines.pop_back();
  const std::vector<std::string> header = Split(lines[0], ',');
  std::vector<std::map<std::string, std::string>> rows;
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string> fields = Split(lines[i], ',');
    EXPECT_EQ(fields.size(), header.size()) << path << " line " << i + 1;
    std::map<std::string, std::string> row;
    for (size_t c = 0; c < header.size() && c < fields.size(); ++c) {
      row[header[c]] = fields[c];
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

TEST(StimulusExportTest, ColumnNamesAreNamesPsychoPyBuilderAccepts) {
  // A parameter (column) name must be unique, start with a letter and hold
  // only letters, digits and underscores; and it becomes a Python variable
  // in Builder's script, so it must not be a keyword, a builtin or a name
  // the generated script uses.
  const std::set<std::string> taken = {
      // Python keywords and the builtins a column could shadow.
      "False", "None", "True", "and", "as", "assert", "async", "await", "break",
      "class", "continue", "def", "del", "elif", "else", "except", "finally",
      "for", "from", "global", "if", "import", "in", "is", "lambda", "nonlocal",
      "not", "or", "pass", "raise", "return", "try", "while", "with", "yield",
      "object", "type", "id", "input", "len", "list", "dict", "set", "str",
      "int", "float", "range", "map", "filter", "min", "max", "sum", "round",
      "abs", "open", "file", "format", "hash", "next", "iter", "all", "any",
      "print", "vars", "dir", "help",
      // Names of Builder's generated script and its imports.
      "t", "win", "core", "data", "event", "visual", "sound", "logging",
      "clock", "gui", "trials", "thisTrial", "thisExp", "expInfo", "expName",
      "filename", "frameN", "frameDur", "endExpNow", "routineTimer",
      "defaultKeyboard", "np", "os", "sys", "sin", "cos", "tan", "log", "log10",
      "pi", "average", "sqrt", "std", "deg2rad", "rad2deg", "linspace",
      "asarray", "random", "randint", "normal", "shuffle", "keyboard", "image",
      "text"};
  const std::regex identifier("^[A-Za-z][A-Za-z0-9_]*$");
  for (bool per_trial : {false, true}) {
    const std::vector<std::string> columns = ExportColumns(per_trial);
    EXPECT_EQ(std::set<std::string>(columns.begin(), columns.end()).size(),
              columns.size());
    for (const std::string& c : columns) {
      EXPECT_TRUE(std::regex_match(c, identifier)) << c;
      EXPECT_EQ(taken.count(c), 0u) << c;
    }
  }
  EXPECT_EQ(ExportColumns(true).size(), ExportColumns(false).size() + 3);
}

TEST(StimulusExportTest, PsychoPyRowsPerConditionAndPlacement) {
  TempDir dir;
  const Protocol p = Load(testing::SmallConstantProtocol());
  const std::vector<StimulusItem> items = Items(p);
  const std::vector<std::string> written =
      Export(p, items, ExportFormat::kPsychoPy, dir);
  ASSERT_EQ(written, (std::vector<std::string>{dir / "psychopy-conditions.csv",
                                               dir / "psychopy-practice.csv"}));
  std::set<std::string> files;
  for (const StimulusItem& item : items) {
    files.insert(StimulusFileName(item, "png"));
  }
  // 3 s levels x 2 angles = 6 conditions, each with the test left, then
  // right.
  const auto rows = ReadCsv(written[0]);
  ASSERT_EQ(rows.size(), 12u);
  const std::vector<Condition> conditions = Conditions(p);
  for (size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    const Condition& c = conditions[i / 2];
    EXPECT_EQ(r.at("condition"), std::to_string(c.index));
    EXPECT_EQ(r.at("s"), FormatNumber(*c.s));
    EXPECT_EQ(r.at("reference_s"), "");  // missing: an empty cell
    EXPECT_EQ(r.at("theta_deg"), FormatNumber(c.theta_deg));
    EXPECT_EQ(r.at("test_mode"), "2.5d");
    EXPECT_EQ(r.at("reference_mode"), "diffuse");
    EXPECT_EQ(r.at("object_name"), "plane");
    EXPECT_EQ(r.at("texture"), "builtin:plaster");
    const bool left = i % 2 == 0;
    EXPECT_EQ(r.at("test_side"), left ? "left" : "right");
    EXPECT_EQ(r.at(left ? "image_1" : "image_2"), r.at("test_image"));
    EXPECT_EQ(r.at(left ? "image_2" : "image_1"), r.at("reference_image"));
    EXPECT_EQ(r.at("key_1"), "left");
    EXPECT_EQ(r.at("key_2"), "right");
    EXPECT_EQ(r.at("test_key"), left ? "left" : "right");
    EXPECT_EQ(files.count(r.at("test_image")), 1u) << r.at("test_image");
    EXPECT_EQ(files.count(r.at("reference_image")), 1u);
    EXPECT_NE(r.at("test_image").find(r.at("test_hash")), std::string::npos);
    EXPECT_EQ(r.at("test_offset_x"), "0");
  }
  // Practice: each condition at each practice level (the s levels), both
  // placements.
  const auto practice = ReadCsv(written[1]);
  EXPECT_EQ(practice.size(), 6u * 3u * 2u);
  for (const auto& r : practice) {
    EXPECT_EQ(files.count(r.at("test_image")), 1u) << r.at("test_image");
  }
}

TEST(StimulusExportTest, PerTrialRowsAreTheSessionsTrials) {
  // The rows of observer p07's session are the trials relief run or
  // simulate would show that session: same stimuli, sides and offsets.
  TempDir dir;
  const Protocol p = Load(testing::SmallConstantProtocol());
  SimulateOptions o;
  o.session.data_dir = dir / "data";
  o.session.observer = "p07";
  ASSERT_EQ(
      SimulateSession(
          p, *ParseObserverModel("psychometric:alpha=0.05,beta=2").model, o)
          .error,
      "");
  const LogRead log = ParseLog(
      ReadFile(MakeSessionPaths(dir / "data", "p07", 1, "small").log_tsv));
  ASSERT_TRUE(log.table) << log.error;
  const std::vector<std::string> written =
      Export(p, Items(p, "p07"), ExportFormat::kPsychoPy, dir, "p07");
  ASSERT_EQ(written,
            (std::vector<std::string>{dir / "psychopy-sub-p07_ses-1.csv"}));
  const auto rows = ReadCsv(written[0]);
  ASSERT_EQ(rows.size(), log.table->rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    for (const char* column :
         {"trial", "block", "practice", "condition", "s", "test_side",
          "test_hash", "reference_hash", "test_offset_x", "test_offset_y",
          "reference_offset_x", "reference_offset_y"}) {
      EXPECT_EQ(rows[i].at(column), log.table->Get(i, column))
          << "trial " << i + 1 << " " << column;
    }
    EXPECT_EQ(rows[i].at("object_name"), log.table->Get(i, "object"));
  }
}

TEST(StimulusExportTest, JsPsychTimelineWithPreloadListAndKeyNames) {
  TempDir dir;
  const Protocol p = Load(testing::SmallStaircaseProtocol());
  const std::vector<StimulusItem> items = Items(p);
  const std::vector<std::string> written =
      Export(p, items, ExportFormat::kJsPsych, dir);
  ASSERT_EQ(written, (std::vector<std::string>{dir / "jspsych-timeline.json",
                                               dir / "jspsych-timeline.js"}));
  const std::string json = ReadFile(written[0]);
  const nlohmann::json j = nlohmann::json::parse(json);
  EXPECT_EQ(j["generator"]["version"], "1.2.3");
  EXPECT_EQ(j["generator"]["protocol"], "small.toml");
  EXPECT_EQ(j["image_encoding"]["values"], "linear");
  EXPECT_EQ(j["layout"], "sequential");
  EXPECT_EQ(j["keys"], nlohmann::json::array({"1", "2"}));
  EXPECT_EQ(j["timing"]["stimulus_ms"], 500.0);  // 30 frames at 60 Hz
  EXPECT_EQ(j["timing"]["fixation_ms"], 500.0);
  EXPECT_TRUE(j["timing"]["response_timeout_ms"].is_null());
  EXPECT_TRUE(j["condition_repetitions"].is_null());  // a staircase
  // Staircases: each condition at each candidate level (the starts 0.05 and
  // 0.2), both placements.
  const std::vector<double> levels = StaircaseCandidateLevels(p, {});
  ASSERT_EQ(levels, (std::vector<double>{0.05, 0.2}));
  EXPECT_EQ(j["trials"].size(), 2u * levels.size() * 2u);
  EXPECT_EQ(j["trials"][0]["test_side"], "first");
  EXPECT_EQ(j["trials"][1]["test_side"], "second");
  EXPECT_EQ(j["trials"][0]["s"], 0.05);
  EXPECT_TRUE(j["trials"][0]["reference_s"].is_null());
  EXPECT_EQ(j["trials"][1]["test_key"], "2");
  // The preload list is every image the rows show, once.
  std::set<std::string> shown;
  for (const char* part : {"trials", "practice"}) {
    for (const auto& r : j[part]) {
      shown.insert(r["image_1"].get<std::string>());
      shown.insert(r["image_2"].get<std::string>());
    }
  }
  EXPECT_FALSE(j["practice"].empty());
  const std::vector<std::string> preload = j["preload"];
  EXPECT_EQ(std::set<std::string>(preload.begin(), preload.end()), shown);
  EXPECT_EQ(preload.size(), shown.size());
  EXPECT_LE(preload.size(), items.size());
  // The script holds the same object.
  const std::string js = ReadFile(written[1]);
  const size_t start = js.find("const reliefTimeline = ");
  ASSERT_NE(start, std::string::npos);
  EXPECT_EQ(js.substr(start + 23), json.substr(0, json.size() - 1) + ";\n");
}

TEST(StimulusExportTest, PairedDesignsAndQuotedFields) {
  TempDir dir;
  std::string text = ReadFile(testing::ExamplesDir() + "/modes-paired.toml");
  text.replace(text.find("\"builtin:plaster\""), 17, "\"tex, \\\"1\\\".png\"");
  const Protocol p = Load(text, testing::ExamplesDir() + "/modes-paired.toml");
  const std::vector<std::string> written =
      Export(p, Items(p), ExportFormat::kPsychoPy, dir);
  ASSERT_EQ(written.size(), 2u);  // with practice trials
  const std::string csv = ReadFile(written[0]);
  // 6 pairs of 4 modes x 2 angles, both placements.
  EXPECT_EQ(Split(csv, '\n').size(), 1u + 6u * 2u * 2u + 1u);
  // A comma or a quote makes a field quoted, quotes doubled (RFC 4180).
  EXPECT_NE(csv.find(",\"tex, \"\"1\"\".png\","), std::string::npos) << csv;
  // The 2.5d item's s in the s column, whichever side of the pair it is.
  EXPECT_NE(csv.find("\n1,warp,diffuse,,,30,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",blackshot,2.5d,0.09,0.09,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",warp,2.5d,0.09,0.09,"), std::string::npos) << csv;
}

TEST(StimulusExportTest, RefusesWhatItCannotExport) {
  TempDir dir;
  const Protocol stairs = Load(testing::SmallStaircaseProtocol());
  ExportOptions options;
  options.out_dir = dir.path();
  options.observer = "p01";
  EXPECT_EQ(CheckExportable(stairs, options).code(), StatusCode::kInvalidInput);
  const Result<std::vector<std::string>> refused = ExportStimulusSet(
      stairs, Items(stairs, "p01"), ExportFormat::kPsychoPy, options);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("staircase design"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "psychopy-sub-p01_ses-1.csv"));
  // A set that lacks a stimulus of the rows is a fault of the caller.
  const Protocol p = Load(testing::SmallConstantProtocol());
  options.observer = "";
  const Result<std::vector<std::string>> missing =
      ExportStimulusSet(p, {}, ExportFormat::kJsPsych, options);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kInternal);
  // An unwritable folder.
  options.out_dir = dir / "no/such/folder";
  const Result<std::vector<std::string>> unwritable =
      ExportStimulusSet(p, Items(p), ExportFormat::kPsychoPy, options);
  ASSERT_FALSE(unwritable.ok());
  EXPECT_EQ(unwritable.status().code(), StatusCode::kIoError);
}

TEST(StimulusExportTest, KeyNamesAsEachPresenterNamesThem) {
  const std::map<std::string, std::pair<std::string, std::string>> expected = {
      {"f", {"f", "f"}},
      {"7", {"7", "7"}},
      {"left", {"left", "arrowleft"}},
      {"down", {"down", "arrowdown"}},
      {"space", {"space", " "}},
      {"enter", {"return", "enter"}},
      {"kp_3", {"num_3", "3"}},
      {"kp_enter", {"num_enter", "enter"}},
      {"comma", {"comma", ","}},
      {"left_shift", {"lshift", "shift"}},
      {"escape", {"escape", "escape"}}};
  for (const auto& [key, names] : expected) {
    EXPECT_EQ(PresenterKeyName(ExportFormat::kPsychoPy, key), names.first);
    EXPECT_EQ(PresenterKeyName(ExportFormat::kJsPsych, key), names.second);
  }
  for (const std::string& key : KeyNames()) {
    EXPECT_FALSE(PresenterKeyName(ExportFormat::kPsychoPy, key).empty());
    EXPECT_FALSE(PresenterKeyName(ExportFormat::kJsPsych, key).empty());
  }
  EXPECT_EQ(ParseExportFormat("psychopy"), ExportFormat::kPsychoPy);
  EXPECT_EQ(ParseExportFormat("jspsych"), ExportFormat::kJsPsych);
  EXPECT_FALSE(ParseExportFormat("PsychoPy"));
}

}  // namespace
}  // namespace relief::protocols
