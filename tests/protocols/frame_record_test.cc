// The per-frame record (relief/protocols/frame_record.h): its rows, the
// durable writer and its resume, the last presentation of a trial, the run
// summary, and the check against a session's log and protocol, which must
// pass on a faithful record and name what is wrong in a tampered one.
#include "relief/protocols/frame_record.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "relief/protocols/session.h"
#include "tests/protocols/test_util.h"

namespace relief::protocols {
namespace {

using testing::ReadFile;
using testing::TempDir;
using testing::WriteFile;

Frame F(int64_t n, int run, double t, int trial, FrameContent c,
        int missed = 0) {
  Frame f;
  f.frame = n;
  f.run = run;
  f.time_s = t;
  f.trial = trial;
  f.content = c;
  f.missed = missed;
  return f;
}

std::string Record(const std::vector<Frame>& frames) {
  std::string text = FrameRecordHeader();
  for (const Frame& f : frames) text += FormatFrameRow(f);
  return text;
}

TEST(FrameRecordTest, RowsRoundTrip) {
  EXPECT_EQ(FrameRecordHeader(), "frame\trun\ttime\tmissed\ttrial\tcontent\n");
  const Frame f = F(7, 2, 1.2345678901234567, 3, FrameContent::kInterval2, 1);
  EXPECT_EQ(FormatFrameRow(f), "7\t2\t1.2345678901234567\t1\t3\tinterval2\n");
  EXPECT_EQ(FormatFrameRow(F(1, 1, 0, 0, FrameContent::kSyncTest)),
            "1\t1\t0\t0\tn/a\tsync_test\n");
  std::vector<Frame> frames;
  int64_t n = 0;
  for (FrameContent c : FrameContents()) {
    ++n;
    frames.push_back(F(n, 1, 0.01 * double(n), int(n % 3), c, int(n % 2)));
    EXPECT_EQ(ParseFrameContent(FrameContentName(c)), c);
  }
  const Result<std::vector<Frame>> back =
      ParseFrameRecord(Record(frames), "x_frames.tsv");
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back->size(), frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ((*back)[i].frame, frames[i].frame);
    EXPECT_EQ((*back)[i].time_s, frames[i].time_s);
    EXPECT_EQ((*back)[i].trial, frames[i].trial);
    EXPECT_EQ((*back)[i].content, frames[i].content);
    EXPECT_EQ((*back)[i].missed, frames[i].missed);
  }
}

TEST(FrameRecordTest, BadRowsNameTheirLine) {
  const std::string good = Record({F(1, 1, 0, 0, FrameContent::kSyncTest)});
  struct Case {
    std::string text, mentions;
  };
  for (const Case& c : std::vector<Case>{
           {"frame\trun\n", "not a frame record"},
           {good + "2\t1\t0.1\t0\tn/a\tflicker\n", "line 3: unknown content"},
           {good + "2\t1\t0.1\t0\tn/a\n", "line 3: 5 fields"},
           {good + "2\t1\tsoon\t0\tn/a\tblank\n", "line 3: bad time"},
           {good + "2\t1\t0.1\t-1\tn/a\tblank\n", "line 3: bad missed"},
           {good + "2\t1\t0.1\t0\t0\tblank\n", "line 3: bad trial"},
           {good + "2\t1\t0.1\t0\tn/a\tblank", "no newline"},
       }) {
    const Result<std::vector<Frame>> r = ParseFrameRecord(c.text, "p.tsv");
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidInput);
    EXPECT_NE(r.status().message().find(c.mentions), std::string::npos)
        << r.status().message();
    EXPECT_EQ(r.status().message().rfind("p.tsv", 0), 0u);
  }
}

TEST(FrameRecordTest, AResumedRecordContinuesAndStaysWhole) {
  TempDir dir;
  const std::string path = dir / "s_frames.tsv";
  {
    auto w = FrameRecordWriter::Open(path, false);
    ASSERT_TRUE(w.ok()) << w.status().message();
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ((*w)->Add(F(0, 1, i * 0.01, 0, FrameContent::kSyncTest)),
                i + 1);
    }
    ASSERT_TRUE((*w)->Flush().ok());
    // Buffered, not flushed: lost with the process, as a kill would.
    (*w)->Add(F(0, 1, 0.04, 1, FrameContent::kFixation));
  }
  // A kill in the middle of a write leaves a torn line.
  WriteFile(path, ReadFile(path) + "4\t1\t0.0");
  {
    auto w = FrameRecordWriter::Open(path, true);
    ASSERT_TRUE(w.ok()) << w.status().message();
    EXPECT_EQ((*w)->last_frame(), 3);
    EXPECT_EQ((*w)->Add(F(0, 2, 0, 0, FrameContent::kSyncTest)), 4);
    EXPECT_EQ((*w)->Add(F(0, 2, 0.01, 1, FrameContent::kFixation)), 5);
    ASSERT_TRUE((*w)->Flush().ok());
  }
  const Result<std::vector<Frame>> frames =
      ParseFrameRecord(ReadFile(path), path);
  ASSERT_TRUE(frames.ok()) << frames.status().message();
  ASSERT_EQ(frames->size(), 5u);
  for (size_t i = 0; i < frames->size(); ++i) {
    EXPECT_EQ((*frames)[i].frame, int64_t(i) + 1);
    EXPECT_EQ((*frames)[i].run, i < 3 ? 1 : 2);
  }
  // A new record replaces whatever was there.
  auto w = FrameRecordWriter::Open(path, false);
  ASSERT_TRUE(w.ok());
  EXPECT_EQ(ReadFile(path), FrameRecordHeader());
}

TEST(FrameRecordTest, LastPresentationSkipsInterruptedOnesAndTheIti) {
  std::vector<Frame> f;
  int64_t n = 0;
  auto add = [&](int trial, FrameContent c) {
    ++n;
    f.push_back(F(n, 1, 0.01 * double(n), trial, c));
  };
  add(1, FrameContent::kFixation);
  add(1, FrameContent::kSideBySide);
  add(1, FrameContent::kIti);
  add(2, FrameContent::kFixation);  // interrupted by a pause
  add(0, FrameContent::kPause);
  add(2, FrameContent::kFixation);  // shown again: indices 5..7
  add(2, FrameContent::kSideBySide);
  add(2, FrameContent::kBlank);
  add(2, FrameContent::kIti);
  const auto p = LastPresentation(f, 1, 2);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->first, 5u);
  EXPECT_EQ(p->second, 7u);
  EXPECT_FALSE(LastPresentation(f, 1, 3).has_value());
  EXPECT_FALSE(LastPresentation(f, 2, 1).has_value());
}

TEST(FrameRecordTest, TheSummaryMeasuresTheRun) {
  std::vector<Frame> f;
  int64_t n = 0;
  double t = 0;
  for (int i = 0; i < 60; ++i) {
    const int missed = i == 32 ? 1 : 0;
    t += (1 + missed) / 60.0 + (i % 2 ? 0.0002 : -0.0002);
    ++n;
    f.push_back(F(n, 1, t, i < 10 ? 0 : 1 + (i - 10) / 10,
                  i < 10 ? FrameContent::kSyncTest : FrameContent::kSideBySide,
                  missed));
  }
  const RunFrameSummary s = SummarizeRun(f, 1, {1, 3});
  EXPECT_EQ(s.frames, 60);
  EXPECT_EQ(s.missed, 1);
  ASSERT_TRUE(s.measured_refresh_hz && s.interval_sd_ms);
  EXPECT_NEAR(*s.measured_refresh_hz, 60, 0.05);
  EXPECT_NEAR(*s.interval_sd_ms, 0.2, 0.01);
  ASSERT_EQ(s.dropped_per_trial.size(), 2u);
  EXPECT_EQ(s.dropped_per_trial[0], std::make_pair(1, 0));
  EXPECT_EQ(s.dropped_per_trial[1], std::make_pair(3, 1));
  const std::string json = RunFrameSummaryJson(s);
  EXPECT_NE(json.find("\"dropped_frames_per_trial\":{\"1\":0,\"3\":1}"),
            std::string::npos)
      << json;
}

// A session of `protocol` answered by a program that "shows" every trial
// as the runner would at 60 Hz, writing the log and a faithful frame
// record; returns the log's path.
std::string FaithfulSession(const TempDir& dir, const std::string& protocol,
                            bool sequential) {
  const LoadResult loaded = ParseProtocol(protocol, dir / "p.toml");
  EXPECT_TRUE(loaded.ok());
  if (!loaded.ok()) return "";
  SessionOptions o;
  o.data_dir = dir / "data";
  o.observer = "p1";
  o.refresh_hz = 60;
  o.timing = "synchronized";
  SessionOpen open = Session::Open(*loaded.protocol, o);
  EXPECT_TRUE(open.session) << open.error;
  if (!open.session) return "";
  Session& s = *open.session;
  auto writer = FrameRecordWriter::Open(s.paths().frames_tsv, false);
  EXPECT_TRUE(writer.ok());
  double t = 0;
  auto show = [&](int trial, FrameContent c, int frames) {
    double first = 0;
    for (int i = 0; i < frames; ++i) {
      t += 1 / 60.0;
      if (i == 0) first = t;
      (*writer)->Add(F(0, 1, t, trial, c));
    }
    return first;
  };
  show(0, FrameContent::kSyncTest, 10);
  for (Event e = s.Next(); e.kind != EventKind::kFinished; e = s.Next()) {
    if (e.kind != EventKind::kTrial) {
      show(0, FrameContent::kInstructions, 2);
      continue;
    }
    const Trial& trial = *e.trial;
    show(trial.number, FrameContent::kFixation, trial.timing.fixation_frames);
    double onset = 0;
    if (sequential) {
      onset = show(trial.number, FrameContent::kInterval1,
                   trial.timing.stimulus_frames);
      show(trial.number, FrameContent::kIsi, trial.timing.isi_frames);
      show(trial.number, FrameContent::kInterval2,
           trial.timing.stimulus_frames);
    } else {
      onset = show(trial.number, FrameContent::kSideBySide,
                   trial.timing.stimulus_frames);
    }
    show(trial.number, FrameContent::kBlank, 2);
    EXPECT_TRUE((*writer)->Flush().ok());
    Response r;
    r.key = trial.keys[0];
    r.response_time_s = 0.3;
    r.onset_s = onset;
    EXPECT_EQ(s.Record(r), "");
    show(trial.number, FrameContent::kIti, trial.timing.iti_frames);
  }
  show(0, FrameContent::kEnd, 3);
  EXPECT_TRUE((*writer)->Flush().ok());
  return s.paths().log_tsv;
}

std::string SideBySide() {
  return R"(schema = 1
[experiment]
task = "check"
seed = 3
[design]
type = "constant"
repetitions = 2
[factors]
s = [0.0, 0.1]
theta_deg = [40]
object = "plane"
texture = "builtin:plaster"
[timing]
fixation_ms = 50
stimulus_ms = 100
iti_ms = 50
)";
}

std::string Sequential() {
  return R"(schema = 1
[experiment]
task = "seqcheck"
seed = 4
[design]
type = "constant"
repetitions = 2
[factors]
s = [0.0, 0.1]
theta_deg = [40]
object = "plane"
texture = "builtin:plaster"
[presentation]
layout = "sequential"
[timing]
fixation_ms = 50
stimulus_ms = 100
isi_ms = 200
iti_ms = 50
)";
}

std::vector<Frame> ReadFrames(const std::string& path) {
  Result<std::vector<Frame>> r = ParseFrameRecord(ReadFile(path), path);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? *r : std::vector<Frame>{};
}

std::string FramesOf(const std::string& log) {
  return log.substr(0, log.size() - 8) + "_frames.tsv";
}

TEST(CheckSessionTimingTest, AFaithfulRecordChecksOut) {
  for (bool sequential : {false, true}) {
    TempDir dir;
    const std::string log = FaithfulSession(
        dir, sequential ? Sequential() : SideBySide(), sequential);
    ASSERT_FALSE(log.empty());
    const Result<TimingCheck> c = CheckSessionTiming(log);
    ASSERT_TRUE(c.ok()) << c.status().message();
    EXPECT_TRUE(c->ok()) << c->Report();
    EXPECT_EQ(c->trials, 4);
    ASSERT_EQ(c->runs.size(), 1u);
    EXPECT_EQ(c->runs_timing[0], "synchronized");
    ASSERT_TRUE(c->runs[0].measured_refresh_hz.has_value());
    EXPECT_NEAR(*c->runs[0].measured_refresh_hz, 60, 1e-6);
    EXPECT_NE(c->Report().find("ok: 4 trials"), std::string::npos)
        << c->Report();
  }
}

// Each tampering is found and named.
TEST(CheckSessionTimingTest, ATamperedRecordIsCaught) {
  TempDir dir;
  const std::string log = FaithfulSession(dir, Sequential(), true);
  ASSERT_FALSE(log.empty());
  const std::string path = FramesOf(log);
  const std::vector<Frame> good = ReadFrames(path);
  ASSERT_FALSE(good.empty());
  auto index_of = [&](int trial, FrameContent c) {
    for (size_t i = 0; i < good.size(); ++i) {
      if (good[i].trial == trial && good[i].content == c) return i;
    }
    ADD_FAILURE() << "no such frame";
    return size_t(0);
  };
  struct Case {
    std::string name, mentions;
    std::vector<Frame> frames;
  };
  std::vector<Case> cases;
  {
    // One fixation frame of trial 2 shown as blank: out of order.
    std::vector<Frame> f = good;
    f[index_of(2, FrameContent::kFixation)].content = FrameContent::kBlank;
    cases.push_back(
        {"order", "trial 2 (run 1): fixation frames out of order", f});
  }
  {
    // The second interval of trial 3 one frame short, then blank.
    std::vector<Frame> f = good;
    f[index_of(3, FrameContent::kBlank) - 1].content = FrameContent::kBlank;
    cases.push_back({"short",
                     "trial 3 (run 1): interval2 5 frames, the protocol asks 6",
                     f});
  }
  {
    // The ISI of trial 1 one frame long (the first interval's last frame).
    std::vector<Frame> f = good;
    f[index_of(1, FrameContent::kIsi) - 1].content = FrameContent::kIsi;
    cases.push_back(
        {"isi", "trial 1 (run 1): interval1 5 frames, the protocol asks 6", f});
  }
  {
    // Trial 4's first interval a frame later than the log's onset.
    std::vector<Frame> f = good;
    f[index_of(4, FrameContent::kInterval1)].time_s += 1 / 60.0;
    cases.push_back({"onset", "trial 4 (run 1): onset", f});
  }
  {
    // A missed refresh the log does not count.
    std::vector<Frame> f = good;
    f[index_of(2, FrameContent::kInterval2)].missed = 1;
    cases.push_back({"dropped",
                     "trial 2 (run 1): dropped_frames 0 in the log, 1 missed",
                     f});
  }
  {
    // A frame lost from the middle.
    std::vector<Frame> f = good;
    f.erase(f.begin() + 20);
    cases.push_back({"lost", "frames lost or repeated", f});
  }
  {
    // The ITI of trial 1 one frame short, with the session going on.
    std::vector<Frame> f = good;
    f.erase(f.begin() + long(index_of(1, FrameContent::kIti)));
    for (size_t i = 0; i < f.size(); ++i) f[i].frame = int64_t(i) + 1;
    cases.push_back(
        {"iti", "trial 1 (run 1): ITI 2 frames, the protocol asks 3", f});
  }
  for (const Case& c : cases) {
    WriteFile(path, Record(c.frames));
    const Result<TimingCheck> check = CheckSessionTiming(log);
    ASSERT_TRUE(check.ok()) << c.name << ": " << check.status().message();
    ASSERT_FALSE(check->ok()) << c.name;
    bool found = false;
    for (const std::string& p : check->problems) {
      found = found || p.find(c.mentions) != std::string::npos;
    }
    EXPECT_TRUE(found) << c.name << ":\n" << check->Report();
    EXPECT_NE(check->Report().find("FAILED"), std::string::npos);
  }
  // Restored, it checks out again.
  WriteFile(path, Record(good));
  EXPECT_TRUE(CheckSessionTiming(log)->ok());
}

TEST(CheckSessionTimingTest, MissingFilesAreInvalidInput) {
  TempDir dir;
  const std::string log = FaithfulSession(dir, SideBySide(), false);
  ASSERT_FALSE(log.empty());
  std::filesystem::remove(FramesOf(log));
  Result<TimingCheck> c = CheckSessionTiming(log);
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(c.status().message().find("no frame record"), std::string::npos);
  c = CheckSessionTiming(dir / "log.tsv");
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("_beh.tsv"), std::string::npos);
}

}  // namespace
}  // namespace relief::protocols
