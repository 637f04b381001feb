#include "relief/protocols/session.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>

#include "relief/base/bids.h"
#include "relief/base/check.h"
#include "relief/base/file.h"
#include "relief/base/format.h"
#include "relief/base/text.h"
#include "relief/protocols/dataset.h"
#include "relief/protocols/procedures.h"
#include "relief/protocols/stimulus_set.h"

namespace relief::protocols {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

// Columns of the log that the runner measured (not derived from the list).
const std::vector<std::string> kOutcomeColumns = {
    "response", "chose_test",    "response_time",
    "onset",    "run",           "dropped_frames",
    "timing",   "test_contrast", "reference_contrast"};

std::string UtcNow() {
  const std::time_t now =
      std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof(buffer), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

std::string SessionLabel(const std::string& observer, int session) {
  return "session " + std::to_string(session) + " of observer " + observer;
}

// The dataset-level BIDS files (dataset.h), once the session exists.
std::string UpdateDatasetFiles(const Protocol& protocol,
                               const SessionOptions& options) {
  DatasetUpdate update;
  update.data_dir = options.data_dir;
  update.software_version = options.software_version;
  update.command_line = options.command_line;
  return UpdateDataset(protocol, update).message();
}

std::string LockPath(const SessionPaths& paths, int session) {
  return paths.subject_dir + "/.ses-" + std::to_string(session) + ".lock";
}

SessionOpen Failure(StatusCode code, std::string message) {
  SessionOpen out;
  out.code = code;
  out.error = std::move(message);
  return out;
}

SessionOpen Failure(const Status& status) {
  return Failure(status.code(), status.message());
}

}  // namespace

bool SessionOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string what) {
    if (why) *why = std::move(what);
    return false;
  };
  if (!IsBidsLabel(observer)) {
    return fail(
        "observer id must be 1 to 64 letters or digits (a BIDS "
        "label), got '" +
        observer + "'");
  }
  if (session && (*session < 1 || *session > 1000000)) {
    return fail("session must be a number from 1 to 1000000, got " +
                std::to_string(*session));
  }
  if (data_dir.empty()) return fail("the data folder must not be empty");
  if (refresh_hz && !(*refresh_hz >= 1 && *refresh_hz <= 1000)) {
    return fail("refresh rate must be in [1, 1000] Hz");
  }
  if (lock_wait_ms < 0) return fail("lock_wait_ms must be >= 0");
  return true;
}

std::vector<int> ExistingSessions(const std::string& data_dir,
                                  const std::string& observer,
                                  const std::string& task) {
  std::vector<int> out;
  std::error_code ec;
  const fs::path dir = fs::path(data_dir) / ("sub-" + observer);
  if (!fs::is_directory(dir, ec)) return out;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("ses-", 0) != 0 || !entry.is_directory(ec)) continue;
    const auto n = ::relief::ParseInteger(name.substr(4));
    if (!n || *n < 1 || *n > 1000000 || std::to_string(*n) != name.substr(4)) {
      continue;
    }
    if (!task.empty() &&
        !fs::exists(
            MakeSessionPaths(data_dir, observer, static_cast<int>(*n), task)
                .session_json,
            ec)) {
      continue;
    }
    out.push_back(static_cast<int>(*n));
  }
  std::sort(out.begin(), out.end());
  return out;
}

bool SessionCompleted(const std::string& data_dir, const std::string& observer,
                      int session, const std::string& task) {
  const SessionPaths paths =
      MakeSessionPaths(data_dir, observer, session, task);
  const Result<std::string> text = ReadFile(paths.session_json);
  if (!text.ok()) return false;
  const Json j = Json::parse(*text, nullptr, false);
  return j.is_object() && j.value("status", "") == "completed";
}

struct Session::State {
  // Declared first, so released last: after the log is closed.
  FileLock lock;
  Protocol protocol;
  SessionOptions options;
  SessionPaths paths;
  int session = 0;
  int run = 1;
  TrialList list;
  std::vector<Condition> conditions;
  std::vector<Track> tracks;
  std::vector<std::unique_ptr<AdaptiveProcedure>> procedures;
  double refresh_hz = 60;
  Json json;
  DurableAppender log;

  size_t cursor = 0;  // next slot to consider
  int trials_done = 0;
  int trials_replayed = 0;
  int last_block = -1;  // block of the last logged trial; -1: none
  int trials_in_block = 0;
  int break_shown_at = -1;  // trials_done when the last break was shown
  bool instructions_shown = false;
  bool finished = false;
  std::optional<Trial> pending;

  // Moves the cursor past slots of staircases that have ended.
  void SkipEnded() {
    while (cursor < list.trials.size()) {
      const PlannedTrial& t = list.trials[cursor];
      if (t.practice || t.track < 0 ||
          procedures[static_cast<size_t>(t.track)]->Next()) {
        return;
      }
      ++cursor;
    }
  }

  Trial BuildTrial(const PlannedTrial& planned) const {
    const Condition& c = conditions[static_cast<size_t>(planned.condition - 1)];
    Trial t;
    t.number = trials_done + 1;
    t.slot = planned.slot;
    t.block = planned.block;
    t.practice = planned.practice;
    t.design = protocol.design;
    t.condition = planned.condition;
    std::optional<double> s = planned.s;
    if (!planned.practice && planned.track >= 0) {
      t.staircase = tracks[static_cast<size_t>(planned.track)].id;
      s = procedures[static_cast<size_t>(planned.track)]->Next();
      RELIEF_CHECK(s.has_value(), "a trial of an ended staircase");
    }
    const IntervalLevels levels = LevelsOfTrial(protocol, c, s);
    t.s = levels.test_s;
    t.reference_s = levels.reference_s;
    t.test = MakeStimulusSpec(protocol, c, c.test_mode, t.s.value_or(0),
                              planned.test_offset);
    t.reference =
        MakeStimulusSpec(protocol, c, c.reference_mode,
                         t.reference_s.value_or(0), planned.reference_offset);
    t.layout = protocol.layout;
    t.test_interval = planned.test_interval;
    const TimingSettings& tm = protocol.timing;
    t.timing.refresh_hz = refresh_hz;
    t.timing.fixation_frames = tm.fixation.Frames(refresh_hz);
    t.timing.stimulus_frames =
        tm.stimulus ? tm.stimulus->Frames(refresh_hz) : 0;
    t.timing.isi_frames =
        protocol.layout == Layout::kSequential ? tm.isi.Frames(refresh_hz) : 0;
    t.timing.iti_frames = tm.iti.Frames(refresh_hz);
    t.timing.response_timeout_frames =
        tm.response_timeout ? tm.response_timeout->Frames(refresh_hz) : 0;
    t.keys = {protocol.response.keys[0], protocol.response.keys[1]};
    return t;
  }

  // Books a logged trial: staircases, counters, cursor.
  void Apply(const Trial& t, std::optional<bool> chose_test) {
    const PlannedTrial& planned = list.trials[cursor];
    if (!planned.practice && planned.track >= 0 && chose_test && t.s) {
      procedures[static_cast<size_t>(planned.track)]->AddResponse(*t.s,
                                                                  *chose_test);
    }
    ++trials_done;
    ++cursor;
    if (t.block != last_block) {
      last_block = t.block;
      trials_in_block = 0;
    }
    ++trials_in_block;
  }

  bool SyncPerBlock() const {
    return options.log_sync == SessionOptions::LogSync::kEveryBlock;
  }

  std::string WriteJson() {
    // The log reaches the disk before the session file counts its rows.
    if (SyncPerBlock() && log.is_open()) {
      const Status synced = log.Sync();
      if (!synced.ok()) return synced.message();
    }
    json["trials_logged"] = trials_done;
    return WriteFileAtomic(paths.session_json, json.dump(2) + "\n").message();
  }

  // Opening (Session::Open): the members above from the protocol and
  // options; then the session to resume, or a new one.
  void Init(const Protocol& p, const SessionOptions& o);
  SessionOpen OpenToResume();
  SessionOpen OpenNew();
  // Takes session `number`'s lock (creating the subject folder for it),
  // waiting up to `wait_ms`; sets `session` and `paths`.
  Status Lock(int number, int wait_ms);
  SessionOpen LockFailure(const Status& status) const;
  // Resumes the locked session, whose session file exists: checks it,
  // reloads the trial list, replays the log, starts a new run.
  SessionOpen Resume();
  Status LoadSessionJson();
  Status LoadTrialList();
  Result<LogTable> OpenLogToResume(const std::string& label);
  // Replays every logged trial; the highest run number seen.
  Result<int> Replay(const LogTable& table);
  Status CheckPlannedColumns(const std::vector<std::string>& fields,
                             const Trial& trial,
                             const std::string& where) const;
  Result<std::optional<bool>> ReplayedChoice(const LogTable& table, size_t row,
                                             const Trial& trial,
                                             const std::string& where);
  // Begins the locked session: stages its files, renames them into place.
  SessionOpen Create();
  Json NewSessionJson(uint64_t seed) const;
  Status WriteStaged();

  Json RunEntry() const {
    Json r;
    r["run"] = run;
    r["started"] = UtcNow();
    r["ended"] = nullptr;
    r["status"] = "running";
    r["first_trial"] = trials_done + 1;
    r["software_version"] = options.software_version;
    r["renderer"] = options.renderer;
    r["screen"] = options.screen;
    r["refresh_hz"] = refresh_hz;
    r["timing"] = options.timing;
    return r;
  }
};

Session::Session(std::unique_ptr<State> state) : state_(std::move(state)) {}
Session::~Session() {
  // A run that ends without Next() reaching the end or Quit() (an error)
  // still leaves every written row on the disk.
  if (state_->SyncPerBlock() && state_->log.is_open()) {
    state_->log.Sync().IgnoreError();
  }
}

const Protocol& Session::protocol() const { return state_->protocol; }
const TrialList& Session::trial_list() const { return state_->list; }
const SessionPaths& Session::paths() const { return state_->paths; }
int Session::session_number() const { return state_->session; }
int Session::run() const { return state_->run; }
int Session::trials_done() const { return state_->trials_done; }
int Session::trials_replayed() const { return state_->trials_replayed; }
bool Session::finished() const { return state_->finished; }

SessionOpen Session::Open(const Protocol& protocol,
                          const SessionOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) return Failure(StatusCode::kInvalidInput, why);
  if (const Status dataset = CheckDatasetFiles(options.data_dir);
      !dataset.ok()) {
    return Failure(dataset);
  }
  auto state = std::make_unique<State>();
  state->Init(protocol, options);
  SessionOpen out = options.resume ? state->OpenToResume() : state->OpenNew();
  if (out.code == StatusCode::kOk)
    out.session.reset(new Session(std::move(state)));
  return out;
}

void Session::State::Init(const Protocol& p, const SessionOptions& o) {
  protocol = p;
  options = o;
  conditions = Conditions(p);
  tracks = Tracks(p);
  for (const Track& track : tracks) {
    procedures.push_back(MakeProcedure(p, track.start));
  }
  refresh_hz = o.refresh_hz.value_or(p.display.refresh_hz);
}

Status Session::State::Lock(int number, int wait_ms) {
  session = number;
  paths = MakeSessionPaths(options.data_dir, options.observer, number,
                           protocol.experiment.task);
  std::error_code ec;
  fs::create_directories(paths.subject_dir, ec);
  if (ec) {
    return Status::IoError("cannot create " + paths.subject_dir + ": " +
                           ec.message());
  }
  return lock.Acquire(LockPath(paths, number), wait_ms);
}

SessionOpen Session::State::LockFailure(const Status& status) const {
  if (!lock.busy()) return Failure(status);
  const std::string holder = lock.holder().empty() ? "" : ", " + lock.holder();
  return Failure(StatusCode::kIoError, SessionLabel(options.observer, session) +
                                           " under " + options.data_dir +
                                           " is in use by another process" +
                                           holder + " (wait for it to end)");
}

SessionOpen Session::State::OpenToResume() {
  const std::string& task = protocol.experiment.task;
  // Every session first, then this task's: a session appears whole (one
  // rename), so one that another process begins between the two scans is
  // in the second and resumed, never skipped for the number after it (the
  // other order began a second session beside it).
  const std::vector<int> all =
      ExistingSessions(options.data_dir, options.observer);
  const std::vector<int> of_task =
      ExistingSessions(options.data_dir, options.observer, task);
  std::optional<int> number = options.session;
  if (!number && !of_task.empty()) number = of_task.back();
  if (!number && options.create_if_missing) {
    // Begin the next free one, waiting for its lock: a process that is
    // beginning that same session now is waited for, then resumed.
    number = all.empty() ? 1 : all.back() + 1;
  }
  if (!number) {
    return Failure(StatusCode::kInvalidInput,
                   "observer " + options.observer + " has no session of task " +
                       task + " under " + options.data_dir + " to resume");
  }
  const SessionPaths wanted =
      MakeSessionPaths(options.data_dir, options.observer, *number, task);
  const std::string missing =
      "no " + SessionLabel(options.observer, *number) + " under " +
      options.data_dir + " to resume (missing " + wanted.session_json + ")";
  std::error_code ec;
  if (!options.create_if_missing && !fs::exists(wanted.session_json, ec)) {
    return Failure(StatusCode::kInvalidInput, missing);
  }
  const Status locked = Lock(*number, options.lock_wait_ms);
  if (!locked.ok()) return LockFailure(locked);
  // Decided under the lock: the session may have been begun or finished by
  // another process meanwhile.
  if (fs::exists(paths.session_json, ec)) return Resume();
  if (!options.create_if_missing) {
    return Failure(StatusCode::kInvalidInput, missing);
  }
  return Create();
}

SessionOpen Session::State::OpenNew() {
  // The session asked for, or the next free number (skipping numbers
  // another process holds or has just taken).
  if (options.session) {
    const Status locked = Lock(*options.session, options.lock_wait_ms);
    if (!locked.ok()) return LockFailure(locked);
    return Create();
  }
  const std::vector<int> existing =
      ExistingSessions(options.data_dir, options.observer);
  int number = existing.empty() ? 1 : existing.back() + 1;
  for (int tries = 0;; ++tries, ++number) {
    const Status locked = Lock(number, 0);
    std::error_code ec;
    if (locked.ok() && !fs::exists(paths.session_dir, ec)) break;
    if (!locked.ok() && !lock.busy()) return LockFailure(locked);
    if (tries >= 1000 || number >= 1000000) {
      return Failure(StatusCode::kIoError,
                     "no free session number for observer " + options.observer +
                         " under " + options.data_dir);
    }
  }
  return Create();
}

SessionOpen Session::State::Resume() {
  const std::string label = SessionLabel(options.observer, session);
  if (const Status loaded = LoadSessionJson(); !loaded.ok()) {
    return Failure(loaded);
  }
  if (json.value("status", "") == "completed") {
    SessionOpen done =
        Failure(StatusCode::kInvalidInput,
                "cannot resume " + label + ": it is already complete");
    done.already_complete = true;
    done.session_number = session;
    return done;
  }
  const std::string model_then = json["observer_model"].is_string()
                                     ? json["observer_model"].get<std::string>()
                                     : "";
  if (model_then != options.observer_model) {
    return Failure(StatusCode::kInvalidInput,
                   "cannot resume " + label +
                       ": it began with observer model '" + model_then +
                       "', not '" + options.observer_model + "'");
  }
  // Leftovers of an atomic write that a kill interrupted.
  RemoveStaleTemporaries(paths.session_json);
  if (const Status loaded = LoadTrialList(); !loaded.ok()) {
    return Failure(loaded);
  }
  Result<LogTable> logged = OpenLogToResume(label);
  if (!logged.ok()) return Failure(logged.status());
  Result<int> max_run = Replay(*logged);
  if (!max_run.ok()) return Failure(max_run.status());
  trials_replayed = trials_done;
  run = *max_run + 1;
  for (Json& r : json["runs"]) {
    if (r.is_object() && r.value("status", "") == "running") {
      r["status"] = "interrupted";
    }
  }
  json["status"] = "running";
  json["runs"].push_back(RunEntry());
  std::string error = WriteJson();
  if (error.empty()) error = UpdateDatasetFiles(protocol, options);
  if (!error.empty()) return Failure(StatusCode::kIoError, error);
  return SessionOpen{};
}

Status Session::State::LoadSessionJson() {
  const std::string label = SessionLabel(options.observer, session);
  Result<std::string> text = ReadFile(paths.session_json);
  if (!text.ok()) return Status::InvalidInput(text.status().message());
  json = Json::parse(*text, nullptr, false);
  if (!json.is_object() || !json.contains("protocol") ||
      !json["protocol"].is_object() || !json.contains("runs") ||
      !json["runs"].is_array() || !json.contains("trial_list_seed") ||
      !json["trial_list_seed"].is_number_unsigned()) {
    return Status::InvalidInput(paths.session_json +
                                ": not a relief session file");
  }
  const std::string then = json["protocol"].value("sha256", "");
  if (then != protocol.sha256) {
    return Status::InvalidInput(
        "cannot resume " + label + ": the protocol " + protocol.file +
        " changed since the session began (sha256 " + then.substr(0, 12) +
        "... then, " + protocol.sha256.substr(0, 12) +
        "... now); start a new session instead");
  }
  return Status::Ok();
}

Status Session::State::LoadTrialList() {
  const uint64_t seed = json["trial_list_seed"].get<uint64_t>();
  Result<std::string> text = ReadFile(paths.trial_list_tsv);
  if (!text.ok()) return Status::InvalidInput(text.status().message());
  TrialListParse parsed = ParseTrialList(*text, protocol, seed);
  if (!parsed.list) {
    return Status::InvalidInput(paths.trial_list_tsv + ": " + parsed.error);
  }
  list = std::move(*parsed.list);
  return Status::Ok();
}

Result<LogTable> Session::State::OpenLogToResume(const std::string& label) {
  // Lock the log before reading it, so no other writer can append to it.
  std::string error = log.Open(paths.log_tsv, options.lock_wait_ms).message();
  if (!error.empty()) {
    return Status::IoError("cannot resume " + label + ": " + error);
  }
  size_t removed = 0;
  error = TruncateTornLine(paths.log_tsv, &removed).message();
  if (!error.empty()) return Status::IoError(error);
  // The log of a long session may exceed the text-file limit.
  Result<std::string> text = ReadFile(paths.log_tsv, int64_t{1} << 40);
  if (!text.ok()) return Status::InvalidInput(text.status().message());
  LogRead read = ParseLog(*text);
  if (!read.table) {
    return Status::InvalidInput(paths.log_tsv + ": " + read.error);
  }
  if (read.table->header != LogColumns()) {
    return Status::InvalidInput(paths.log_tsv + ": unexpected header");
  }
  return std::move(*read.table);
}

Result<int> Session::State::Replay(const LogTable& table) {
  // Every logged trial goes through the same state machine as a new one.
  int max_run = 0;
  for (const Json& r : json["runs"]) {
    if (r.is_object() && r.contains("run") && r["run"].is_number_integer()) {
      max_run = std::max(max_run, r["run"].get<int>());
    }
  }
  for (size_t row = 0; row < table.rows.size(); ++row) {
    const std::string where =
        paths.log_tsv + ": line " + std::to_string(row + 2);
    SkipEnded();
    if (cursor >= list.trials.size()) {
      return Status::InvalidInput(where +
                                  ": more trials than the trial list has");
    }
    const Trial trial = BuildTrial(list.trials[cursor]);
    RELIEF_RETURN_IF_ERROR(CheckPlannedColumns(table.rows[row], trial, where));
    RELIEF_ASSIGN_OR_RETURN(const std::optional<bool> chose_test,
                            ReplayedChoice(table, row, trial, where));
    const auto run_number = ::relief::ParseInteger(table.Get(row, "run"));
    if (!run_number || *run_number < 1) {
      return Status::InvalidInput(where + ": bad run '" +
                                  table.Get(row, "run") + "'");
    }
    max_run = std::max(max_run, static_cast<int>(*run_number));
    Apply(trial, chose_test);
  }
  return max_run;
}

Status Session::State::CheckPlannedColumns(
    const std::vector<std::string>& fields, const Trial& trial,
    const std::string& where) const {
  const std::vector<std::string>& columns = LogColumns();
  const std::vector<std::string> expected =
      ::relief::Split(FormatLogRow(trial, TrialOutcome{}), '\t');
  for (size_t c = 0; c < columns.size(); ++c) {
    if (std::find(kOutcomeColumns.begin(), kOutcomeColumns.end(), columns[c]) !=
        kOutcomeColumns.end()) {
      continue;
    }
    std::string want = expected[c];
    if (!want.empty() && want.back() == '\n') want.pop_back();
    if (fields[c] != want) {
      return Status::InvalidInput(where + ": column " + columns[c] + " is '" +
                                  fields[c] + "' but the trial list gives '" +
                                  want + "'");
    }
  }
  return Status::Ok();
}

Result<std::optional<bool>> Session::State::ReplayedChoice(
    const LogTable& table, size_t row, const Trial& trial,
    const std::string& where) {
  const std::string& chose = table.Get(row, "chose_test");
  const std::string& key = table.Get(row, "response");
  if (chose == "1" || chose == "0") {
    const bool chose_test = chose == "1";
    const std::string& want = trial.keys[static_cast<size_t>(
        chose_test ? trial.test_interval : 1 - trial.test_interval)];
    if (key != want) {
      return Status::InvalidInput(where + ": response '" + key +
                                  "' does not give chose_test " + chose);
    }
    return std::optional<bool>(chose_test);
  }
  if (chose != "n/a" || key != "n/a") {
    return Status::InvalidInput(where + ": bad chose_test '" + chose + "'");
  }
  return std::optional<bool>();
}

SessionOpen Session::State::Create() {
  const std::string label = SessionLabel(options.observer, session);
  std::error_code ec;
  if (fs::exists(paths.session_dir, ec)) {
    return Failure(
        StatusCode::kInvalidInput,
        label + " already exists under " + options.data_dir +
            " (resume it with --resume, or choose another --session)");
  }
  const uint64_t seed =
      SessionSeed(protocol.experiment.seed, options.observer, session);
  list = GenerateTrialList(protocol, seed);
  json = NewSessionJson(seed);
  if (const Status staged = WriteStaged(); !staged.ok()) {
    return Failure(staged);
  }
  std::string error = UpdateDatasetFiles(protocol, options);
  if (!error.empty()) {
    return Failure(
        StatusCode::kIoError,
        error + " (" + label + " was created: continue it with --resume)");
  }
  error = log.Open(paths.log_tsv).message();
  if (!error.empty()) return Failure(StatusCode::kIoError, error);
  return SessionOpen{};
}

Json Session::State::NewSessionJson(uint64_t seed) const {
  Json j = Json::object();
  j["Name"] = "relief session";
  j["schema"] = 1;
  j["task"] = protocol.experiment.task;
  j["observer"] = options.observer;
  j["session"] = session;
  j["status"] = "running";
  j["software"] = {{"name", "relief"}, {"version", options.software_version}};
  j["protocol"] = {{"file", protocol.file},
                   {"directory", protocol.directory},
                   {"sha256", protocol.sha256},
                   {"text", protocol.text}};
  j["design"] = std::string(DesignName(protocol.design));
  j["seed"] = protocol.experiment.seed;
  j["trial_list_seed"] = seed;
  j["trials_planned"] = list.trials.size();
  j["observer_model"] = options.observer_model.empty()
                            ? Json(nullptr)
                            : Json(options.observer_model);
  j["started"] = UtcNow();
  j["ended"] = nullptr;
  j["trials_logged"] = 0;
  j["runs"] = Json::array({RunEntry()});
  return j;
}

Status Session::State::WriteStaged() {
  // Everything is staged in a hidden folder, then renamed into place whole.
  const std::string staged_dir =
      paths.subject_dir + "/.ses-" + std::to_string(session) + ".partial";
  std::error_code ec;
  fs::remove_all(staged_dir, ec);
  auto staged = [&](const std::string& path) {
    return staged_dir + path.substr(paths.session_dir.size());
  };
  fs::create_directories(staged(paths.beh_dir), ec);
  if (ec) {
    return Status::IoError("cannot create " + staged(paths.beh_dir) + ": " +
                           ec.message());
  }
  const std::pair<std::string, std::string> files[] = {
      {paths.trial_list_tsv, FormatTrialList(list, protocol)},
      {paths.sidecar_json, SidecarJson(protocol)},
      {paths.log_tsv, LogHeader()},
      {paths.session_json, json.dump(2) + "\n"}};
  // The staged folder is this process's alone (under the lock): each file
  // is written in place and fsynced, then the two folders once each.
  for (const auto& [path, content] : files) {
    const Status written = WriteNewFile(staged(path), content);
    if (!written.ok()) {
      fs::remove_all(staged_dir, ec);
      return Status::IoError(written.message());
    }
  }
  std::string error = SyncDirectory(staged(paths.beh_dir)).message();
  if (error.empty()) error = SyncDirectory(staged_dir).message();
  if (error.empty() &&
      std::rename(staged_dir.c_str(), paths.session_dir.c_str()) != 0) {
    error = "cannot rename " + staged_dir + " to " + paths.session_dir + ": " +
            std::strerror(errno);
  }
  if (error.empty()) error = SyncDirectory(paths.subject_dir).message();
  if (!error.empty()) {
    fs::remove_all(staged_dir, ec);
    return Status::IoError(error);
  }
  return Status::Ok();
}

Event Session::Next() {
  State& s = *state_;
  Event e;
  e.trials_planned = static_cast<int>(s.list.trials.size());
  e.trials_done = s.trials_done;
  if (s.pending) {
    e.kind = EventKind::kTrial;
    e.trial = s.pending;
    return e;
  }
  if (!s.finished) s.SkipEnded();
  if (s.finished || s.cursor >= s.list.trials.size()) {
    e.kind = EventKind::kFinished;
    e.text = s.protocol.instructions.end_text;
    if (!s.finished) {
      s.finished = true;
      const std::string now = UtcNow();
      s.json["status"] = "completed";
      s.json["ended"] = now;
      Json& run = s.json["runs"].back();
      run["status"] = "completed";
      run["ended"] = now;
      e.error = s.WriteJson();
      s.log.Close();
    }
    return e;
  }
  if (!s.instructions_shown) {
    s.instructions_shown = true;
    e.kind = EventKind::kInstructions;
    e.text = s.protocol.instructions.text;
    return e;
  }
  const PlannedTrial& planned = s.list.trials[s.cursor];
  if (s.last_block >= 0 && s.break_shown_at != s.trials_done) {
    const bool new_block = planned.block != s.last_block;
    const bool every = s.protocol.break_every > 0 && !new_block &&
                       s.trials_in_block % s.protocol.break_every == 0;
    if (new_block || every) {
      s.break_shown_at = s.trials_done;
      e.kind = EventKind::kBreak;
      e.text = s.last_block == 0 ? s.protocol.instructions.practice_end_text
                                 : s.protocol.instructions.break_text;
      return e;
    }
  }
  s.pending = s.BuildTrial(planned);
  e.kind = EventKind::kTrial;
  e.trial = s.pending;
  return e;
}

std::string Session::Record(const Response& response) {
  State& s = *state_;
  if (!s.pending) return "no trial is waiting for a response";
  const Trial& trial = *s.pending;
  TrialOutcome outcome;
  if (response.key) {
    if (*response.key == trial.keys[static_cast<size_t>(trial.test_interval)]) {
      outcome.chose_test = true;
    } else if (*response.key ==
               trial.keys[static_cast<size_t>(1 - trial.test_interval)]) {
      outcome.chose_test = false;
    } else {
      return "key '" + *response.key + "' is not a response key ('" +
             trial.keys[0] + "', '" + trial.keys[1] + "')";
    }
    outcome.key = response.key;
    outcome.response_time_s = response.response_time_s;
  }
  outcome.onset_s = response.onset_s;
  outcome.run = s.run;
  outcome.dropped_frames = response.dropped_frames;
  outcome.timing = s.options.timing;
  outcome.test_contrast = response.test_contrast;
  outcome.reference_contrast = response.reference_contrast;
  const Durability durability =
      s.SyncPerBlock() ? Durability::kNoSync : Durability::kSync;
  const std::string error =
      s.log.Append(FormatLogRow(trial, outcome), durability).message();
  if (!error.empty()) return error;
  const int block = trial.block;
  s.Apply(trial, outcome.chose_test);
  s.pending.reset();
  if (s.SyncPerBlock() && (s.cursor >= s.list.trials.size() ||
                           s.list.trials[s.cursor].block != block)) {
    // The end of a block (the end of the run syncs in WriteJson).
    return s.log.Sync().message();
  }
  return "";
}

std::string Session::Quit() {
  State& s = *state_;
  if (s.finished) return "";
  const std::string now = UtcNow();
  s.json["status"] = "quit";
  Json& run = s.json["runs"].back();
  run["status"] = "quit";
  run["ended"] = now;
  s.finished = true;
  const std::string error = s.WriteJson();
  s.log.Close();
  return error;
}

Status Session::AnnotateRun(const std::string& key, const std::string& json) {
  State& s = *state_;
  Json value = Json::parse(json, nullptr, false);
  if (value.is_discarded()) {
    return Status::InvalidInput("run annotation '" + key + "' is not JSON");
  }
  s.json["runs"].back()[key] = std::move(value);
  const std::string error = s.WriteJson();
  return error.empty() ? Status::Ok() : Status::IoError(error);
}

}  // namespace relief::protocols
