#include "relief/protocols/session.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "protocols/internal/random.h"
#include "relief/protocols/simulate.h"
#include "tests/protocols/test_util.h"

namespace relief::protocols {
namespace {

namespace fs = std::filesystem;
using testing::ReadFile;
using testing::TempDir;
using testing::WriteFile;

Protocol Load(const std::string& text,
              const std::string& path = "/tmp/p.toml") {
  LoadResult r = ParseProtocol(text, path);
  for (const Diagnostic& d : r.diagnostics) ADD_FAILURE() << d.ToString();
  return r.ok() ? *r.protocol : Protocol{};
}

ObserverModel Model(const std::string& spec) {
  const ModelParse m = ParseObserverModel(spec);
  EXPECT_TRUE(m.model.has_value()) << m.error;
  return *m.model;
}

const char* const kModel =
    "psychometric:family=weibull,alpha=0.06,beta=2,"
    "lapse=0.05,seed=11";

SimulateSummary Simulate(const Protocol& p, const std::string& data,
                         bool resume = false, int stop_after = -1,
                         const std::string& model = kModel,
                         const std::string& observer = "sim01") {
  SimulateOptions o;
  o.session.data_dir = data;
  o.session.observer = observer;
  o.session.resume = resume;
  o.stop_after = stop_after;
  return SimulateSession(p, Model(model), o);
}

LogTable ReadLog(const std::string& path) {
  LogRead r = ParseLog(ReadFile(path));
  EXPECT_TRUE(r.table.has_value()) << path << ": " << r.error;
  return r.table.value_or(LogTable{});
}

// Equal in every column but `onset` and `run` (the ones a resume changes)
// and any in `ignore`.
void ExpectSameTrials(const LogTable& a, const LogTable& b,
                      std::vector<std::string> ignore = {}) {
  ignore.push_back("onset");
  ignore.push_back("run");
  ASSERT_EQ(a.header, b.header);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (size_t r = 0; r < a.rows.size(); ++r) {
    for (size_t c = 0; c < a.header.size(); ++c) {
      if (std::find(ignore.begin(), ignore.end(), a.header[c]) !=
          ignore.end()) {
        continue;
      }
      ASSERT_EQ(a.rows[r][c], b.rows[r][c])
          << "row " << r + 1 << " column " << a.header[c];
    }
  }
}

nlohmann::json ReadJson(const std::string& path) {
  return nlohmann::json::parse(ReadFile(path));
}

// Turns a finished session into one killed after `lines` log lines and
// `extra` bytes of the next (a torn line).
void MakeKilledCopy(const SessionPaths& from, const SessionPaths& to,
                    size_t lines, size_t extra) {
  fs::create_directories(to.beh_dir);
  fs::copy_file(from.trial_list_tsv, to.trial_list_tsv);
  fs::copy_file(from.sidecar_json, to.sidecar_json);
  nlohmann::json j = ReadJson(from.session_json);
  j["status"] = "running";
  j["ended"] = nullptr;
  for (auto& run : j["runs"]) run["status"] = "running";
  WriteFile(to.session_json, j.dump(2));
  const std::string log = ReadFile(from.log_tsv);
  size_t end = 0;
  for (size_t i = 0; i <= lines; ++i) end = log.find('\n', end) + 1;  // +header
  const size_t next = log.find('\n', end);
  if (next != std::string::npos) end += std::min(extra, next - end);
  WriteFile(to.log_tsv, log.substr(0, end));
}

TEST(SessionTest, EventsComeInOrderAndTheSessionCompletes) {
  TempDir dir;
  const Protocol p = Load(testing::SmallConstantProtocol());
  SessionOptions o;
  o.data_dir = dir.path();
  o.observer = "p01";
  o.refresh_hz = 100;
  SessionOpen open = Session::Open(p, o);
  ASSERT_NE(open.session, nullptr) << open.error;
  Session& s = *open.session;
  EXPECT_EQ(s.session_number(), 1);
  EXPECT_EQ(s.run(), 1);
  std::vector<std::string> sequence;
  int trials = 0;
  while (true) {
    const Event e = s.Next();
    if (e.kind == EventKind::kFinished) {
      EXPECT_EQ(e.text, p.instructions.end_text);
      EXPECT_EQ(e.error, "");
      break;
    }
    if (e.kind == EventKind::kInstructions) sequence.push_back("I");
    if (e.kind == EventKind::kBreak) {
      sequence.push_back(e.text == p.instructions.practice_end_text ? "P"
                                                                    : "B");
    }
    if (e.kind != EventKind::kTrial) continue;
    ++trials;
    const Trial& t = *e.trial;
    EXPECT_EQ(t.number, trials);
    EXPECT_EQ(t.timing.fixation_frames, 50);  // 500 ms at 100 Hz
    EXPECT_EQ(t.timing.stimulus_frames, 0);   // until the response
    EXPECT_EQ(t.timing.refresh_hz, 100);
    EXPECT_EQ(s.Next().trial->number, t.number);  // repeated until answered
    sequence.push_back(t.practice ? "p" : std::to_string(t.block));
    Response r;
    r.key = t.keys[static_cast<size_t>(t.number % 2)];
    r.response_time_s = 0.4;
    r.onset_s = trials;
    ASSERT_EQ(s.Record(r), "");
  }
  EXPECT_EQ(trials, 26);
  // Instructions, 2 practice trials, the practice-end screen, 12 trials of
  // block 1 with a break every 5, the block break, 12 of block 2.
  std::string joined;
  for (const std::string& x : sequence) joined += x;
  EXPECT_EQ(joined, "IppP11111B11111B11B22222B22222B22");
  EXPECT_TRUE(s.finished());
  const nlohmann::json j = ReadJson(s.paths().session_json);
  EXPECT_EQ(j["status"], "completed");
  EXPECT_EQ(j["trials_logged"], 26);
  EXPECT_EQ(j["runs"].size(), 1u);
  EXPECT_EQ(j["runs"][0]["status"], "completed");
  EXPECT_EQ(j["protocol"]["sha256"], p.sha256);
  EXPECT_EQ(j["observer_model"], nullptr);
  const LogTable log = ReadLog(s.paths().log_tsv);
  ASSERT_EQ(log.rows.size(), 26u);
  for (size_t i = 0; i < log.rows.size(); ++i) {
    const std::string& side = log.Get(i, "test_side");
    const std::string& key = log.Get(i, "response");
    // Trial n pressed keys[n % 2]: left for even n.
    const bool pressed_left = (i + 1) % 2 == 0;
    EXPECT_EQ(key, pressed_left ? "left" : "right");
    EXPECT_EQ(log.Get(i, "chose_test"),
              (side == "left") == pressed_left ? "1" : "0");
  }
  EXPECT_FALSE(fs::exists(dir / "sub-p01/.ses-1.partial"));
}

TEST(SessionTest, RecordRefusesWhatItCannotLog) {
  TempDir dir;
  const Protocol p = Load(testing::SmallConstantProtocol());
  SessionOptions o;
  o.data_dir = dir.path();
  o.observer = "p01";
  SessionOpen open = Session::Open(p, o);
  ASSERT_NE(open.session, nullptr) << open.error;
  Session& s = *open.session;
  EXPECT_NE(s.Record(Response{}), "");  // nothing pending yet
  Event e = s.Next();
  ASSERT_EQ(e.kind, EventKind::kInstructions);
  e = s.Next();
  ASSERT_EQ(e.kind, EventKind::kTrial);
  Response bad;
  bad.key = "q";
  EXPECT_NE(s.Record(bad).find("not a response key"), std::string::npos);
  EXPECT_EQ(s.trials_done(), 0);
  Response none;  // a timeout
  EXPECT_EQ(s.Record(none), "");
  const LogTable log = ReadLog(s.paths().log_tsv);
  ASSERT_EQ(log.rows.size(), 1u);
  EXPECT_EQ(log.Get(0, "response"), "n/a");
  EXPECT_EQ(log.Get(0, "chose_test"), "n/a");
  EXPECT_EQ(s.Quit(), "");
  EXPECT_EQ(ReadJson(s.paths().session_json)["status"], "quit");
}

TEST(SessionTest, SessionsAreNumberedAndNeverOverwritten) {
  TempDir dir;
  const Protocol p = Load(testing::SmallConstantProtocol());
  EXPECT_TRUE(Simulate(p, dir.path()).completed);
  const SimulateSummary second = Simulate(p, dir.path());
  EXPECT_TRUE(second.completed);
  EXPECT_EQ(second.session, 2);
  EXPECT_EQ(ExistingSessions(dir.path(), "sim01"), (std::vector<int>{1, 2}));
  // Another task of the same observer takes the next number; resume finds
  // the latest session of its own task.
  const Protocol stairs = Load(testing::SmallStaircaseProtocol());
  const SimulateSummary other = Simulate(stairs, dir.path(), false, 3);
  EXPECT_EQ(other.session, 3);
  EXPECT_EQ(ExistingSessions(dir.path(), "sim01", "stairs"),
            std::vector<int>{3});
  EXPECT_EQ(ExistingSessions(dir.path(), "sim01", "small"),
            (std::vector<int>{1, 2}));
  const SimulateSummary more = Simulate(p, dir.path());
  EXPECT_EQ(more.session, 4);
  const SimulateSummary resumed = Simulate(stairs, dir.path(), true);
  EXPECT_EQ(resumed.session, 3);
  EXPECT_TRUE(resumed.completed) << resumed.error;
  // Different sessions, different orders.
  EXPECT_NE(
      ReadFile(
          MakeSessionPaths(dir.path(), "sim01", 1, "small").trial_list_tsv),
      ReadFile(second.paths.trial_list_tsv));
  SimulateOptions again;
  again.session.data_dir = dir.path();
  again.session.observer = "sim01";
  again.session.session = 1;
  const SimulateSummary clash = SimulateSession(p, Model(kModel), again);
  EXPECT_TRUE(clash.input_error);
  EXPECT_NE(clash.error.find("already exists"), std::string::npos);
  again.session.resume = true;
  const SimulateSummary done = SimulateSession(p, Model(kModel), again);
  EXPECT_NE(done.error.find("already complete"), std::string::npos);
}

TEST(SessionTest, ResumeRefusesAChangedProtocolOrModel) {
  TempDir dir;
  const Protocol p = Load(testing::SmallConstantProtocol());
  const SimulateSummary first = Simulate(p, dir.path(), false, 5);
  ASSERT_EQ(first.error, "");
  EXPECT_FALSE(first.completed);
  EXPECT_EQ(ReadJson(first.paths.session_json)["status"], "quit");

  const Protocol changed =
      Load(testing::SmallConstantProtocol() + "# one more comment\n");
  const SimulateSummary refused = Simulate(changed, dir.path(), true);
  EXPECT_TRUE(refused.input_error);
  EXPECT_NE(refused.error.find("changed since the session began"),
            std::string::npos)
      << refused.error;
  const SimulateSummary other_model = Simulate(
      p, dir.path(), true, -1, "psychometric:alpha=0.06,beta=2,seed=12");
  EXPECT_NE(other_model.error.find("began with observer model"),
            std::string::npos)
      << other_model.error;
  const SimulateSummary nobody =
      Simulate(p, dir.path(), true, -1, kModel, "sim02");
  EXPECT_NE(nobody.error.find("no session of task small"), std::string::npos)
      << nobody.error;
  // The refusals changed nothing: the right resume still works.
  const SimulateSummary resumed = Simulate(p, dir.path(), true);
  EXPECT_EQ(resumed.error, "");
  EXPECT_TRUE(resumed.completed);
  EXPECT_EQ(resumed.run, 2);
  EXPECT_EQ(resumed.trials_this_run, 21);
}

TEST(SessionTest, OneSessionHasOneWriterAtATime) {
  TempDir dir;
  const Protocol p = Load(testing::SmallConstantProtocol());
  SessionOptions o;
  o.data_dir = dir.path();
  o.observer = "p01";
  SessionOpen first = Session::Open(p, o);
  ASSERT_NE(first.session, nullptr) << first.error;
  o.resume = true;
  o.lock_wait_ms = 50;
  const SessionOpen second = Session::Open(p, o);
  EXPECT_EQ(second.session, nullptr);
  EXPECT_NE(second.error.find("in use by another process"), std::string::npos)
      << second.error;
  // The message names the holder, as it wrote itself into the lock file.
  EXPECT_NE(
      second.error.find(", process " + std::to_string(::getpid()) + " on "),
      std::string::npos)
      << second.error;
  first.session.reset();  // the writer goes away: now it can be resumed
  const SessionOpen third = Session::Open(p, o);
  EXPECT_NE(third.session, nullptr) << third.error;
  EXPECT_EQ(third.session->run(), 2);
}

// What `relief simulate --resume` asks for: resume sim01's latest session
// of the task, or begin one if it has none.
SimulateSummary ResumeOrBegin(const Protocol& p, const std::string& data) {
  SimulateOptions o;
  o.session.data_dir = data;
  o.session.observer = "sim01";
  o.session.resume = true;
  o.session.create_if_missing = true;
  return SimulateSession(p, Model(kModel), o);
}

// Two processes resume-or-begin one session, the second started at a
// random moment of the first's run, 50 times. One runs the session; the
// other waits for the lock and finds it complete (or gives up: in use).
// The record is always that of one uninterrupted run. (Before the lock
// covered the session file, a resume started during a run read the session
// file early and left run 1 "interrupted" beside a phantom run 2.)
TEST(SessionTest, TwoProcessesOnOneSessionAtRandomMomentsKeepOneRecord) {
  TempDir dir;
  const Protocol p = Load(testing::SmallConstantProtocol());
  const std::string reference = dir / "reference";
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(ResumeOrBegin(p, reference).completed);
  const auto duration = std::chrono::steady_clock::now() - t0;
  const LogTable want =
      ReadLog(MakeSessionPaths(reference, "sim01", 1, "small").log_tsv);
  internal::Rng rng(5);
  int found_complete = 0, in_use = 0;
  for (int round = 0; round < 50; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    const std::string data = dir / ("data" + std::to_string(round));
    // A child's exit status: 0 ran it, 3 found it complete, 4 in use, 5
    // anything else.
    auto start = [&]() {
      const pid_t pid = fork();
      if (pid == 0) {
        const SimulateSummary s = ResumeOrBegin(p, data);
        int code = 5;
        if (s.completed) code = 0;
        if (s.already_complete) code = 3;
        if (s.error.find("in use by another process") != std::string::npos) {
          code = 4;
        }
        if (code == 5) std::fprintf(stderr, "%s\n", s.error.c_str());
        _exit(code);
      }
      return pid;
    };
    const pid_t a = start();
    std::this_thread::sleep_for(duration * (rng.Below(1001) / 1000.0));
    const pid_t b = start();
    int codes[2] = {0, 0};
    for (int k = 0; k < 2; ++k) {
      int status = 0;
      waitpid(k == 0 ? a : b, &status, 0);
      ASSERT_TRUE(WIFEXITED(status));
      codes[k] = WEXITSTATUS(status);
    }
    ASSERT_NE(codes[0], 5);
    ASSERT_NE(codes[1], 5);
    // Exactly one of them ran it.
    EXPECT_EQ((codes[0] == 0) + (codes[1] == 0), 1)
        << codes[0] << " " << codes[1];
    found_complete += (codes[0] == 3) + (codes[1] == 3);
    in_use += (codes[0] == 4) + (codes[1] == 4);
    ASSERT_EQ(ExistingSessions(data, "sim01"), std::vector<int>{1});
    const SessionPaths paths = MakeSessionPaths(data, "sim01", 1, "small");
    const nlohmann::json j = ReadJson(paths.session_json);
    EXPECT_EQ(j["status"], "completed");
    ASSERT_EQ(j["runs"].size(), 1u) << j["runs"].dump();
    EXPECT_EQ(j["runs"][0]["status"], "completed");
    EXPECT_FALSE(j["runs"][0]["ended"].is_null());
    const LogTable got = ReadLog(paths.log_tsv);
    EXPECT_EQ(j["trials_logged"], got.rows.size());
    ExpectSameTrials(want, got);
    for (size_t row = 0; row < got.rows.size(); ++row) {
      EXPECT_EQ(got.Get(row, "run"), "1");
    }
  }
  std::printf("the second process found it complete %d times, in use %d\n",
              found_complete, in_use);
  EXPECT_GT(found_complete, 0);
}

TEST(SessionTest, ResumeRefusesALogThatContradictsItsTrialList) {
  TempDir dir;
  const Protocol p = Load(testing::SmallConstantProtocol());
  const SimulateSummary first = Simulate(p, dir.path(), false, 6);
  std::string log = ReadFile(first.paths.log_tsv);
  // Change the s of the fourth trial (line 5).
  size_t at = 0;
  for (int i = 0; i < 4; ++i) at = log.find('\n', at) + 1;
  std::vector<std::string> fields;
  const size_t end = log.find('\n', at);
  std::string line = log.substr(at, end - at);
  const size_t s_field =
      6;  // trial block practice design condition staircase s
  size_t pos = 0;
  for (size_t i = 0; i < s_field; ++i) pos = line.find('\t', pos) + 1;
  line.replace(pos, line.find('\t', pos) - pos, "0.5");
  log.replace(at, end - at, line);
  WriteFile(first.paths.log_tsv, log);
  const SimulateSummary refused = Simulate(p, dir.path(), true);
  EXPECT_NE(refused.error.find("line 5: column s is '0.5'"), std::string::npos)
      << refused.error;
}

// A session killed after any number of trials, even halfway through writing
// a line, resumes into the same log as an uninterrupted one.
void CheckResumeAtEveryLine(const std::string& protocol_text,
                            const std::string& task) {
  TempDir dir;
  const Protocol p = Load(protocol_text);
  const std::string reference_dir = dir / "reference";
  const SimulateSummary full = Simulate(p, reference_dir);
  ASSERT_TRUE(full.completed) << full.error;
  const LogTable reference = ReadLog(full.paths.log_tsv);
  const size_t n = reference.rows.size();
  ASSERT_GT(n, 10u);
  const std::string reference_line = [&] {
    std::string log = ReadFile(full.paths.log_tsv);
    return log.substr(log.find('\n') + 1);
  }();
  for (size_t lines = 0; lines <= n; ++lines) {
    // Whole lines at every point; a torn line at every third.
    for (size_t extra : {size_t{0}, size_t{7}}) {
      if (extra > 0 && lines % 3 != 0) continue;
      SCOPED_TRACE("killed after " + std::to_string(lines) + " lines + " +
                   std::to_string(extra) + " bytes");
      const std::string data = dir / ("killed-" + std::to_string(lines) + "-" +
                                      std::to_string(extra));
      const SessionPaths to = MakeSessionPaths(data, "sim01", 1, task);
      MakeKilledCopy(full.paths, to, lines, extra);
      const SimulateSummary resumed = Simulate(p, data, true);
      ASSERT_EQ(resumed.error, "");
      ASSERT_TRUE(resumed.completed);
      EXPECT_EQ(resumed.trials_this_run, static_cast<int>(n - lines));
      const LogTable log = ReadLog(to.log_tsv);
      ExpectSameTrials(reference, log);
      for (size_t r = 0; r < log.rows.size(); ++r) {
        EXPECT_EQ(log.Get(r, "run"), r < lines ? "1" : "2");
      }
      const nlohmann::json j = ReadJson(to.session_json);
      EXPECT_EQ(j["status"], "completed");
      ASSERT_EQ(j["runs"].size(), 2u);
      EXPECT_EQ(j["runs"][0]["status"], "interrupted");
      EXPECT_EQ(j["runs"][1]["first_trial"], static_cast<int>(lines) + 1);
      fs::remove_all(data);
    }
  }
}

TEST(SessionTest, ResumeAfterAKillAtEveryLineOfAConstantSession) {
  CheckResumeAtEveryLine(testing::SmallConstantProtocol(), "small");
}

TEST(SessionTest, ResumeAfterAKillAtEveryLineOfAStaircaseSession) {
  CheckResumeAtEveryLine(testing::SmallStaircaseProtocol(), "stairs");
}

TEST(SessionTest, QuitAndResumeRepeatedlyEqualsOneRun) {
  TempDir dir;
  const Protocol p = Load(testing::SmallStaircaseProtocol());
  const SimulateSummary full = Simulate(p, dir / "reference");
  ASSERT_TRUE(full.completed);
  SimulateSummary part = Simulate(p, dir / "chunks", false, 3);
  int runs = 1;
  while (!part.completed) {
    ASSERT_EQ(part.error, "");
    part = Simulate(p, dir / "chunks", true, 3);
    ++runs;
  }
  EXPECT_EQ(part.run, runs);
  ExpectSameTrials(ReadLog(full.paths.log_tsv), ReadLog(part.paths.log_tsv));
}

TEST(SessionTest, StaircasesEndByTheirRulesAndSkipTheirSlots) {
  TempDir dir;
  const Protocol p = Load(testing::SmallStaircaseProtocol());
  const SimulateSummary full = Simulate(p, dir.path());
  ASSERT_TRUE(full.completed);
  const LogTable log = ReadLog(full.paths.log_tsv);
  // 4 staircases of at most 12 trials, 2 practice trials.
  EXPECT_LT(log.rows.size(), 2u + 48u);
  std::map<std::string, std::vector<std::string>> by_staircase;
  for (size_t r = 0; r < log.rows.size(); ++r) {
    if (log.Get(r, "practice") == "1") {
      EXPECT_EQ(log.Get(r, "staircase"), "n/a");
      continue;
    }
    by_staircase[log.Get(r, "staircase")].push_back(log.Get(r, "s"));
  }
  ASSERT_EQ(by_staircase.size(), 4u);
  EXPECT_EQ(by_staircase["sc01"].front(), "0.2");
  EXPECT_EQ(by_staircase["sc02"].front(), "0.05");
  for (const auto& [id, levels] : by_staircase) {
    EXPECT_GE(levels.size(), 4u) << id;  // min_trials
    EXPECT_LE(levels.size(), 12u) << id;
  }
}

TEST(SessionTest, NominalTimingOfSimulatedSessions) {
  TempDir dir;
  const Protocol p = Load(testing::SmallStaircaseProtocol());
  // Sequential: fixation 500 ms, 30-frame intervals, ISI 500 ms, rt 0.5 s,
  // ITI 500 ms at the nominal 60 Hz.
  const SimulateSummary s = Simulate(p, dir.path());
  const LogTable log = ReadLog(s.paths.log_tsv);
  EXPECT_EQ(log.Get(0, "onset"), "0.5");
  EXPECT_EQ(log.Get(0, "response_time"), "0.5");
  EXPECT_EQ(log.Get(1, "onset"), "3");  // 0.5 + 0.5 + 0.5 + 0.5 + 0.5 + 0.5
  EXPECT_EQ(log.Get(0, "dropped_frames"), "0");
  TempDir fast;
  const SimulateSummary quick = Simulate(
      p, fast.path(), false, -1,
      "psychometric:family=weibull,alpha=0.06,beta=2,lapse=0.05,seed=11,"
      "realtime=false");
  const LogTable q = ReadLog(quick.paths.log_tsv);
  EXPECT_EQ(q.Get(0, "onset"), "0.016666666666666666");  // one frame
  EXPECT_EQ(q.Get(0, "response_time"), "0.016666666666666666");
  ExpectSameTrials(log, q, TimingColumns());
}

}  // namespace
}  // namespace relief::protocols
