// relief run end to end under Xvfb, in a window: refused by the sync test
// (Xvfb's swaps do not block), answered with real key presses (xdotool)
// with --allow-unsynced, answered by a simulated observer (its responses
// equal relief simulate's), paused and quit with Esc + Q then resumed with
// a whole frame record, a photodiode read back from the front buffer after
// every swap against the frame record and the log, relief display-test,
// and bad input refused with one line and exit status 2.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "app/presentation.h"
#include "relief/base/format.h"
#include "relief/protocols/data_log.h"
#include "relief/protocols/frame_record.h"
#include "tests/e2e/x11_process.h"
#include "tests/protocols/test_util.h"
#include "tests/stimuli/process.h"

// Last: Xlib defines macros (None, Bool, Status) that clash with gtest.
#include <X11/Xlib.h>
#include <X11/Xutil.h>

namespace relief {
namespace {

using namespace std::chrono_literals;
using protocols::testing::ReadFile;
using protocols::testing::TempDir;
using protocols::testing::WriteFile;

const std::string kRelief = testing::ReliefBinary();
const char* const kModel =
    "psychometric:alpha=0.05,beta=2,lapse=0.02,seed=3,realtime=false";

// Side by side, 6 trials (2 practice), a break every 2 trials, until the
// response, a 640 x 480 screen (the --windowed size).
std::string SideBySideProtocol() {
  return R"(schema = 1
[experiment]
task = "runtest"
seed = 11
[design]
type = "constant"
repetitions = 2
[factors]
s = [0.0, 0.1]
theta_deg = [40]
object = "plane"
texture = "builtin:plaster"
[practice]
trials = 2
[breaks]
every_trials = 2
[stimulus]
size_px = 96
gap_px = 32
[timing]
fixation_ms = 50
iti_ms = 50
[display]
screen_width_px = 640
screen_height_px = 480
)";
}

// Sequential 2IFC, 8 trials, short real-time waits.
std::string SequentialProtocol() {
  return R"(schema = 1
[experiment]
task = "seqtest"
seed = 4
[design]
type = "constant"
repetitions = 4
[factors]
s = [0.0, 0.1]
theta_deg = [30]
object = "cylinder"
texture = "builtin:plaster"
[presentation]
layout = "sequential"
[stimulus]
size_px = 80
[timing]
fixation_ms = 100
stimulus_ms = 100
isi_ms = 100
iti_ms = 100
[display]
screen_width_px = 480
screen_height_px = 360
)";
}

using RunResult = testing::ProcessResult;

// Runs relief to the end (no window interaction), `unset_env` removed from
// its environment.
RunResult Relief(const std::vector<std::string>& args, const TempDir& dir,
                 const std::vector<std::string>& unset_env = {}) {
  std::vector<std::string> argv = {kRelief};
  argv.insert(argv.end(), args.begin(), args.end());
  testing::ProcessOptions options;
  options.unset_env = unset_env;
  return testing::RunProcess(argv, dir.path(), options);
}

// `key` as the protocol names it ("left") or as X does ("Escape").
void Key(std::string key) {
  if (key == "left") key = "Left";
  if (key == "right") key = "Right";
  const std::string cmd = "xdotool key " + key + " >/dev/null 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

// Keyboard focus follows the pointer on a bare X server.
void Focus(Window w) {
  const std::string cmd = "xdotool mousemove --window " + std::to_string(w) +
                          " 20 20 >/dev/null 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
}

std::string BehDir(const std::string& data, const std::string& sub, int ses) {
  return data + "/sub-" + sub + "/ses-" + std::to_string(ses) + "/beh/sub-" +
         sub + "_ses-" + std::to_string(ses) + "_task-";
}

protocols::LogTable ReadLog(const std::string& path) {
  protocols::LogRead r = protocols::ParseLog(ReadFile(path));
  EXPECT_TRUE(r.table.has_value()) << path << ": " << r.error;
  return r.table.value_or(protocols::LogTable{});
}

size_t LogRows(const std::string& path) {
  const std::string text = ReadFile(path);
  const size_t lines = size_t(std::count(text.begin(), text.end(), '\n'));
  return lines > 0 ? lines - 1 : 0;
}

// Every non-timing column equal (the rendered contrasts are the runner's
// own: relief simulate's psychometric observer renders nothing).
void ExpectSameResponses(const protocols::LogTable& a,
                         const protocols::LogTable& b) {
  ASSERT_EQ(a.header, b.header);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  const std::set<std::string> timing = {
      "response_time", "onset",         "dropped_frames",    "run",
      "timing",        "test_contrast", "reference_contrast"};
  for (size_t r = 0; r < a.rows.size(); ++r) {
    for (const std::string& col : a.header) {
      if (timing.count(col)) continue;
      EXPECT_EQ(a.Get(r, col), b.Get(r, col)) << "row " << r << " " << col;
    }
  }
}

std::vector<protocols::Frame> ReadFrames(const std::string& path) {
  Result<std::vector<protocols::Frame>> r =
      protocols::ParseFrameRecord(ReadFile(path), path);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? *r : std::vector<protocols::Frame>{};
}

// relief check-timing on a log: exit status and output.
RunResult CheckTiming(const std::string& log, const TempDir& dir) {
  return Relief({"check-timing", log}, dir);
}

class RunTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // An X server that resets when its last client leaves refuses
    // connections for a moment: retry.
    for (int i = 0; i < 50 && display_ == nullptr; ++i) {
      display_ = XOpenDisplay(nullptr);
      if (display_ == nullptr) std::this_thread::sleep_for(100ms);
    }
    ASSERT_NE(display_, nullptr) << "no X display: run under xvfb-run";
  }
  void TearDown() override {
    if (display_) XCloseDisplay(display_);
  }
  // The 8-bit red value of window pixel (x, y).
  int Pixel(Window w, int x, int y) {
    XImage* image = XGetImage(display_, w, x, y, 1, 1, AllPlanes, ZPixmap);
    if (image == nullptr) return -1;
    const unsigned long p = XGetPixel(image, 0, 0);
    XDestroyImage(image);
    return int((p >> 16) & 0xff);
  }
  Display* display_ = nullptr;
};

TEST_F(RunTest, KeyboardSessionWritesEveryTrial) {
  TempDir dir;
  const std::string protocol = dir / "p.toml";
  WriteFile(protocol, SideBySideProtocol());
  const std::string data = dir / "data";
  e2e::ReliefProcess run({"run", protocol, "--observer", "kb01", "--data", data,
                          "--windowed", "--allow-unsynced"},
                         dir / "log.txt");
  ASSERT_TRUE(run.started());
  const Window w = e2e::FindWindow(display_, "relief run", 90s);
  ASSERT_NE(w, 0u) << run.Log();
  Focus(w);
  ASSERT_TRUE(run.WaitFor("relief run: instructions")) << run.Log();
  std::this_thread::sleep_for(300ms);
  // The screen's background is display.background = 0.5 through gamma 2.2:
  // round(255 * 0.5^(1/2.2)) = 186, drawn by the shader.
  EXPECT_EQ(Pixel(w, 3, 3), 186);
  Key("space");
  const std::string log = BehDir(data, "kb01", 1) + "runtest_beh.tsv";
  const std::vector<std::string> answers = {"left", "right", "right",
                                            "left", "left",  "right"};
  for (size_t i = 0; i < answers.size(); ++i) {
    // Retry a key that came before the trial was waiting for it.
    bool logged = false;
    for (int attempt = 0; attempt < 5 && !logged; ++attempt) {
      std::this_thread::sleep_for(400ms);
      Key(answers[i]);
      const auto end = std::chrono::steady_clock::now() + 3s;
      while (std::chrono::steady_clock::now() < end && !logged) {
        logged = LogRows(log) >= i + 1;
        std::this_thread::sleep_for(50ms);
      }
    }
    ASSERT_TRUE(logged) << "trial " << i + 1 << "\n" << run.Log();
    if (i == 1 || i == 3) {
      ASSERT_TRUE(run.WaitFor("relief run: break after", i == 1 ? 1 : 2))
          << run.Log();
      std::this_thread::sleep_for(300ms);
      Key("space");
    }
  }
  ASSERT_TRUE(run.WaitFor("relief run: end of the session")) << run.Log();
  std::this_thread::sleep_for(300ms);
  Key("space");
  ASSERT_EQ(run.Wait(60s), 0) << run.Log();

  const protocols::LogTable table = ReadLog(log);
  ASSERT_EQ(table.rows.size(), answers.size());
  for (const char* col :
       {"trial", "block", "practice", "condition", "s", "theta_deg",
        "test_mode", "reference_mode", "test_side", "response", "chose_test",
        "response_time", "onset", "run", "dropped_frames", "test_offset_x",
        "test_hash", "test_contrast", "reference_contrast"}) {
    EXPECT_GE(table.Column(col), 0) << col;
  }
  double last_onset = -1;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    EXPECT_EQ(table.Get(r, "trial"), std::to_string(r + 1));
    EXPECT_EQ(table.Get(r, "response"), answers[r]);
    const bool left = answers[r] == "left";
    const bool test_left = table.Get(r, "test_side") == "left";
    EXPECT_EQ(table.Get(r, "chose_test"), left == test_left ? "1" : "0");
    const double onset = std::stod(table.Get(r, "onset"));
    const double rt = std::stod(table.Get(r, "response_time"));
    EXPECT_TRUE(std::isfinite(onset) && std::isfinite(rt));
    EXPECT_GT(onset, last_onset);
    EXPECT_GT(rt, 0);
    EXPECT_LT(rt, 60);
    last_onset = onset;
    EXPECT_EQ(table.Get(r, "run"), "1");
    EXPECT_GE(std::stoi(table.Get(r, "dropped_frames")), 0);
    // The runner rendered the stimuli and measured them.
    EXPECT_NE(table.Get(r, "test_contrast"), "n/a");
    // Xvfb failed the sync test: every row says so.
    EXPECT_EQ(table.Get(r, "timing"), "approximate");
  }
  const auto json = nlohmann::json::parse(
      ReadFile(BehDir(data, "kb01", 1) + "runtest_session.json"));
  EXPECT_EQ(json["status"], "completed");
  EXPECT_TRUE(json["observer_model"].is_null());
  const std::string runs = json["runs"].dump();
  EXPECT_NE(runs.find("relief::stimuli_gl"), std::string::npos) << runs;
  EXPECT_NE(runs.find("gamma 2.2"), std::string::npos) << runs;
  const auto& entry = json["runs"][0];
  EXPECT_EQ(entry["timing"], "approximate");
  EXPECT_EQ(entry["sync_test"]["passed"], false) << entry.dump();
  EXPECT_TRUE(entry["sync_test"]["failure"].is_string());
  EXPECT_GT(entry["frames"]["frames"].get<int>(), 0) << entry.dump();
  EXPECT_EQ(entry["frames"]["dropped_frames_per_trial"].size(), 6u);
  // The frame record supports the log.
  const RunResult check = CheckTiming(log, dir);
  EXPECT_EQ(check.status, 0) << check.out << check.err;
  EXPECT_NE(check.out.find("ok: 6 trials"), std::string::npos) << check.out;
}

// Xvfb's swaps do not block (or cannot keep up): refused before anything
// is written, with one line naming the figure that failed, quickly.
TEST_F(RunTest, AnUnsyncedDisplayIsRefused) {
  TempDir dir;
  const std::string protocol = dir / "p.toml";
  WriteFile(protocol, SideBySideProtocol());
  const std::string data = dir / "data";
  const RunResult r = Relief(
      {"run", protocol, "--observer", "p1", "--data", data, "--windowed"}, dir);
  EXPECT_EQ(r.status, 2) << r.out << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.rfind("relief run: the display failed the sync test: ", 0),
            0u)
      << r.err;
  // Which figure fails under Xvfb depends on the machine's load; each
  // failure names its figure.
  bool named = false;
  for (const char* figure :
       {"swaps do not block", "missed a refresh", "one-refresh swap intervals",
        "off the nominal", "swap intervals' SD"}) {
    named = named || r.err.find(figure) != std::string::npos;
  }
  EXPECT_TRUE(named) << r.err;
  EXPECT_NE(r.err.find("--allow-unsynced"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_FALSE(std::filesystem::exists(data + "/sub-p1"));
}

// relief display-test: every figure on stdout, the verdict as the exit
// status, the check pattern as a screenshot.
TEST_F(RunTest, DisplayTestReportsEveryFigure) {
  TempDir dir;
  const std::string png = dir / "pattern.png";
  const RunResult r = Relief(
      {"display-test", "--windowed", "--seconds", "0", "--screenshot", png},
      dir);
  EXPECT_EQ(r.status, 2) << r.out << r.err;
  for (const char* figure :
       {"sync test: ", "swaps block:", "missed swaps:", "valid intervals:",
        "mean interval:", "SD:", "verdict: FAILED", "transfer gamma 2.2"}) {
    EXPECT_NE(r.out.find(figure), std::string::npos) << figure << "\n" << r.out;
  }
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("failed the sync test"), std::string::npos) << r.err;
  EXPECT_TRUE(std::filesystem::exists(png)) << r.out;
}

TEST_F(RunTest, SimulatedSessionEqualsReliefSimulate) {
  TempDir dir;
  const std::string protocol = dir / "p.toml";
  WriteFile(protocol, SideBySideProtocol());
  const std::string data = dir / "data";
  const auto start = std::chrono::steady_clock::now();
  const RunResult r = Relief({"run", protocol, "--observer", "sim01", "--data",
                              data, "--windowed", "--simulate", kModel},
                             dir);
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  EXPECT_LT(seconds, 60) << "realtime=false should be quick";
  const std::string sim = dir / "sim";
  const RunResult s = Relief({"simulate", protocol, "--model", kModel,
                              "--observers", "1", "--data", sim, "--quiet"},
                             dir);
  ASSERT_EQ(s.status, 0) << s.err;
  const protocols::LogTable ran =
      ReadLog(BehDir(data, "sim01", 1) + "runtest_beh.tsv");
  const protocols::LogTable simulated =
      ReadLog(BehDir(sim, "sim01", 1) + "runtest_beh.tsv");
  ASSERT_EQ(ran.rows.size(), 6u);
  ExpectSameResponses(ran, simulated);
  // A simulated observer runs on an unsynced display, marked; relief
  // simulate shows nothing.
  for (size_t row = 0; row < ran.rows.size(); ++row) {
    EXPECT_EQ(ran.Get(row, "timing"), "approximate");
    EXPECT_EQ(simulated.Get(row, "timing"), "nominal");
  }
  EXPECT_NE(r.out.find("sync test FAILED"), std::string::npos) << r.out;
  const auto json = nlohmann::json::parse(
      ReadFile(BehDir(data, "sim01", 1) + "runtest_session.json"));
  EXPECT_EQ(json["status"], "completed");
  EXPECT_EQ(json["observer_model"], kModel);
}

// The image-computable observer judges the stimuli the runner shows: with
// no noise and no lapses it chooses the one of higher measured contrast.
TEST_F(RunTest, ContrastObserverJudgesTheStimuliShown) {
  TempDir dir;
  const std::string protocol = dir / "p.toml";
  WriteFile(protocol, SideBySideProtocol());
  const std::string data = dir / "data";
  const std::string model = "contrast:noise=0,lapse=0,seed=5,realtime=false";
  const RunResult r = Relief({"run", protocol, "--observer", "sim01", "--data",
                              data, "--windowed", "--simulate", model},
                             dir);
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const protocols::LogTable table =
      ReadLog(BehDir(data, "sim01", 1) + "runtest_beh.tsv");
  ASSERT_EQ(table.rows.size(), 6u);
  int decided = 0;
  for (size_t row = 0; row < table.rows.size(); ++row) {
    const std::string tc = table.Get(row, "test_contrast");
    const std::string rc = table.Get(row, "reference_contrast");
    ASSERT_NE(tc, "n/a");
    ASSERT_NE(rc, "n/a");
    const double test = std::stod(tc), reference = std::stod(rc);
    ASSERT_TRUE(std::isfinite(test) && std::isfinite(reference));
    if (test == reference) continue;  // a tie is a coin flip
    ++decided;
    EXPECT_EQ(table.Get(row, "chose_test"), test > reference ? "1" : "0")
        << "row " << row << ": " << test << " against " << reference;
  }
  // s = 0.1 raises the contrast of 2.5D above conventional shading.
  EXPECT_GE(decided, 2);
}

TEST_F(RunTest, PauseQuitAndResumeLoseNothing) {
  TempDir dir;
  const std::string protocol = dir / "p.toml";
  WriteFile(protocol, SequentialProtocol());
  const std::string data = dir / "data";
  const std::string model = "psychometric:alpha=0.05,beta=2,seed=9,rt=0.2";
  const std::string log = BehDir(data, "sim02", 1) + "seqtest_beh.tsv";
  {
    e2e::ReliefProcess run({"run", protocol, "--observer", "sim02", "--data",
                            data, "--windowed", "--simulate", model},
                           dir / "log1.txt");
    const Window w = e2e::FindWindow(display_, "relief run", 90s);
    ASSERT_NE(w, 0u) << run.Log();
    Focus(w);
    const auto end = std::chrono::steady_clock::now() + 60s;
    while (LogRows(log) < 2 && std::chrono::steady_clock::now() < end) {
      std::this_thread::sleep_for(20ms);
    }
    Key("Escape");
    ASSERT_TRUE(run.WaitFor("relief run: paused")) << run.Log();
    std::this_thread::sleep_for(300ms);
    Key("q");
    ASSERT_EQ(run.Wait(60s), 0) << run.Log();
    EXPECT_NE(run.Log().find("saved and quit"), std::string::npos) << run.Log();
  }
  const size_t first_run = LogRows(log);
  EXPECT_GE(first_run, 2u);
  EXPECT_LT(first_run, 8u);
  auto json = nlohmann::json::parse(
      ReadFile(BehDir(data, "sim02", 1) + "seqtest_session.json"));
  EXPECT_EQ(json["status"], "quit");

  const RunResult resumed =
      Relief({"run", protocol, "--observer", "sim02", "--data", data,
              "--windowed", "--simulate", model, "--resume"},
             dir);
  ASSERT_EQ(resumed.status, 0) << resumed.out << resumed.err;
  const protocols::LogTable table = ReadLog(log);
  ASSERT_EQ(table.rows.size(), 8u);
  for (size_t r = 0; r < table.rows.size(); ++r) {
    EXPECT_EQ(table.Get(r, "trial"), std::to_string(r + 1));
    EXPECT_EQ(table.Get(r, "run"), r < first_run ? "1" : "2");
    const std::string side = table.Get(r, "test_side");
    EXPECT_TRUE(side == "first" || side == "second") << side;
  }
  json = nlohmann::json::parse(
      ReadFile(BehDir(data, "sim02", 1) + "seqtest_session.json"));
  EXPECT_EQ(json["status"], "completed");
  // The same responses as one uninterrupted simulated session.
  const std::string sim = dir / "sim";
  const RunResult s = Relief({"simulate", protocol, "--model", model,
                              "--observers", "2", "--data", sim, "--quiet"},
                             dir);
  ASSERT_EQ(s.status, 0) << s.err;
  ExpectSameResponses(table,
                      ReadLog(BehDir(sim, "sim02", 1) + "seqtest_beh.tsv"));
  // The frame record of both runs is whole: run 1's frames, then run 2's,
  // numbered on; and it supports the log.
  const std::vector<protocols::Frame> frames =
      ReadFrames(BehDir(data, "sim02", 1) + "seqtest_frames.tsv");
  ASSERT_FALSE(frames.empty());
  int last_run = 1;
  for (size_t i = 0; i < frames.size(); ++i) {
    ASSERT_EQ(frames[i].frame, int64_t(i) + 1);
    ASSERT_GE(frames[i].run, last_run);
    last_run = frames[i].run;
  }
  EXPECT_EQ(frames.front().run, 1);
  EXPECT_EQ(frames.back().run, 2);
  const RunResult check =
      CheckTiming(BehDir(data, "sim02", 1) + "seqtest_beh.tsv", dir);
  EXPECT_EQ(check.status, 0) << check.out << check.err;
  EXPECT_NE(check.out.find("in 2 runs"), std::string::npos) << check.out;
}

// Runs `protocol` in a window with a simulated observer (sim03), the
// photodiode readings written to `diode`; paused with Esc after the break,
// then resumed.
void RunWithPhotodiode(Display* display, const std::string& protocol,
                       const std::string& data, const std::string& diode,
                       const TempDir& dir) {
  const std::string model = "psychometric:alpha=0.05,beta=2,seed=9,rt=0.05";
  e2e::ReliefProcess run(
      {"run", protocol, "--observer", "sim03", "--data", data, "--windowed",
       "--simulate", model, "--photodiode", diode},
      dir / "log.txt");
  const Window w = e2e::FindWindow(display, "relief run", 90s);
  ASSERT_NE(w, 0u) << run.Log();
  Focus(w);
  ASSERT_TRUE(run.WaitFor("relief run: break after")) << run.Log();
  // Into the trials after the break (the observer reads it for 1 s).
  std::this_thread::sleep_for(1100ms);
  Key("Escape");
  ASSERT_TRUE(run.WaitFor("relief run: paused")) << run.Log();
  std::this_thread::sleep_for(200ms);
  Key("r");
  ASSERT_TRUE(run.WaitFor("relief run: resumed")) << run.Log();
  ASSERT_EQ(run.Wait(120s), 0) << run.Log();
}

// The photodiode's readings (`lines`, header first) against the frame
// record, frame for frame, and the pictures: the background alone on blank
// frames, the cross on fixation frames, one picture per trial's stimulus.
void ExpectReadingsMatchRecord(const std::vector<std::string>& lines,
                               const std::vector<protocols::Frame>& frames,
                               const protocols::LogTable& log) {
  ASSERT_EQ(lines.size(), frames.size() + 1);
  ASSERT_EQ(lines[0], "frame\tlevel\timage");
  using protocols::FrameContent;
  std::map<FrameContent, int> seen;
  std::set<std::string> background, fixation;
  std::map<std::pair<int, FrameContent>, std::set<std::string>> shown;
  for (size_t i = 0; i < frames.size(); ++i) {
    const protocols::Frame& f = frames[i];
    int frame = 0, level = -1;
    char image[32] = {};
    ASSERT_EQ(std::sscanf(lines[i + 1].c_str(), "%d\t%d\t%31s", &frame, &level,
                          image),
              3)
        << lines[i + 1];
    ASSERT_EQ(frame, f.frame);
    // What the front buffer showed is what the record says, every frame.
    const auto decoded = app::DecodeMarker(level);
    ASSERT_TRUE(decoded.has_value()) << "frame " << f.frame << ": " << level;
    ASSERT_EQ(decoded->first, f.content)
        << "frame " << f.frame << ": the photodiode saw "
        << protocols::FrameContentName(decoded->first) << ", the record says "
        << protocols::FrameContentName(f.content);
    ASSERT_EQ(decoded->second, f.trial % 16) << "frame " << f.frame;
    ++seen[f.content];
    if (f.content == FrameContent::kSyncTest ||
        f.content == FrameContent::kIsi || f.content == FrameContent::kBlank ||
        f.content == FrameContent::kIti) {
      background.insert(image);
    } else if (f.content == FrameContent::kFixation) {
      fixation.insert(image);
    } else if (protocols::ShowsStimulus(f.content)) {
      shown[{f.trial, f.content}].insert(image);
    }
  }
  // Blank frames show the background alone, fixation frames the cross.
  EXPECT_EQ(background.size(), 1u);
  EXPECT_EQ(fixation.size(), 1u);
  EXPECT_FALSE(fixation.count(*background.begin()));
  // Each trial's stimulus frames show one picture, not the background.
  EXPECT_GE(shown.size(), log.rows.size());
  for (const auto& [key, images] : shown) {
    EXPECT_EQ(images.size(), 1u) << "trial " << key.first;
    EXPECT_FALSE(images.count(*background.begin())) << "trial " << key.first;
  }
  for (FrameContent c :
       {FrameContent::kSyncTest, FrameContent::kInstructions,
        FrameContent::kBreak, FrameContent::kPause, FrameContent::kEnd,
        FrameContent::kFixation, FrameContent::kIti}) {
    EXPECT_GT(seen[c], 0) << protocols::FrameContentName(c);
  }
}

// Each logged trial's first stimulus frame, as the photodiode saw it, is at
// the logged onset.
void ExpectOnsetsMatchLog(const std::vector<protocols::Frame>& frames,
                          const protocols::LogTable& log) {
  ASSERT_FALSE(log.rows.empty());
  for (size_t row = 0; row < log.rows.size(); ++row) {
    const int trial = std::stoi(log.Get(row, "trial"));
    const auto p = protocols::LastPresentation(frames, 1, trial);
    ASSERT_TRUE(p.has_value()) << "trial " << trial;
    size_t first = p->first;
    while (first <= p->second &&
           !protocols::ShowsStimulus(frames[first].content)) {
      ++first;
    }
    ASSERT_LE(first, p->second);
    EXPECT_EQ(FormatNumber(frames[first].time_s), log.Get(row, "onset"))
        << "trial " << trial;
  }
}

// A photodiode in the suite: the runner draws a marker whose gray level
// encodes each frame's content and trial, reads the front buffer back
// after every swap, and the readings must agree frame for frame with the
// frame record, which must agree with the log; the picture itself must
// change exactly where the record says (the background alone on blank
// frames, one image per stimulus presentation). Side by side and
// sequential, each with breaks, and a pause in the middle.
void PhotodiodeSession(Display* display, const std::string& protocol_text,
                       const std::string& task) {
  TempDir dir;
  const std::string protocol = dir / "p.toml";
  WriteFile(protocol, protocol_text);
  const std::string data = dir / "data";
  const std::string diode = dir / "photodiode.tsv";
  ASSERT_NO_FATAL_FAILURE(
      RunWithPhotodiode(display, protocol, data, diode, dir));
  const std::string beh = BehDir(data, "sim03", 1) + task;
  const std::vector<protocols::Frame> frames = ReadFrames(beh + "_frames.tsv");
  const protocols::LogTable log = ReadLog(beh + "_beh.tsv");
  ASSERT_FALSE(frames.empty());
  // The readings, one per frame.
  const std::vector<std::string> lines = [&] {
    std::vector<std::string> out;
    std::string text = ReadFile(diode);
    size_t start = 0;
    for (size_t end; (end = text.find('\n', start)) != std::string::npos;
         start = end + 1) {
      out.push_back(text.substr(start, end - start));
    }
    return out;
  }();
  ASSERT_NO_FATAL_FAILURE(ExpectReadingsMatchRecord(lines, frames, log));
  ASSERT_NO_FATAL_FAILURE(ExpectOnsetsMatchLog(frames, log));
  // And the record supports the log: durations as the protocol asks.
  TempDir out;
  const RunResult check = CheckTiming(beh + "_beh.tsv", out);
  EXPECT_EQ(check.status, 0) << check.out << check.err;
  EXPECT_NE(
      check.out.find("ok: " + std::to_string(log.rows.size()) + " trials"),
      std::string::npos)
      << check.out;
}

TEST_F(RunTest, PhotodiodeAgreesWithTheRecordSideBySide) {
  PhotodiodeSession(display_, R"(schema = 1
[experiment]
task = "diode"
seed = 12
[design]
type = "constant"
repetitions = 2
[factors]
s = [0.0, 0.1]
theta_deg = [40]
object = "plane"
texture = "builtin:plaster"
[practice]
trials = 1
[breaks]
every_trials = 2
[stimulus]
size_px = 64
gap_px = 16
[timing]
fixation_ms = 50
stimulus_ms = 100
iti_ms = 50
[display]
screen_width_px = 320
screen_height_px = 240
)",
                    "diode");
}

TEST_F(RunTest, PhotodiodeAgreesWithTheRecordSequential) {
  PhotodiodeSession(display_, R"(schema = 1
[experiment]
task = "diodeseq"
seed = 13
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
[practice]
trials = 1
[breaks]
every_trials = 2
[stimulus]
size_px = 64
[timing]
fixation_ms = 50
stimulus_ms = 100
isi_ms = 50
iti_ms = 50
[display]
screen_width_px = 320
screen_height_px = 240
)",
                    "diodeseq");
}

// One line on stderr, nothing on stdout, exit status 2.
void ExpectUsageError(const RunResult& r, const std::string& mentions) {
  EXPECT_EQ(r.status, 2) << r.out << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(mentions), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
}

TEST_F(RunTest, BadInputIsOneLineAndStatusTwo) {
  TempDir dir;
  const std::string protocol = dir / "p.toml";
  WriteFile(protocol, SideBySideProtocol());
  const std::string data = dir / "data";
  ExpectUsageError(Relief({"run", protocol, "--data", data}, dir),
                   "--observer");
  ExpectUsageError(Relief({"run", protocol, "--observer", "p1", "--data", data,
                           "--windowed", "--monitor", "7"},
                          dir),
                   "--monitor 7");
  ExpectUsageError(Relief({"run", protocol, "--observer", "p1", "--data", data,
                           "--monitor", "99"},
                          dir),
                   "99");
  ExpectUsageError(Relief({"run", protocol, "--observer", "p1", "--data", data,
                           "--simulate", "psychometric:beta=-1"},
                          dir),
                   "--simulate");
  ExpectUsageError(Relief({"run", protocol, "--observer", "p1", "--data", data,
                           "--simulate", "ideal:x=1"},
                          dir),
                   "--simulate");
  ExpectUsageError(
      Relief({"run", protocol, "--observer", "bad-label", "--data", data}, dir),
      "bad-label");
  const std::string bad = dir / "bad.toml";
  WriteFile(bad, "[experiment]\ntask = \"t\"\nseed = 1\n[design]\ntype = 3\n");
  ExpectUsageError(
      Relief({"run", bad, "--observer", "p1", "--data", data}, dir),
      "bad.toml:");
  WriteFile(bad, "[experiment\n");
  ExpectUsageError(
      Relief({"run", bad, "--observer", "p1", "--data", data}, dir),
      "bad.toml:1: toml");
  ExpectUsageError(
      Relief({"run", dir / "none.toml", "--observer", "p1", "--data", data},
             dir),
      "none.toml");
  // No display: say what to do instead.
  ExpectUsageError(Relief({"run", protocol, "--observer", "p1", "--data", data},
                          dir, {"DISPLAY", "WAYLAND_DISPLAY"}),
                   "xvfb-run");
  // Nothing was written by any of them.
  EXPECT_FALSE(std::filesystem::exists(data + "/sub-p1/ses-1"));
}

}  // namespace
}  // namespace relief
