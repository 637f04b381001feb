#include "relief/protocols/frame_record.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <map>

#include "relief/base/format.h"
#include "relief/base/text.h"
#include "relief/protocols/data_log.h"

namespace relief::protocols {

namespace {

using Json = nlohmann::ordered_json;

constexpr std::pair<FrameContent, std::string_view> kNames[] = {
    {FrameContent::kSyncTest, "sync_test"},
    {FrameContent::kInstructions, "instructions"},
    {FrameContent::kBreak, "break"},
    {FrameContent::kPause, "pause"},
    {FrameContent::kEnd, "end"},
    {FrameContent::kFixation, "fixation"},
    {FrameContent::kSideBySide, "side_by_side"},
    {FrameContent::kInterval1, "interval1"},
    {FrameContent::kIsi, "isi"},
    {FrameContent::kInterval2, "interval2"},
    {FrameContent::kBlank, "blank"},
    {FrameContent::kIti, "iti"},
};

constexpr char kHeader[] = "frame\trun\ttime\tmissed\ttrial\tcontent\n";

// A frame of a trial presentation (not its ITI).
bool InPresentation(const Frame& f, int run, int trial) {
  return f.run == run && f.trial == trial && f.content != FrameContent::kIti;
}

}  // namespace

const std::vector<FrameContent>& FrameContents() {
  static const std::vector<FrameContent> kAll = [] {
    std::vector<FrameContent> all;
    for (const auto& [c, name] : kNames) all.push_back(c);
    return all;
  }();
  return kAll;
}

std::string_view FrameContentName(FrameContent content) {
  for (const auto& [c, name] : kNames) {
    if (c == content) return name;
  }
  return "blank";
}

std::optional<FrameContent> ParseFrameContent(std::string_view name) {
  for (const auto& [c, n] : kNames) {
    if (n == name) return c;
  }
  return std::nullopt;
}

bool ShowsStimulus(FrameContent content) {
  return content == FrameContent::kSideBySide ||
         content == FrameContent::kInterval1 ||
         content == FrameContent::kInterval2;
}

std::string FrameRecordHeader() { return kHeader; }

std::string FormatFrameRow(const Frame& f) {
  std::string row = std::to_string(f.frame);
  row += '\t';
  row += std::to_string(f.run);
  row += '\t';
  row += FormatNumber(f.time_s);
  row += '\t';
  row += std::to_string(f.missed);
  row += '\t';
  row += f.trial > 0 ? std::to_string(f.trial) : "n/a";
  row += '\t';
  row += FrameContentName(f.content);
  row += '\n';
  return row;
}

Result<std::vector<Frame>> ParseFrameRecord(std::string_view text,
                                            const std::string& path) {
  if (text.substr(0, sizeof kHeader - 1) != kHeader) {
    return Status::InvalidInput(
        path + ": not a frame record (header " +
        EscapeOneLine(text.substr(0, std::min<size_t>(text.find('\n'), 80))) +
        ")");
  }
  if (text.back() != '\n') {
    return Status::InvalidInput(path + ": the last line has no newline");
  }
  std::vector<Frame> frames;
  size_t start = sizeof kHeader - 1;
  int64_t line = 1;
  while (start < text.size()) {
    ++line;
    const size_t end = text.find('\n', start);
    const std::vector<std::string> f =
        Split(text.substr(start, end - start), '\t');
    start = end + 1;
    auto bad = [&](const std::string& what) {
      return Status::InvalidInput(path + ": line " + std::to_string(line) +
                                  ": " + what);
    };
    if (f.size() != 6) {
      return bad(std::to_string(f.size()) + " fields, the header 6");
    }
    Frame frame;
    const auto number = ParseInteger(f[0]);
    const auto run = ParseInteger(f[1]);
    const auto time = ParseDouble(f[2]);
    const auto missed = ParseInteger(f[3]);
    const auto trial =
        f[4] == "n/a" ? std::optional<long long>(0) : ParseInteger(f[4]);
    const auto content = ParseFrameContent(f[5]);
    if (!number || *number < 1) return bad("bad frame '" + f[0] + "'");
    if (!run || *run < 1 || *run > 1000000) {
      return bad("bad run '" + f[1] + "'");
    }
    if (!time || !std::isfinite(*time)) return bad("bad time '" + f[2] + "'");
    if (!missed || *missed < 0 || *missed > 1000000000) {
      return bad("bad missed '" + f[3] + "'");
    }
    if (!trial || *trial < 0 || *trial > 1000000000 ||
        (f[4] != "n/a" && *trial == 0)) {
      return bad("bad trial '" + f[4] + "'");
    }
    if (!content) return bad("unknown content '" + f[5] + "'");
    frame.frame = *number;
    frame.run = static_cast<int>(*run);
    frame.time_s = *time;
    frame.missed = static_cast<int>(*missed);
    frame.trial = static_cast<int>(*trial);
    frame.content = *content;
    frames.push_back(frame);
  }
  return frames;
}

Result<std::unique_ptr<FrameRecordWriter>> FrameRecordWriter::Open(
    const std::string& path, bool resume) {
  std::unique_ptr<FrameRecordWriter> w(new FrameRecordWriter());
  w->path_ = path;
  const bool exists = CheckRegularFile(path).ok();
  if (!resume || !exists) {
    RELIEF_RETURN_IF_ERROR(WriteFileAtomic(path, kHeader));
    RELIEF_RETURN_IF_ERROR(w->file_.Open(path));
    return w;
  }
  // Lock first, so that nobody appends while it is read.
  RELIEF_RETURN_IF_ERROR(w->file_.Open(path));
  size_t removed = 0;
  RELIEF_RETURN_IF_ERROR(TruncateTornLine(path, &removed));
  RELIEF_ASSIGN_OR_RETURN(const std::string text,
                          ReadFile(path, int64_t{1} << 40));
  if (text.empty()) {
    // A record cut before its header was whole: start it again.
    RELIEF_RETURN_IF_ERROR(w->file_.Append(kHeader));
    return w;
  }
  RELIEF_ASSIGN_OR_RETURN(const std::vector<Frame> frames,
                          ParseFrameRecord(text, path));
  if (!frames.empty()) w->last_frame_ = frames.back().frame;
  return w;
}

int64_t FrameRecordWriter::Add(Frame frame) {
  frame.frame = ++last_frame_;
  pending_ += FormatFrameRow(frame);
  return frame.frame;
}

Status FrameRecordWriter::Flush() {
  if (pending_.empty()) return Status::Ok();
  RELIEF_RETURN_IF_ERROR(file_.Append(pending_));
  pending_.clear();
  return Status::Ok();
}

std::optional<std::pair<size_t, size_t>> LastPresentation(
    const std::vector<Frame>& frames, int run, int trial) {
  size_t i = frames.size();
  while (i > 0 && !InPresentation(frames[i - 1], run, trial)) --i;
  if (i == 0) return std::nullopt;
  const size_t last = i - 1;
  size_t first = last;
  while (first > 0 && InPresentation(frames[first - 1], run, trial)) --first;
  return std::make_pair(first, last);
}

RunFrameSummary SummarizeRun(const std::vector<Frame>& frames, int run,
                             const std::vector<int>& logged_trials) {
  RunFrameSummary s;
  s.run = run;
  std::vector<double> intervals;
  const Frame* previous = nullptr;
  for (const Frame& f : frames) {
    if (f.run != run) continue;
    ++s.frames;
    s.missed += f.missed;
    if (previous != nullptr && f.missed == 0) {
      intervals.push_back(f.time_s - previous->time_s);
    }
    previous = &f;
  }
  if (intervals.size() >= 2) {
    double mean = 0;
    for (double v : intervals) mean += v;
    mean /= double(intervals.size());
    double ss = 0;
    for (double v : intervals) ss += (v - mean) * (v - mean);
    if (mean > 0) s.measured_refresh_hz = 1.0 / mean;
    s.interval_sd_ms = std::sqrt(ss / double(intervals.size() - 1)) * 1e3;
  }
  for (int trial : logged_trials) {
    int dropped = 0;
    if (const auto p = LastPresentation(frames, run, trial)) {
      for (size_t i = p->first + 1; i <= p->second; ++i) {
        dropped += frames[i].missed;
      }
    }
    s.dropped_per_trial.emplace_back(trial, dropped);
  }
  return s;
}

std::string RunFrameSummaryJson(const RunFrameSummary& s) {
  Json j;
  j["frames"] = s.frames;
  j["measured_refresh_hz"] =
      s.measured_refresh_hz ? Json(*s.measured_refresh_hz) : Json(nullptr);
  j["interval_sd_ms"] =
      s.interval_sd_ms ? Json(*s.interval_sd_ms) : Json(nullptr);
  j["missed_refreshes"] = s.missed;
  Json per = Json::object();
  for (const auto& [trial, dropped] : s.dropped_per_trial) {
    per[std::to_string(trial)] = dropped;
  }
  j["dropped_frames_per_trial"] = per;
  return j.dump();
}

namespace {

// The frames each phase of a trial is asked to last, as the runner counts
// them (at least one frame for each stimulus interval).
struct Expected {
  int fixation = 0, stimulus = 0, isi = 0, iti = 0, timeout = 0;
  bool sequential = false;
};

Expected ExpectedFrames(const Protocol& protocol, double refresh_hz,
                        const std::optional<ObserverModel>& model) {
  const TimingSettings& tm = protocol.timing;
  auto wait = [&](int frames) {
    return model ? SimulatedWaitFrames(*model, frames) : frames;
  };
  Expected e;
  e.sequential = protocol.layout == Layout::kSequential;
  e.fixation = wait(tm.fixation.Frames(refresh_hz));
  e.stimulus = wait(tm.stimulus ? tm.stimulus->Frames(refresh_hz) : 0);
  e.isi = e.sequential ? wait(tm.isi.Frames(refresh_hz)) : 0;
  e.iti = wait(tm.iti.Frames(refresh_hz));
  e.timeout =
      wait(tm.response_timeout ? tm.response_timeout->Frames(refresh_hz) : 0);
  return e;
}

std::string Plural(int64_t n, const char* what) {
  return std::to_string(n) + " " + what + (n == 1 ? "" : "s");
}

// Checks one presentation frames[first..last] of a trial; appends problems.
void CheckPresentation(const std::vector<Frame>& frames, size_t first,
                       size_t last, const Expected& e, double onset,
                       int dropped, const std::string& who,
                       std::vector<std::string>* problems) {
  // The phases in order and how many frames each lasted.
  std::vector<std::pair<FrameContent, int>> phases;
  for (size_t i = first; i <= last; ++i) {
    if (phases.empty() || phases.back().first != frames[i].content) {
      phases.emplace_back(frames[i].content, 0);
    }
    ++phases.back().second;
  }
  const std::vector<FrameContent> order =
      e.sequential ? std::vector<FrameContent>{FrameContent::kFixation,
                                               FrameContent::kInterval1,
                                               FrameContent::kIsi,
                                               FrameContent::kInterval2,
                                               FrameContent::kBlank}
                   : std::vector<FrameContent>{FrameContent::kFixation,
                                               FrameContent::kSideBySide,
                                               FrameContent::kBlank};
  std::map<FrameContent, int> count;
  size_t at = 0;
  for (const auto& [content, n] : phases) {
    while (at < order.size() && order[at] != content) ++at;
    if (at == order.size()) {
      problems->push_back(who + ": " + std::string(FrameContentName(content)) +
                          " frames out of order");
      return;
    }
    count[content] = n;
  }
  auto expect = [&](FrameContent c, int want) {
    if (count[c] != want) {
      problems->push_back(who + ": " + std::string(FrameContentName(c)) + " " +
                          Plural(count[c], "frame") + ", the protocol asks " +
                          std::to_string(want));
    }
  };
  expect(FrameContent::kFixation, e.fixation);
  const FrameContent last_interval =
      e.sequential ? FrameContent::kInterval2 : FrameContent::kSideBySide;
  if (e.sequential) {
    expect(FrameContent::kInterval1, std::max(e.stimulus, 1));
    expect(FrameContent::kIsi, e.isi);
  }
  // The last interval lasts its frames unless the response cut it short;
  // the blank follows only a whole interval; until the response: no blank.
  const int shown = count[last_interval];
  const int blank = count[FrameContent::kBlank];
  if (shown < 1) {
    problems->push_back(who + ": no " +
                        std::string(FrameContentName(last_interval)) +
                        " frame");
  } else if (e.stimulus > 0 &&
             (shown > e.stimulus || (blank > 0 && shown != e.stimulus))) {
    problems->push_back(who + ": " +
                        std::string(FrameContentName(last_interval)) + " " +
                        Plural(shown, "frame") + ", the protocol asks " +
                        std::to_string(e.stimulus));
  } else if (e.stimulus == 0 && blank > 0) {
    problems->push_back(who + ": " + Plural(blank, "blank frame") +
                        " while the stimulus was to stay until the response");
  }
  if (e.timeout > 0 && shown + blank > e.timeout + 1) {
    problems->push_back(who + ": " + Plural(shown + blank, "frame") +
                        " after the last onset, past the response timeout of " +
                        std::to_string(e.timeout));
  }
  // The onset: the first stimulus frame's time, exactly the log's.
  for (size_t i = first; i <= last; ++i) {
    if (!ShowsStimulus(frames[i].content)) continue;
    if (std::abs(frames[i].time_s - onset) > 1e-9) {
      problems->push_back(who + ": onset " + FormatNumber(onset) +
                          " s in the log, the first stimulus frame (frame " +
                          std::to_string(frames[i].frame) + ") at " +
                          FormatNumber(frames[i].time_s) + " s");
    }
    break;
  }
  int missed = 0;
  for (size_t i = first + 1; i <= last; ++i) missed += frames[i].missed;
  if (missed != dropped) {
    problems->push_back(who + ": dropped_frames " + std::to_string(dropped) +
                        " in the log, " + std::to_string(missed) +
                        " missed refreshes in the record");
  }
}

std::string Sibling(const std::string& log_tsv, const std::string& suffix) {
  const std::string tail = "_beh.tsv";
  if (log_tsv.size() < tail.size() ||
      log_tsv.compare(log_tsv.size() - tail.size(), tail.size(), tail) != 0) {
    return "";
  }
  return log_tsv.substr(0, log_tsv.size() - tail.size()) + suffix;
}

// What the session file says that a timing check needs.
struct SessionFacts {
  Protocol protocol;
  std::optional<ObserverModel> model;
  std::map<int, double> refresh;  // run -> refresh rate (Hz)
};

Result<SessionFacts> ReadSessionFacts(const std::string& session_json) {
  RELIEF_ASSIGN_OR_RETURN(const std::string session_text,
                          ReadFile(session_json, kMaxTextFileBytes, "session"));
  const Json session = Json::parse(session_text, nullptr, false);
  if (!session.is_object() || !session.contains("protocol") ||
      !session["protocol"].is_object() ||
      !session["protocol"].contains("text") ||
      !session["protocol"]["text"].is_string() || !session.contains("runs") ||
      !session["runs"].is_array()) {
    return Status::InvalidInput(session_json + ": not a relief session file");
  }
  LoadOptions load;
  load.require_assets = false;
  const std::string protocol_file =
      session["protocol"].value("file", std::string("protocol.toml"));
  LoadResult loaded = ParseProtocol(
      session["protocol"]["text"].get<std::string>(), protocol_file, load);
  if (!loaded.ok()) {
    return Status::InvalidInput(
        session_json + ": its protocol does not parse: " +
        (loaded.diagnostics.empty() ? std::string("invalid")
                                    : loaded.diagnostics.front().ToString()));
  }
  SessionFacts facts;
  facts.protocol = std::move(*loaded.protocol);
  if (session.contains("observer_model") &&
      session["observer_model"].is_string()) {
    const ModelParse parsed =
        ParseObserverModel(session["observer_model"].get<std::string>());
    if (!parsed.model) {
      return Status::InvalidInput(session_json +
                                  ": observer_model: " + parsed.error);
    }
    facts.model = parsed.model;
  }
  for (const Json& r : session["runs"]) {
    if (r.is_object() && r.contains("run") && r["run"].is_number_integer() &&
        r.contains("refresh_hz") && r["refresh_hz"].is_number()) {
      facts.refresh[r["run"].get<int>()] = r["refresh_hz"].get<double>();
    }
  }
  return facts;
}

// The record is whole: frames numbered 1, 2, ..., runs in order, time
// never going back within a run. The first problem only.
void CheckRecordIsWhole(const std::vector<Frame>& frames,
                        const std::string& frames_tsv,
                        std::vector<std::string>* problems) {
  for (size_t i = 0; i < frames.size(); ++i) {
    const Frame& f = frames[i];
    const std::string where =
        frames_tsv + ": line " + std::to_string(i + 2) + ": ";
    if (f.frame != static_cast<int64_t>(i) + 1) {
      problems->push_back(where + "frame " + std::to_string(f.frame) +
                          " where " + std::to_string(i + 1) +
                          " was due (frames lost or repeated)");
      return;
    }
    if (i > 0 && f.run < frames[i - 1].run) {
      problems->push_back(where + "run " + std::to_string(f.run) +
                          " after run " + std::to_string(frames[i - 1].run));
      return;
    }
    if (i > 0 && f.run == frames[i - 1].run &&
        f.time_s < frames[i - 1].time_s) {
      problems->push_back(where + "time goes back");
      return;
    }
  }
}

// The ITI of trial `t` of run `r`, whose presentation ended at frame
// `last`, unless the run ended in it.
void CheckIti(const std::vector<Frame>& frames, size_t last, int r, int t,
              const Expected& e, const std::string& who,
              std::vector<std::string>* problems) {
  int iti = 0;
  size_t after = last + 1;
  for (; after < frames.size() && frames[after].run == r; ++after) {
    if (frames[after].trial == t &&
        frames[after].content == FrameContent::kIti) {
      ++iti;
    } else if (frames[after].trial != 0 && frames[after].trial != t) {
      break;  // the next trial
    }
  }
  const bool ran_on = after < frames.size() && frames[after].run == r;
  if (iti > e.iti || (ran_on && iti != e.iti)) {
    problems->push_back(who + ": ITI " + Plural(iti, "frame") +
                        ", the protocol asks " + std::to_string(e.iti));
  }
}

// Each logged trial against its frames; the trials of each run into
// *logged, the log's timing verdict of each run into *timing_of_run.
Status CheckLoggedTrials(const LogTable& table, const std::string& log_tsv,
                         const std::vector<Frame>& frames,
                         const SessionFacts& facts, TimingCheck* check,
                         std::map<int, std::vector<int>>* logged,
                         std::map<int, std::string>* timing_of_run) {
  for (size_t row = 0; row < table.rows.size(); ++row) {
    const auto trial = ParseInteger(table.Get(row, "trial"));
    const auto run = ParseInteger(table.Get(row, "run"));
    const auto onset = ParseDouble(table.Get(row, "onset"));
    const auto dropped = ParseInteger(table.Get(row, "dropped_frames"));
    const std::string where =
        log_tsv + ": line " + std::to_string(row + 2) + ": ";
    if (!trial || !run || !onset || !dropped) {
      return Status::InvalidInput(where +
                                  "trial, run, onset or dropped_frames is "
                                  "missing or not a number");
    }
    const int r = static_cast<int>(*run), t = static_cast<int>(*trial);
    (*logged)[r].push_back(t);
    (*timing_of_run)[r] = table.Get(row, "timing");
    ++check->trials;
    const std::string who =
        "trial " + std::to_string(t) + " (run " + std::to_string(r) + ")";
    const auto hz = facts.refresh.find(r);
    if (hz == facts.refresh.end() || !(hz->second > 0)) {
      check->problems.push_back(who +
                                ": the session file has no refresh "
                                "rate for its run");
      continue;
    }
    const auto p = LastPresentation(frames, r, t);
    if (!p) {
      check->problems.push_back(who + ": no frames in the record");
      continue;
    }
    const Expected e = ExpectedFrames(facts.protocol, hz->second, facts.model);
    CheckPresentation(frames, p->first, p->second, e, *onset,
                      static_cast<int>(*dropped), who, &check->problems);
    CheckIti(frames, p->second, r, t, e, who, &check->problems);
  }
  return Status::Ok();
}

}  // namespace

Result<TimingCheck> CheckSessionTiming(const std::string& log_tsv) {
  TimingCheck check;
  check.log_tsv = log_tsv;
  check.frames_tsv = Sibling(log_tsv, "_frames.tsv");
  const std::string session_json = Sibling(log_tsv, "_session.json");
  if (check.frames_tsv.empty()) {
    return Status::InvalidInput(log_tsv +
                                ": not a trial log (its name must end in "
                                "_beh.tsv)");
  }
  RELIEF_ASSIGN_OR_RETURN(const std::string log_text,
                          ReadFile(log_tsv, int64_t{1} << 40, "trial log"));
  const LogRead log = ParseLog(log_text);
  if (!log.table) return Status::InvalidInput(log_tsv + ": " + log.error);
  if (!CheckRegularFile(check.frames_tsv).ok()) {
    return Status::InvalidInput(
        check.frames_tsv +
        ": no frame record (relief run writes one; relief simulate shows "
        "nothing)");
  }
  RELIEF_ASSIGN_OR_RETURN(
      const std::string frames_text,
      ReadFile(check.frames_tsv, int64_t{1} << 40, "frame record"));
  RELIEF_ASSIGN_OR_RETURN(const std::vector<Frame> frames,
                          ParseFrameRecord(frames_text, check.frames_tsv));
  RELIEF_ASSIGN_OR_RETURN(const SessionFacts facts,
                          ReadSessionFacts(session_json));

  check.frames = static_cast<int64_t>(frames.size());
  CheckRecordIsWhole(frames, check.frames_tsv, &check.problems);
  std::map<int, std::vector<int>> logged;  // run -> trials
  std::map<int, std::string> timing_of_run;
  RELIEF_RETURN_IF_ERROR(CheckLoggedTrials(*log.table, log_tsv, frames, facts,
                                           &check, &logged, &timing_of_run));
  std::vector<int> runs;
  for (const Frame& f : frames) {
    if (runs.empty() || runs.back() != f.run) runs.push_back(f.run);
  }
  for (int r : runs) {
    check.runs.push_back(SummarizeRun(frames, r, logged[r]));
    check.runs_timing.push_back(timing_of_run.count(r) ? timing_of_run[r]
                                                       : "n/a");
  }
  return check;
}

std::string TimingCheck::Report() const {
  std::string out = frames_tsv + ": " + Plural(frames, "frame") + " in " +
                    Plural(static_cast<int64_t>(runs.size()), "run") + "\n";
  for (size_t i = 0; i < runs.size(); ++i) {
    const RunFrameSummary& r = runs[i];
    int dropped = 0;
    for (const auto& [trial, d] : r.dropped_per_trial) dropped += d;
    out +=
        "  run " + std::to_string(r.run) + ": " + Plural(r.frames, "frame") +
        ", measured " +
        (r.measured_refresh_hz ? FormatFixed(*r.measured_refresh_hz, 3) + " Hz"
                               : std::string("n/a")) +
        ", interval SD " +
        (r.interval_sd_ms ? FormatFixed(*r.interval_sd_ms, 3) + " ms"
                          : std::string("n/a")) +
        ", " + std::to_string(r.missed) + " missed refresh" +
        (r.missed == 1 ? "" : "es") + ", " +
        Plural(static_cast<int64_t>(r.dropped_per_trial.size()), "trial") +
        " logged (" + std::to_string(dropped) + " dropped frames), timing " +
        runs_timing[i] + "\n";
  }
  if (ok()) {
    out += "ok: " + Plural(trials, "trial") +
           ": durations in frames as the protocol asks, onsets where the log "
           "says, dropped frames as logged; the record is whole\n";
  } else {
    out +=
        "FAILED: " + Plural(static_cast<int64_t>(problems.size()), "problem") +
        "\n";
    for (size_t i = 0; i < problems.size() && i < 20; ++i) {
      out += "  " + problems[i] + "\n";
    }
    if (problems.size() > 20) {
      out += "  ... and " + std::to_string(problems.size() - 20) + " more\n";
    }
  }
  return out;
}

}  // namespace relief::protocols
