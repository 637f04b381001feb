#include "relief/protocols/data_log.h"

#include <nlohmann/json.hpp>

#include "relief/base/format.h"
#include "relief/base/text.h"
#include "relief/protocols/trial_list.h"

namespace relief::protocols {

using stimuli::Mode;

using ::relief::FormatNumber;

namespace {

struct ColumnInfo {
  const char* name;
  const char* long_name;
  const char* description;
  const char* units;  // "" when none
};

// The column dictionary: the contract with `relief analyse`.
const ColumnInfo kColumns[] = {
    {"trial", "Trial number",
     "1-based number of the trial within the session, over every logged "
     "trial (practice trials included), in the order shown.",
     ""},
    {"block", "Block",
     "Block of the trial: 0 for practice trials, then 1, 2, ...", ""},
    {"practice", "Practice trial",
     "1 for a practice trial (not for analysis), 0 otherwise.", ""},
    {"design", "Design", "The protocol's design.", ""},
    {"condition", "Condition",
     "1-based index of the condition (cell of the factorial design, in the "
     "order documented in protocols/README.md). A practice trial takes its "
     "factors from this condition and its s from practice.s.",
     ""},
    {"staircase", "Staircase",
     "Id of the staircase that set s on this trial (staircase designs), "
     "n/a otherwise.",
     ""},
    {"s", "2.5D magnitude s",
     "s of the trial's 2.5D stimulus: the test's in constant and staircase "
     "designs, the 2.5d item's in paired designs; n/a when no stimulus of "
     "the trial is rendered in 2.5d.",
     ""},
    {"reference_s", "Reference s",
     "s of the reference when it is rendered in 2.5d, n/a otherwise.", ""},
    {"theta_deg", "Illumination angle",
     "Angle between the light direction and the view axis.", "degree"},
    {"phi_deg", "Illumination azimuth",
     "Azimuth of the light in the image plane, 0 = from the right (+x), "
     "counter-clockwise.",
     "degree"},
    {"object", "Object",
     "Rendered object: plane, cylinder, sphere, torus or an OBJ mesh path "
     "as written in the protocol.",
     ""},
    {"texture", "Texture",
     "Texture as written in the protocol: builtin:NAME or a path relative "
     "to the protocol file (unused by physical stimuli).",
     ""},
    {"test_mode", "Test shading mode",
     "Shading mode of the test stimulus; in paired designs the first-listed "
     "mode of the pair.",
     ""},
    {"reference_mode", "Reference shading mode",
     "Shading mode of the reference stimulus; in paired designs the "
     "second-listed mode of the pair.",
     ""},
    {"test_side", "Test placement",
     "Where the test was shown: left or right (side by side), first or "
     "second (sequential).",
     ""},
    {"response", "Response key",
     "Name of the key pressed (protocols/README.md lists the names); n/a "
     "when no response came before the timeout.",
     ""},
    {"chose_test", "Chose the test",
     "1 when the observer chose the test stimulus (in paired designs: the "
     "first-listed mode), 0 when the reference, n/a when no response came.",
     ""},
    {"response_time", "Response time",
     "Time from the onset of the last stimulus interval to the key press; "
     "n/a when no response came. Simulated sessions compute it from the "
     "protocol's nominal timing.",
     "s"},
    {"onset", "Trial onset",
     "Time from the start of the run that showed the trial (monotonic "
     "clock) to the onset of its first stimulus interval. Simulated "
     "sessions compute it from the protocol's nominal timing.",
     "s"},
    {"run", "Run",
     "1 for the run that began the session, then one more for each resume.",
     ""},
    {"dropped_frames", "Dropped frames",
     "Frames missed while the trial's stimuli were shown (0 when simulated).",
     ""},
    {"timing", "Timing",
     "How far the run's frame timing can be trusted: whether its display "
     "passed the start-up sync test (protocols/README.md, \"Timing\").",
     ""},
    {"test_offset_x", "Test texture offset x",
     "Horizontal offset of the test's texture patch (textures repeat).",
     "texel"},
    {"test_offset_y", "Test texture offset y",
     "Vertical offset of the test's texture patch, rows in file order.",
     "texel"},
    {"reference_offset_x", "Reference texture offset x",
     "Horizontal offset of the reference's texture patch.", "texel"},
    {"reference_offset_y", "Reference texture offset y",
     "Vertical offset of the reference's texture patch.", "texel"},
    {"test_hash", "Test stimulus hash",
     "Content hash of the test stimulus: the first 16 hex digits of the "
     "SHA-256 of its canonical description (protocols/README.md); equal "
     "hashes mean identical images.",
     ""},
    {"reference_hash", "Reference stimulus hash",
     "Content hash of the reference stimulus.", ""},
    {"test_contrast", "Test texture contrast",
     "Texture contrast (p95 - p5) / (2 p50) over the object pixels of the "
     "rendered test stimulus; "
     "n/a when nothing was rendered or p50 = 0.",
     ""},
    {"reference_contrast", "Reference texture contrast",
     "Texture contrast (p95 - p5) / (2 p50) over the object pixels of the "
     "rendered reference stimulus; n/a when nothing "
     "was rendered or p50 = 0.",
     ""},
};

const std::vector<std::string> kTimingColumns = {
    "response_time", "onset", "run", "dropped_frames", "timing"};

}  // namespace

SessionPaths MakeSessionPaths(const std::string& data_dir,
                              const std::string& observer, int session,
                              const std::string& task) {
  SessionPaths p;
  const std::string sub = "sub-" + observer;
  const std::string ses = "ses-" + std::to_string(session);
  p.subject_dir = data_dir + "/" + sub;
  p.session_dir = p.subject_dir + "/" + ses;
  p.beh_dir = p.session_dir + "/beh";
  const std::string stem = p.beh_dir + "/" + sub + "_" + ses + "_task-" + task;
  p.log_tsv = stem + "_beh.tsv";
  p.sidecar_json = stem + "_beh.json";
  p.session_json = stem + "_session.json";
  p.trial_list_tsv = stem + "_trials.tsv";
  p.frames_tsv = stem + "_frames.tsv";
  return p;
}

const std::vector<std::string>& LogColumns() {
  static const std::vector<std::string> kNames = [] {
    std::vector<std::string> names;
    for (const ColumnInfo& c : kColumns) names.emplace_back(c.name);
    return names;
  }();
  return kNames;
}

const std::vector<std::string>& TimingColumns() { return kTimingColumns; }

std::string LogHeader() {
  std::string out;
  for (const std::string& name : LogColumns()) {
    if (!out.empty()) out += '\t';
    out += name;
  }
  out += '\n';
  return out;
}

std::string FormatLogRow(const Trial& t, const TrialOutcome& o) {
  std::string chose = "n/a";
  if (o.chose_test) chose = *o.chose_test ? "1" : "0";
  const std::vector<std::string> fields = {
      std::to_string(t.number),
      std::to_string(t.block),
      t.practice ? "1" : "0",
      std::string(DesignName(t.design)),
      std::to_string(t.condition),
      t.staircase.empty() ? "n/a" : t.staircase,
      FormatNumber(t.s),
      FormatNumber(t.reference_s),
      FormatNumber(t.test.theta_deg),
      FormatNumber(t.test.phi_deg),
      ::relief::TsvField(t.test.object),
      ::relief::TsvField(t.test.texture),
      std::string(ModeName(t.test.mode)),
      std::string(ModeName(t.reference.mode)),
      std::string(t.TestSide()),
      o.key ? ::relief::TsvField(*o.key) : "n/a",
      chose,
      FormatNumber(o.response_time_s),
      FormatNumber(o.onset_s),
      std::to_string(o.run),
      std::to_string(o.dropped_frames),
      ::relief::TsvField(o.timing),
      std::to_string(t.test.offset_x),
      std::to_string(t.test.offset_y),
      std::to_string(t.reference.offset_x),
      std::to_string(t.reference.offset_y),
      t.test.ContentHash(),
      t.reference.ContentHash(),
      FormatNumber(o.test_contrast),
      FormatNumber(o.reference_contrast)};
  std::string out;
  for (size_t i = 0; i < fields.size(); ++i) {
    if (i > 0) out += '\t';
    out += fields[i];
  }
  out += '\n';
  return out;
}

namespace {

// The "Levels" of the sidecar's column `name` that describe the design:
// blocks, practice, the design, conditions, staircases, objects and
// textures (empty for the other columns).
nlohmann::ordered_json DesignLevels(const Protocol& p,
                                    const std::string& name) {
  nlohmann::ordered_json levels = nlohmann::ordered_json::object();
  if (name == "block") {
    levels["0"] = "practice";
    for (int b = 1; b <= p.blocks; ++b) {
      levels[std::to_string(b)] = "block " + std::to_string(b);
    }
  } else if (name == "practice") {
    levels["1"] = "practice trial";
    levels["0"] = "experimental trial";
  } else if (name == "design") {
    levels["constant"] = "method of constant stimuli, test against reference";
    levels["paired"] = "paired comparisons among shading modes";
    levels["staircase"] = std::string("adaptive staircases on s (") +
                          std::string(StaircaseMethodName(p.staircase.method)) +
                          ")";
  } else if (name == "condition") {
    for (const Condition& cond : Conditions(p)) {
      std::string text = std::string(ModeName(cond.test_mode)) + " vs " +
                         std::string(ModeName(cond.reference_mode)) +
                         ", object " + cond.object + ", texture " +
                         cond.texture + ", theta_deg " +
                         FormatNumber(cond.theta_deg) + ", phi_deg " +
                         FormatNumber(cond.phi_deg);
      if (cond.s) text += ", s " + FormatNumber(*cond.s);
      levels[std::to_string(cond.index)] = text;
    }
  } else if (name == "staircase") {
    for (const Track& track : Tracks(p)) {
      levels[track.id] = "condition " + std::to_string(track.condition) +
                         ", start s " + FormatNumber(track.start);
    }
  } else if (name == "object") {
    for (const std::string& o : p.factors.object) levels[o] = "object " + o;
  } else if (name == "texture") {
    for (const std::string& t : p.factors.texture) levels[t] = "texture " + t;
  }
  return levels;
}

// The "Levels" of the sidecar's column `name` that describe what was shown
// and answered: the shading modes, the test's side, the response keys, the
// timing and the choice (empty for the other columns).
nlohmann::ordered_json TrialLevels(const Protocol& p, const std::string& name) {
  nlohmann::ordered_json levels = nlohmann::ordered_json::object();
  if (name == "test_mode" || name == "reference_mode") {
    const std::pair<Mode, const char*> descriptions[] = {
        {Mode::kWarp, "texture only"},
        {Mode::kDiffuse, "conventional 2D texture mapping (Lambertian)"},
        {Mode::kBlackshot, "diffuse with blackshot clipping"},
        {Mode::k25D, "2.5D texture mapping (Pont, Sen & Hanrahan 2007)"},
        {Mode::kPhysical, "the physically rendered rough surface"}};
    for (const auto& [mode, text] : descriptions) {
      levels[std::string(ModeName(mode))] = text;
    }
  } else if (name == "test_side") {
    if (p.layout == Layout::kSequential) {
      levels["first"] = "test in the first interval";
      levels["second"] = "test in the second interval";
    } else {
      levels["left"] = "test on the left";
      levels["right"] = "test on the right";
    }
  } else if (name == "response") {
    const char* places[2] = {"left", "right"};
    if (p.layout == Layout::kSequential) {
      places[0] = "first";
      places[1] = "second";
    }
    for (int i = 0; i < 2; ++i) {
      levels[p.response.keys[static_cast<size_t>(i)]] =
          std::string("chooses the ") + places[i] + " stimulus";
    }
  } else if (name == "timing") {
    levels["synchronized"] =
        "shown on a display that passed the sync test: durations in "
        "frames, onsets timed after the buffer swap";
    levels["approximate"] =
        "the display failed the sync test and the run went on (relief run "
        "--allow-unsynced, or a simulated observer): durations and onsets "
        "are approximate";
    levels["unchecked"] =
        "relief run --assume-refresh: the protocol's refresh rate was "
        "trusted and no sync test ran";
    levels["nominal"] =
        "relief simulate: computed from the protocol's nominal timing, "
        "nothing shown";
  } else if (name == "chose_test") {
    levels["1"] = "chose the test";
    levels["0"] = "chose the reference";
  }
  return levels;
}

}  // namespace

std::string SidecarJson(const Protocol& p) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  // BIDS task metadata, then the column dictionary.
  j["TaskName"] = p.experiment.task;
  const std::string description =
      ::relief::CollapseWhitespace(p.experiment.description);
  if (!description.empty()) j["TaskDescription"] = description;
  j["Instructions"] = p.instructions.text;
  for (const ColumnInfo& c : kColumns) {
    nlohmann::ordered_json col;
    col["LongName"] = c.long_name;
    col["Description"] = c.description;
    const std::string name = c.name;
    nlohmann::ordered_json levels = DesignLevels(p, name);
    if (levels.empty()) levels = TrialLevels(p, name);
    if (!levels.empty()) col["Levels"] = levels;
    if (c.units[0] != '\0') col["Units"] = c.units;
    j[name] = col;
  }
  return j.dump(2) + "\n";
}

int LogTable::Column(std::string_view name) const {
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i] == name) return static_cast<int>(i);
  }
  return -1;
}

const std::string& LogTable::Get(size_t row, std::string_view name) const {
  static const std::string kEmpty;
  const int c = Column(name);
  if (c < 0 || row >= rows.size()) return kEmpty;
  return rows[row][static_cast<size_t>(c)];
}

LogRead ParseLog(std::string_view text) {
  LogRead result;
  if (text.empty()) {
    result.error = "empty log (no header)";
    return result;
  }
  if (text.back() != '\n') {
    result.error = "the last line has no newline (a torn line)";
    return result;
  }
  std::vector<std::string> lines = ::relief::Split(text, '\n');
  lines.pop_back();  // after the final newline
  LogTable table;
  table.header = ::relief::Split(lines[0], '\t');
  for (size_t i = 1; i < lines.size(); ++i) {
    std::vector<std::string> fields = ::relief::Split(lines[i], '\t');
    if (fields.size() != table.header.size()) {
      result.error = "line " + std::to_string(i + 1) + " has " +
                     std::to_string(fields.size()) + " fields, the header " +
                     std::to_string(table.header.size());
      return result;
    }
    table.rows.push_back(std::move(fields));
  }
  result.table = std::move(table);
  return result;
}

}  // namespace relief::protocols
