#include "relief/protocols/dataset.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <optional>
#include <utility>

#include "relief/base/bids.h"
#include "relief/base/file.h"
#include "relief/base/text.h"

namespace relief::protocols {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

constexpr const char* kDescriptionFile = "dataset_description.json";
constexpr const char* kParticipantsTsv = "participants.tsv";
constexpr const char* kParticipantsJson = "participants.json";
constexpr const char* kBidsIgnore = ".bidsignore";
// README names BIDS accepts; the first one present is kept up to date, else
// the first is created.
constexpr const char* kReadmeNames[] = {"README.md", "README", "README.txt",
                                        "README.rst"};
constexpr const char* kProtocolsHeading = "## Protocols";

std::string PathIn(const std::string& dir, const char* name) {
  return dir + "/" + name;
}

// The file's text, or nullopt when there is no such file.
Result<std::optional<std::string>> ReadIfPresent(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(path, ec))) {
    return std::optional<std::string>();
  }
  RELIEF_ASSIGN_OR_RETURN(std::string text, ReadFile(path));
  return std::optional<std::string>(std::move(text));
}

// A UTF-8 byte-order mark, which editors may put in front of a file.
std::string_view WithoutBom(std::string_view text) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  return text;
}

Result<Json> ParseJsonObject(std::string_view text, const std::string& path) {
  Json j;
  try {
    j = Json::parse(WithoutBom(text));
  } catch (const Json::parse_error& e) {
    std::string what = e.what();
    // "[json.exception.parse_error.101] parse error at line 2, ...".
    const size_t bracket = what.find("] ");
    if (what.rfind("[json.", 0) == 0 && bracket != std::string::npos) {
      what = what.substr(bracket + 2);
    }
    return Status::InvalidInput(
        path + ": not valid JSON: " + CollapseWhitespace(what));
  }
  if (!j.is_object()) {
    return Status::InvalidInput(path + ": not a JSON object");
  }
  return j;
}

Result<Json> ParseDescription(std::string_view text, const std::string& path) {
  RELIEF_ASSIGN_OR_RETURN(Json j, ParseJsonObject(text, path));
  if (j.contains("GeneratedBy") && !j["GeneratedBy"].is_array()) {
    return Status::InvalidInput(path +
                                ": GeneratedBy must be an array of objects");
  }
  // The fields BIDS defines as strings, which the update reads or keeps.
  for (const char* key : {"Name", "BIDSVersion", "DatasetType"}) {
    if (j.contains(key) && !j[key].is_string()) {
      return Status::InvalidInput(path + ": " + key + " must be a string");
    }
  }
  return j;
}

// participants.tsv as read: a header with participant_id and rows of its
// width. Blank lines are dropped, CRLF line ends and a BOM accepted.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int Column(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1 : static_cast<int>(it - header.begin());
  }
};

Result<Table> ParseParticipants(std::string_view text,
                                const std::string& path) {
  Table table;
  const std::vector<std::string> lines = Split(WithoutBom(text), '\n');
  for (size_t i = 0; i < lines.size(); ++i) {
    std::string line = lines[i];
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::vector<std::string> fields = Split(line, '\t');
    if (table.header.empty()) {
      table.header = std::move(fields);
      if (table.Column("participant_id") < 0) {
        return Status::InvalidInput(path + ": line " + std::to_string(i + 1) +
                                    ": the header has no participant_id "
                                    "column");
      }
      continue;
    }
    if (fields.size() != table.header.size()) {
      return Status::InvalidInput(path + ": line " + std::to_string(i + 1) +
                                  " has " + std::to_string(fields.size()) +
                                  " fields, the header " +
                                  std::to_string(table.header.size()));
    }
    table.rows.push_back(std::move(fields));
  }
  if (table.header.empty()) {
    return Status::InvalidInput(path + ": empty (no header row)");
  }
  return table;
}

std::string FormatTable(const Table& table) {
  std::string out;
  auto line = [&out](const std::vector<std::string>& fields) {
    for (size_t i = 0; i < fields.size(); ++i) {
      if (i > 0) out += '\t';
      out += fields[i];
    }
    out += '\n';
  };
  line(table.header);
  for (const std::vector<std::string>& row : table.rows) line(row);
  return out;
}

// Who a subject is, from the earliest of its session JSONs.
struct Observer {
  std::string label;
  std::string type = "n/a";   // "person", "simulated"
  std::string model = "n/a";  // the simulated observer's model
};

// Session folders ses-<label> of a subject: numeric labels in numeric
// order, then the others in name order.
std::vector<fs::path> SessionFolders(const fs::path& subject) {
  std::vector<std::pair<long long, fs::path>> numbered;
  std::vector<fs::path> named;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(subject, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("ses-", 0) != 0 || !e.is_directory(ec)) continue;
    const auto n = ParseInteger(name.substr(4));
    if (n) {
      numbered.emplace_back(*n, e.path());
    } else {
      named.push_back(e.path());
    }
  }
  std::sort(numbered.begin(), numbered.end());
  std::sort(named.begin(), named.end());
  std::vector<fs::path> out;
  for (auto& [n, p] : numbered) out.push_back(std::move(p));
  for (fs::path& p : named) out.push_back(std::move(p));
  return out;
}

// The subjects with at least one Relief session on disk, in label order.
// A folder without a session file (a session being created, a failed
// start) is not yet a subject.
std::vector<Observer> SubjectsOnDisk(const std::string& data_dir) {
  std::vector<Observer> out;
  std::error_code ec;
  std::vector<fs::path> subjects;
  for (const fs::directory_entry& e : fs::directory_iterator(data_dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("sub-", 0) == 0 && IsBidsLabel(name.substr(4)) &&
        e.is_directory(ec)) {
      subjects.push_back(e.path());
    }
  }
  std::sort(subjects.begin(), subjects.end());
  for (const fs::path& subject : subjects) {
    std::optional<Observer> found;
    for (const fs::path& session : SessionFolders(subject)) {
      std::vector<fs::path> files;
      for (const fs::directory_entry& e :
           fs::directory_iterator(session / "beh", ec)) {
        const std::string name = e.path().filename().string();
        if (name.size() > 13 && name[0] != '.' &&
            name.compare(name.size() - 13, 13, "_session.json") == 0) {
          files.push_back(e.path());
        }
      }
      std::sort(files.begin(), files.end());
      for (const fs::path& file : files) {
        Observer o;
        o.label = subject.filename().string().substr(4);
        const Result<std::string> text = ReadFile(file.string());
        const Json j = text.ok() ? Json::parse(*text, nullptr, false) : Json();
        if (j.is_object() && j.contains("observer_model")) {
          if (j["observer_model"].is_null()) {
            o.type = "person";
          } else if (j["observer_model"].is_string()) {
            o.type = "simulated";
            o.model = TsvField(j["observer_model"].get<std::string>());
          }
        }
        found = std::move(o);
        break;
      }
      if (found) break;
    }
    if (found) out.push_back(std::move(*found));
  }
  return out;
}

Json ParticipantsDictionary() {
  Json j = Json::object();
  j["participant_id"] = {
      {"Description",
       "Observer label: the sub-<label> folder that holds the observer's "
       "sessions."}};
  j["observer_type"] = {
      {"Description", "Who answered the trials."},
      {"Levels",
       {{"person", "a person at the display (relief run)"},
        {"simulated",
         "a simulated observer (relief simulate, or relief run --simulate)"}}}};
  j["observer_model"] = {{"Description",
                          "The simulated observer's model as given to Relief "
                          "(MODEL:key=value,...); n/a for a person."}};
  return j;
}

std::string ProtocolLine(const Protocol& protocol) {
  std::string line = "- `task-" + protocol.experiment.task +
                     "`: " + fs::path(protocol.file).filename().string() +
                     ", " + std::string(DesignName(protocol.design)) +
                     " design, SHA-256 " + protocol.sha256;
  const std::string description =
      CollapseWhitespace(protocol.experiment.description);
  if (!description.empty()) line += ": " + description;
  return line + "\n";
}

std::string ReadmeStub(const std::string& name) {
  return "# " + name +
         "\n\n"
         "Psychophysical data on perceived surface roughness, written by "
         "Relief: forced-choice judgements of rendered surfaces (2.5D and "
         "conventional texture mapping, Pont, Sen & Hanrahan 2007), one "
         "trial per row.\n\n"
         "Each session is in `sub-<observer>/ses-<n>/beh/`: the trial log "
         "(`_beh.tsv`) and its column dictionary with the task's "
         "instructions (`_beh.json`), and files that BIDS does not define, "
         "listed in `.bidsignore`: `_session.json` (the protocol's text and "
         "SHA-256, the seeds, the software version, renderer, screen and "
         "refresh rate, start and end times, completion status) and "
         "`_trials.tsv` (the planned trial list). `participants.tsv` lists "
         "the observers, people and simulated observers.\n\n"
         "Describe the study here (authors, aims, apparatus); Relief keeps "
         "what you write and only adds a line below for each protocol that "
         "writes to this dataset.\n\n" +
         std::string(kProtocolsHeading) + "\n\n";
}

std::string DatasetName(const Protocol& protocol) {
  std::string name = "Relief: task " + protocol.experiment.task;
  const std::string description =
      CollapseWhitespace(protocol.experiment.description);
  if (!description.empty()) name += " (" + description + ")";
  return name;
}

// Writes `content` to `path` atomically unless it is already there; first
// removes the temporaries of writers that were killed (hidden files, which
// BIDS ignores, but clutter).
Status WriteIfChanged(const std::string& path,
                      const std::optional<std::string>& old,
                      const std::string& content) {
  RemoveStaleTemporaries(path);
  if (old && *old == content) return Status::Ok();
  return WriteFileAtomic(path, content);
}

}  // namespace

const std::vector<std::string>& BidsIgnorePatterns() {
  static const std::vector<std::string> kPatterns = {
      "*_session.json", "*_trials.tsv", "*_frames.tsv"};
  return kPatterns;
}

const std::vector<std::string>& ParticipantColumns() {
  static const std::vector<std::string> kColumns = {
      "participant_id", "observer_type", "observer_model"};
  return kColumns;
}

Status CheckDatasetFiles(const std::string& data_dir) {
  const std::string description = PathIn(data_dir, kDescriptionFile);
  RELIEF_ASSIGN_OR_RETURN(const std::optional<std::string> d,
                          ReadIfPresent(description));
  if (d) RELIEF_RETURN_IF_ERROR(ParseDescription(*d, description).status());
  const std::string json = PathIn(data_dir, kParticipantsJson);
  RELIEF_ASSIGN_OR_RETURN(const std::optional<std::string> j,
                          ReadIfPresent(json));
  if (j) RELIEF_RETURN_IF_ERROR(ParseJsonObject(*j, json).status());
  const std::string tsv = PathIn(data_dir, kParticipantsTsv);
  RELIEF_ASSIGN_OR_RETURN(const std::optional<std::string> t,
                          ReadIfPresent(tsv));
  if (t) RELIEF_RETURN_IF_ERROR(ParseParticipants(*t, tsv).status());
  return Status::Ok();
}

namespace {

// dataset_description.json: the keys that are missing, one GeneratedBy
// entry per distinct (version, command line).
// The description as written.
Result<Json> UpdateDescription(const std::string& dir, const Protocol& protocol,
                               const DatasetUpdate& update) {
  const std::string description_path = PathIn(dir, kDescriptionFile);
  RELIEF_ASSIGN_OR_RETURN(const std::optional<std::string> description_text,
                          ReadIfPresent(description_path));
  Json description = Json::object();
  if (description_text) {
    RELIEF_ASSIGN_OR_RETURN(
        description, ParseDescription(*description_text, description_path));
  }
  if (!description.contains("Name"))
    description["Name"] = DatasetName(protocol);
  if (!description.contains("BIDSVersion")) {
    description["BIDSVersion"] = kBidsVersion;
  }
  if (!description.contains("DatasetType")) description["DatasetType"] = "raw";
  Json generated = {{"Name", "Relief"}, {"Version", update.software_version}};
  if (!update.command_line.empty()) {
    generated["Description"] = "Command line: " + update.command_line;
  }
  if (!description.contains("GeneratedBy")) {
    description["GeneratedBy"] = Json::array();
  }
  Json& by = description["GeneratedBy"];
  if (std::find(by.begin(), by.end(), generated) == by.end()) {
    by.push_back(generated);
  }
  RELIEF_RETURN_IF_ERROR(WriteIfChanged(description_path, description_text,
                                        description.dump(2) + "\n"));
  return description;
}

// participants.json: a description for each of Relief's columns.
Status UpdateDictionary(const std::string& dir) {
  const std::string dictionary_path = PathIn(dir, kParticipantsJson);
  RELIEF_ASSIGN_OR_RETURN(const std::optional<std::string> dictionary_text,
                          ReadIfPresent(dictionary_path));
  Json dictionary = Json::object();
  if (dictionary_text) {
    RELIEF_ASSIGN_OR_RETURN(dictionary,
                            ParseJsonObject(*dictionary_text, dictionary_path));
  }
  const Json defaults = ParticipantsDictionary();
  for (const auto& [key, value] : defaults.items()) {
    if (!dictionary.contains(key)) dictionary[key] = value;
  }
  RELIEF_RETURN_IF_ERROR(WriteIfChanged(dictionary_path, dictionary_text,
                                        dictionary.dump(2) + "\n"));
  return Status::Ok();
}

// participants.tsv: Relief's columns added where missing, a row for every
// subject on disk, "n/a" values filled in from the subject's sessions.
Status UpdateParticipants(const std::string& dir) {
  const std::string table_path = PathIn(dir, kParticipantsTsv);
  RELIEF_ASSIGN_OR_RETURN(const std::optional<std::string> table_text,
                          ReadIfPresent(table_path));
  Table table;
  if (table_text) {
    RELIEF_ASSIGN_OR_RETURN(table, ParseParticipants(*table_text, table_path));
  } else {
    table.header = ParticipantColumns();
  }
  for (const std::string& column : ParticipantColumns()) {
    if (table.Column(column) >= 0) continue;
    table.header.push_back(column);
    for (std::vector<std::string>& row : table.rows) row.push_back("n/a");
  }
  const size_t id = static_cast<size_t>(table.Column("participant_id"));
  const size_t type = static_cast<size_t>(table.Column("observer_type"));
  const size_t model = static_cast<size_t>(table.Column("observer_model"));
  for (const Observer& o : SubjectsOnDisk(dir)) {
    const std::string participant = "sub-" + o.label;
    auto row = std::find_if(table.rows.begin(), table.rows.end(),
                            [&](const std::vector<std::string>& r) {
                              return r[id] == participant;
                            });
    if (row == table.rows.end()) {
      table.rows.emplace_back(table.header.size(), "n/a");
      row = table.rows.end() - 1;
      (*row)[id] = participant;
    }
    auto fill = [](std::string& field, const std::string& value) {
      if (field.empty() || field == "n/a") field = value;
    };
    fill((*row)[type], o.type);
    fill((*row)[model], o.model);
  }
  RELIEF_RETURN_IF_ERROR(
      WriteIfChanged(table_path, table_text, FormatTable(table)));
  return Status::Ok();
}

// README: a stub, then one line per protocol (identified by its SHA-256).
Status UpdateReadme(const std::string& dir, const Protocol& protocol,
                    const Json& description) {
  std::error_code ec;
  std::string readme_path = PathIn(dir, kReadmeNames[0]);
  for (const char* file : kReadmeNames) {
    if (fs::exists(PathIn(dir, file), ec)) {
      readme_path = PathIn(dir, file);
      break;
    }
  }
  RELIEF_ASSIGN_OR_RETURN(const std::optional<std::string> readme_text,
                          ReadIfPresent(readme_path));
  std::string readme =
      readme_text
          ? *readme_text
          : ReadmeStub(description.value("Name", DatasetName(protocol)));
  if (readme.find("SHA-256 " + protocol.sha256) == std::string::npos) {
    if (!readme.empty() && readme.back() != '\n') readme += '\n';
    if (readme.find(kProtocolsHeading) == std::string::npos) {
      readme += std::string("\n") + kProtocolsHeading + "\n\n";
    }
    readme += ProtocolLine(protocol);
  }
  RELIEF_RETURN_IF_ERROR(WriteIfChanged(readme_path, readme_text, readme));
  return Status::Ok();
}

// .bidsignore: Relief's patterns added where missing.
Status UpdateBidsIgnore(const std::string& dir) {
  const std::string ignore_path = PathIn(dir, kBidsIgnore);
  RELIEF_ASSIGN_OR_RETURN(const std::optional<std::string> ignore_text,
                          ReadIfPresent(ignore_path));
  std::string ignore =
      ignore_text ? *ignore_text
                  : "# Files Relief writes that BIDS does not define.\n";
  std::vector<std::string> present;
  for (const std::string& line : Split(ignore, '\n')) {
    present.emplace_back(Trim(line));
  }
  for (const std::string& pattern : BidsIgnorePatterns()) {
    if (std::find(present.begin(), present.end(), pattern) != present.end()) {
      continue;
    }
    if (!ignore.empty() && ignore.back() != '\n') ignore += '\n';
    ignore += pattern + "\n";
  }
  return WriteIfChanged(ignore_path, ignore_text, ignore);
}

}  // namespace

Status UpdateDataset(const Protocol& protocol, const DatasetUpdate& update) {
  const std::string& dir = update.data_dir;
  if (dir.empty()) return Status::InvalidInput("the data folder is empty");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    return Status::IoError("cannot create " + dir + ": " + ec.message());
  }
  FileLock lock;
  RELIEF_RETURN_IF_ERROR(
      lock.Acquire(PathIn(dir, kDatasetLockName), update.lock_wait_ms));
  RELIEF_ASSIGN_OR_RETURN(const Json description,
                          UpdateDescription(dir, protocol, update));
  RELIEF_RETURN_IF_ERROR(UpdateDictionary(dir));
  RELIEF_RETURN_IF_ERROR(UpdateParticipants(dir));
  RELIEF_RETURN_IF_ERROR(UpdateReadme(dir, protocol, description));
  return UpdateBidsIgnore(dir);
}

}  // namespace relief::protocols
