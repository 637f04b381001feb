// End-to-end tests of `relief protocol check` and `relief simulate` through
// the executable, including sessions killed with SIGKILL at many moments.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "protocols/internal/random.h"
#include "relief/protocols/data_log.h"
#include "relief/protocols/session.h"
#include "tests/protocols/test_util.h"
#include "tests/stimuli/process.h"

namespace relief::protocols {
namespace {

namespace fs = std::filesystem;
using testing::ExamplesDir;
using testing::ReadFile;
using testing::TempDir;
using testing::WriteFile;

// RELIEF_CLI_TEST_BINARY runs the tests against another build of relief
// (to see that a test fails on the release whose bug it pins).
const std::string kRelief = std::getenv("RELIEF_CLI_TEST_BINARY")
                                ? std::getenv("RELIEF_CLI_TEST_BINARY")
                                : std::string(RELIEF_BINARY_DIR) + "/relief";
const char* const kModel =
    "psychometric:family=weibull,kappa=0.05,k=1,beta=3,lapse=0.02,seed=7";

using RunResult = ::relief::testing::ProcessResult;

// Runs relief with `args`; with kill_after_us >= 0, sends SIGKILL after that
// many microseconds (if it is still running).
RunResult Relief(const std::vector<std::string>& args, const TempDir& dir,
                 long kill_after_us = -1) {
  std::vector<std::string> argv = {kRelief};
  argv.insert(argv.end(), args.begin(), args.end());
  ::relief::testing::ProcessOptions options;
  options.kill_after = std::chrono::microseconds(kill_after_us);
  return ::relief::testing::RunProcess(argv, dir.path(), options);
}

LogTable ReadLog(const std::string& path) {
  LogRead r = ParseLog(ReadFile(path));
  EXPECT_TRUE(r.table.has_value()) << path << ": " << r.error;
  return r.table.value_or(LogTable{});
}

TEST(ProtocolCheckCliTest, ExamplesPass) {
  TempDir dir;
  for (const auto& entry : fs::directory_iterator(ExamplesDir())) {
    if (entry.path().extension() != ".toml") continue;
    const RunResult r =
        Relief({"protocol", "check", entry.path().string()}, dir);
    EXPECT_EQ(r.status, 0) << entry.path() << "\n" << r.err;
    EXPECT_NE(r.out.find(": ok: "), std::string::npos) << r.out;
  }
}

TEST(ProtocolCheckCliTest, ProblemsAreFileLineKeyLinesWithStatus2) {
  TempDir dir;
  const std::string path = dir / "bad.toml";
  WriteFile(path,
            "[experiment]\ntask = \"t\"\nseed = 1\n[design]\ntype = "
            "\"constant\"\nrepetitions = 0\n[factors]\ns = [0.1]\ntheta_deg = "
            "[30]\nobject = \"plane\"\ntexture = \"grass.png\"\ncolour = 3\n");
  const RunResult r = Relief({"protocol", "check", path}, dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, path +
                       ":6: design.repetitions: must be an integer in [1, "
                       "10000], got 0\n" +
                       path + ":11: factors.texture: texture file not found: " +
                       dir.path() + "/grass.png\n" + path +
                       ":12: factors.colour: unknown key\n");
  WriteFile(path, "[experiment\n");
  const RunResult syntax = Relief({"protocol", "check", path}, dir);
  EXPECT_EQ(syntax.status, 2);
  EXPECT_EQ(syntax.err.rfind(path + ":1: toml: syntax error", 0), 0u)
      << syntax.err;
  const RunResult missing =
      Relief({"protocol", "check", dir / "none.toml"}, dir);
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.err.find("none.toml: file: cannot read"),
            std::string::npos);
  EXPECT_EQ(Relief({"protocol"}, dir).status, 2);
}

TEST(SimulateCliTest, WritesTheDocumentedFilesForEveryObserver) {
  TempDir dir;
  const std::string data = dir / "data";
  const std::string protocol = ExamplesDir() + "/roughness-2afc.toml";
  const RunResult r = Relief({"simulate", protocol, "--model", kModel,
                              "--observers", "3", "--data", data},
                             dir);
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* observer : {"sim01", "sim02", "sim03"}) {
    SCOPED_TRACE(observer);
    const SessionPaths p = MakeSessionPaths(data, observer, 1, "roughness2afc");
    const LogTable log = ReadLog(p.log_tsv);
    EXPECT_EQ(log.header, LogColumns());
    ASSERT_EQ(log.rows.size(), 248u);
    int chose = 0, high_s = 0, high_chose = 0;
    for (size_t i = 0; i < log.rows.size(); ++i) {
      EXPECT_EQ(log.Get(i, "trial"), std::to_string(i + 1));
      EXPECT_EQ(log.Get(i, "design"), "constant");
      EXPECT_EQ(log.Get(i, "object"), "cylinder");
      EXPECT_EQ(log.Get(i, "test_mode"), "2.5d");
      EXPECT_EQ(log.Get(i, "reference_mode"), "diffuse");
      EXPECT_EQ(log.Get(i, "test_contrast"), "n/a");  // nothing rendered
      EXPECT_EQ(log.Get(i, "test_hash").size(), 16u);
      const std::string& c = log.Get(i, "chose_test");
      ASSERT_TRUE(c == "0" || c == "1");
      chose += c == "1";
      if (log.Get(i, "s") == "0.16" && log.Get(i, "practice") == "0") {
        ++high_s;
        high_chose += c == "1";
      }
    }
    // The simulated observer sees s = 0.16 at every theta (threshold at
    // most 0.05 / tan 20 = 0.137): mostly "test".
    EXPECT_GT(high_chose, high_s * 6 / 10);
    const nlohmann::json sidecar =
        nlohmann::json::parse(ReadFile(p.sidecar_json));
    for (const std::string& column : LogColumns()) {
      EXPECT_TRUE(sidecar.contains(column)) << column;
    }
    const nlohmann::json session =
        nlohmann::json::parse(ReadFile(p.session_json));
    EXPECT_EQ(session["status"], "completed");
    EXPECT_EQ(session["observer_model"], kModel);
    EXPECT_EQ(session["protocol"]["text"], ReadFile(protocol));
    EXPECT_EQ(session["software"]["name"], "relief");
    EXPECT_TRUE(fs::exists(p.trial_list_tsv));
  }
  // Observers differ (their own orders and responses).
  EXPECT_NE(
      ReadFile(MakeSessionPaths(data, "sim01", 1, "roughness2afc").log_tsv),
      ReadFile(MakeSessionPaths(data, "sim02", 1, "roughness2afc").log_tsv));
  // A second batch gets session 2; a resume of a finished batch does nothing.
  EXPECT_EQ(
      Relief({"simulate", protocol, "--model", kModel, "--data", data}, dir)
          .status,
      0);
  EXPECT_TRUE(
      fs::exists(MakeSessionPaths(data, "sim01", 2, "roughness2afc").log_tsv));
  const RunResult again =
      Relief({"simulate", protocol, "--model", kModel, "--observers", "3",
              "--data", data, "--resume"},
             dir);
  EXPECT_EQ(again.status, 0) << again.err;
  EXPECT_NE(again.out.find("sim01 ses-2: already complete"), std::string::npos)
      << again.out;
  EXPECT_NE(again.out.find("sim02 ses-1: already complete"), std::string::npos);
}

// The image-computable observer against the physical reference: the
// reference images are the rough-surface renders, measured and logged.
TEST(SimulateCliTest, ContrastObserverAgainstThePhysicalReference) {
  TempDir dir;
  const std::string data = dir / "data";
  const RunResult r =
      Relief({"simulate", ExamplesDir() + "/quest-physical.toml", "--model",
              "contrast:noise=0.1,seed=3,realtime=false", "--data", data},
             dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const LogTable log =
      ReadLog(MakeSessionPaths(data, "sim01", 1, "questphysical").log_tsv);
  ASSERT_EQ(log.rows.size(), 90u);
  // Patches are at random offsets, so each trial's reference differs; the
  // mean contrast per angle follows the surface.
  std::map<std::string, std::pair<double, int>> contrast_by_theta;
  for (size_t i = 0; i < log.rows.size(); ++i) {
    EXPECT_EQ(log.Get(i, "reference_mode"), "physical");
    const std::string& c = log.Get(i, "reference_contrast");
    ASSERT_NE(c, "n/a");
    ASSERT_GT(std::stod(c), 0.0);
    ASSERT_NE(log.Get(i, "test_contrast"), "n/a");
    auto& [sum, count] = contrast_by_theta[log.Get(i, "theta_deg")];
    sum += std::stod(c);
    ++count;
  }
  ASSERT_EQ(contrast_by_theta.size(), 3u);
  auto mean = [&](const char* theta) {
    const auto& [sum, count] = contrast_by_theta[theta];
    return sum / count;
  };
  // The reference's contrast rises toward grazing light.
  EXPECT_LT(mean("30"), mean("50"));
  EXPECT_LT(mean("50"), mean("70"));
}

TEST(SimulateCliTest, BadInputIsOneLineAndStatus2) {
  TempDir dir;
  const std::string protocol = ExamplesDir() + "/roughness-2afc.toml";
  const std::string data = dir / "data";
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"simulate", protocol, "--model", "psychometric:alpha=0.1", "--data",
        data},
       "--model: the psychometric model needs beta="},
      {{"simulate", protocol, "--model",
        "psychometric:beta=3,alpha=0.1,gamma=1", "--data", data},
       "unknown key 'gamma'"},
      {{"simulate", protocol, "--model", kModel, "--observers", "0", "--data",
        data},
       "--observers"},
      {{"simulate", dir / "none.toml", "--model", kModel, "--data", data},
       "none.toml: file: cannot read"},
      {{"simulate", protocol, "--data", data}, "--model"},
  };
  for (const Case& c : cases) {
    const RunResult r = Relief(c.args, dir);
    EXPECT_EQ(r.status, 2) << c.message << "\n" << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
  }
  // Nothing was written by the refused runs.
  EXPECT_FALSE(fs::exists(data));
  // A session folder in the way of --session is refused, not overwritten.
  const std::string small = dir / "small.toml";
  WriteFile(small, testing::SmallConstantProtocol());
  ASSERT_EQ(Relief({"simulate", small, "--model", kModel, "--data", data}, dir)
                .status,
            0);
  const RunResult clash = Relief(
      {"simulate", small, "--model", kModel, "--data", data, "--session", "1"},
      dir);
  EXPECT_EQ(clash.status, 2);
  EXPECT_NE(clash.err.find("already exists"), std::string::npos) << clash.err;
  // Resuming after the protocol changed is refused (a session left running,
  // as a kill at its last moment would leave it).
  const std::string copy = dir / "copy.toml";
  WriteFile(copy, testing::SmallConstantProtocol());
  ASSERT_EQ(
      Relief({"simulate", copy, "--model", kModel, "--data", dir / "d2"}, dir)
          .status,
      0);
  const std::string json_path =
      MakeSessionPaths(dir / "d2", "sim01", 1, "small").session_json;
  nlohmann::json j = nlohmann::json::parse(ReadFile(json_path));
  j["status"] = "running";
  WriteFile(json_path, j.dump());
  WriteFile(copy, testing::SmallConstantProtocol() + "\n# edited\n");
  const RunResult changed = Relief(
      {"simulate", copy, "--model", kModel, "--data", dir / "d2", "--resume"},
      dir);
  EXPECT_EQ(changed.status, 2) << changed.out;
  EXPECT_NE(changed.err.find("changed since the session began"),
            std::string::npos)
      << changed.err;
  EXPECT_EQ(changed.err.find('\n'), changed.err.size() - 1) << changed.err;
}

// Whether row `ra` of `a` equals row `rb` of `b` in every column but the
// timing ones (onset, run).
bool SameRow(const LogTable& a, size_t ra, const LogTable& b, size_t rb) {
  for (size_t c = 0; c < a.header.size(); ++c) {
    if (a.header[c] == "onset" || a.header[c] == "run") continue;
    if (a.rows[ra][c] != b.rows[rb][c]) return false;
  }
  return true;
}

// As if the machine had crashed after a kill: relief simulate syncs its log
// per block, so the rows after the last sync may be gone (cut at any byte).
// Rows synced before the session file said "completed" are never lost, so
// only unfinished sessions lose any. Returns how many logs were cut back.
int LoseUnsyncedRows(const std::string& data,
                     const std::vector<std::string>& observers,
                     const std::string& task, internal::Rng& rng) {
  int cut = 0;
  for (const std::string& o : observers) {
    const SessionPaths p = MakeSessionPaths(data, o, 1, task);
    if (!fs::exists(p.log_tsv) || !fs::exists(p.session_json)) continue;
    const nlohmann::json j = nlohmann::json::parse(ReadFile(p.session_json));
    if (j["status"] == "completed") continue;
    const std::string text = ReadFile(p.log_tsv);
    const size_t header = text.find('\n') + 1;
    if (text.size() <= header) continue;
    const size_t keep =
        header + static_cast<size_t>(rng.Below(text.size() - header));
    fs::resize_file(p.log_tsv, keep);
    ++cut;
  }
  return cut;
}

// After a run of `data` (killed: `killed`) what each observer logged is a
// prefix of the reference `want` (a torn last line aside); counts in
// `mid_session` the logs a kill left with some but not all trials.
void ExpectPrefixesOfReference(const std::string& data,
                               const std::vector<std::string>& observers,
                               const std::string& task,
                               const std::vector<LogTable>& want, bool killed,
                               int* mid_session) {
  for (size_t i = 0; i < observers.size(); ++i) {
    const SessionPaths p = MakeSessionPaths(data, observers[i], 1, task);
    if (!fs::exists(p.log_tsv)) continue;
    std::string text = ReadFile(p.log_tsv);
    text.resize(text.rfind('\n') + 1);
    const LogTable got = ParseLog(text).table.value_or(LogTable{});
    ASSERT_LE(got.rows.size(), want[i].rows.size());
    if (killed && !got.rows.empty() && got.rows.size() < want[i].rows.size()) {
      ++*mid_session;
    }
    for (size_t row = 0; row < got.rows.size(); ++row) {
      ASSERT_TRUE(SameRow(want[i], row, got, row))
          << observers[i] << " row " << row + 1;
    }
  }
}

// The sessions of `data`, resumed to their end, are those of the reference
// `want`: every row, completed, one session, nothing staged left behind.
void ExpectCompleteAsReference(const std::string& data,
                               const std::vector<std::string>& observers,
                               const std::string& task,
                               const std::vector<LogTable>& want) {
  for (size_t i = 0; i < observers.size(); ++i) {
    const SessionPaths p = MakeSessionPaths(data, observers[i], 1, task);
    const LogTable got = ReadLog(p.log_tsv);
    ASSERT_EQ(got.rows.size(), want[i].rows.size()) << observers[i];
    for (size_t row = 0; row < got.rows.size(); ++row) {
      ASSERT_TRUE(SameRow(want[i], row, got, row))
          << observers[i] << " row " << row + 1;
    }
    const nlohmann::json j = nlohmann::json::parse(ReadFile(p.session_json));
    EXPECT_EQ(j["status"], "completed");
    EXPECT_EQ(ExistingSessions(data, observers[i]), std::vector<int>{1});
    // No staged folders or temporary files left behind.
    for (const auto& entry : fs::recursive_directory_iterator(data)) {
      const std::string name = entry.path().filename().string();
      EXPECT_EQ(name.find(".partial"), std::string::npos) << entry.path();
      EXPECT_EQ(name.find(".tmp"), std::string::npos) << entry.path();
    }
  }
}

// Kills `relief simulate` with SIGKILL at many moments (several times per
// session), resumes, and compares the completed logs with an uninterrupted
// run: no finished trial lost or duplicated, every column equal but the
// timing ones.
void KillAndResume(const std::string& protocol_text, const std::string& task,
                   int rounds, uint64_t seed, bool lose_unsynced_rows = false) {
  TempDir dir;
  const std::string protocol = dir / "protocol.toml";
  WriteFile(protocol, protocol_text);
  const std::vector<std::string> observers = {"sim01", "sim02"};
  const std::string reference = dir / "reference";
  // The delays span an uninterrupted run: the shortest of three, since one
  // run slowed by the machine's load (a parallel test, a cold cache) made
  // most delays outlast the runs that followed, and few kills landed.
  long duration_us = 0;
  for (int run = 0; run < 3; ++run) {
    const std::string out =
        run == 0 ? reference : dir / ("timing" + std::to_string(run));
    const auto start = std::chrono::steady_clock::now();
    const RunResult full = Relief({"simulate", protocol, "--model", kModel,
                                   "--observers", "2", "--data", out},
                                  dir);
    const long us =
        static_cast<long>(std::chrono::duration_cast<std::chrono::microseconds>(
                              std::chrono::steady_clock::now() - start)
                              .count());
    ASSERT_EQ(full.status, 0) << full.err;
    duration_us = run == 0 ? us : std::min(duration_us, us);
    if (run > 0) fs::remove_all(out);
  }
  // Most of a short simulate is the executable's start-up: half the kills
  // land after it (`relief --version` takes about as long), half anywhere.
  const auto check_start = std::chrono::steady_clock::now();
  ASSERT_EQ(Relief({"--version"}, dir).status, 0);
  const long startup_us = std::min(
      duration_us,
      static_cast<long>(std::chrono::duration_cast<std::chrono::microseconds>(
                            std::chrono::steady_clock::now() - check_start)
                            .count()));
  std::vector<LogTable> want;
  for (const std::string& o : observers) {
    want.push_back(ReadLog(MakeSessionPaths(reference, o, 1, task).log_tsv));
  }
  internal::Rng rng(seed);
  int kills_that_landed = 0;
  int kills_mid_session = 0;  // left a log with some but not all trials
  int rows_lost = 0;          // logs cut back after a kill
  // Losing rows needs a kill while a session is unfinished, which the random
  // delays do not always give (start-up takes milliseconds), and a load
  // spike can make many runs finish before their kill: up to five times the
  // rounds until both have happened.
  const auto need_more = [&] {
    return kills_that_landed <= rounds / 4 ||
           (lose_unsynced_rows && rows_lost == 0);
  };
  for (int round = 0; round < rounds || (need_more() && round < 5 * rounds);
       ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    const std::string data = dir / ("data" + std::to_string(round));
    const int kills = 1 + static_cast<int>(rng.Below(4));
    for (int k = 0; k < kills; ++k) {
      const long from = rng.Below(2) ? startup_us : 0;
      const long delay =
          from + static_cast<long>(
                     rng.Below(static_cast<uint64_t>(duration_us - from) + 1));
      std::vector<std::string> args = {"simulate", protocol,      "--model",
                                       kModel,     "--observers", "2",
                                       "--data",   data,          "--quiet"};
      if (k > 0) args.push_back("--resume");
      const RunResult r = Relief(args, dir, delay);
      if (r.status == -SIGKILL) ++kills_that_landed;
      ASSERT_TRUE(r.status == 0 || r.status == -SIGKILL) << r.err;
      if (lose_unsynced_rows && r.status == -SIGKILL) {
        rows_lost += LoseUnsyncedRows(data, observers, task, rng);
      }
      ASSERT_NO_FATAL_FAILURE(
          ExpectPrefixesOfReference(data, observers, task, want,
                                    r.status == -SIGKILL, &kills_mid_session));
    }
    const RunResult finish =
        Relief({"simulate", protocol, "--model", kModel, "--observers", "2",
                "--data", data, "--resume"},
               dir);
    ASSERT_EQ(finish.status, 0) << finish.err;
    ASSERT_NO_FATAL_FAILURE(
        ExpectCompleteAsReference(data, observers, task, want));
    fs::remove_all(data);
  }
  // The delays span an uninterrupted run, so many kills land while one runs
  // (how many depends on the machine's load).
  EXPECT_GT(kills_that_landed, rounds / 4);
  std::printf("%d kills landed, %d of them mid-session, %d logs cut back\n",
              kills_that_landed, kills_mid_session, rows_lost);
  if (lose_unsynced_rows) {
    EXPECT_GT(rows_lost, 0);
  }
}

std::string Lengthen(std::string text, const std::string& from,
                     const std::string& to) {
  text.replace(text.find(from), from.size(), to);
  return text;
}

TEST(SimulateCliTest, SigkillAtManyMomentsThenResumeConstant) {
  // 2 practice + 6 conditions x 8 repetitions.
  KillAndResume(Lengthen(testing::SmallConstantProtocol(), "repetitions = 4",
                         "repetitions = 8"),
                "small", 12, 1);
}

TEST(SimulateCliTest, SigkillAtManyMomentsThenResumeStaircase) {
  // 4 staircases of up to 20 trials, ending on 3 reversals after 8.
  KillAndResume(Lengthen(Lengthen(testing::SmallStaircaseProtocol(),
                                  "max_trials = 12", "max_trials = 20"),
                         "min_trials = 4", "min_trials = 8"),
                "stairs", 12, 2);
}

TEST(SimulateCliTest, ResumeRegeneratesRowsACrashLost) {
  // Rows are lost only by a kill while a session is unfinished: sessions of
  // 20 blocks make that a good part of a run's time (with 2 blocks it was a
  // few milliseconds of a run that is mostly start-up, and some runs of
  // this test saw no such kill).
  KillAndResume(Lengthen(Lengthen(testing::SmallConstantProtocol(),
                                  "repetitions = 4", "repetitions = 40"),
                         "blocks = 2", "blocks = 20"),
                "small", 8, 3, /*lose_unsynced_rows=*/true);
}

// Starts relief with `args`, stdout and stderr to files in `dir` named
// after `tag`.
pid_t Spawn(const std::vector<std::string>& args, const TempDir& dir,
            const std::string& tag) {
  std::vector<std::string> argv = {kRelief};
  argv.insert(argv.end(), args.begin(), args.end());
  return ::relief::testing::StartProcess(argv, dir / (tag + ".out"),
                                         dir / (tag + ".err"));
}

// Two `relief simulate --resume` of one batch started at random moments
// relative to each other, 5 times (50 at the library level, where a
// process costs no start-up: SessionTest): the session's lock lets one run
// it; the
// other waits and finds it complete (or gives up, in use). Whatever the
// timing, the record is that of one uninterrupted run: one session, one
// completed run with its end time, every row of run 1, the rows of the
// reference run. (Before the lock covered the session file, a resume
// started during a run left run 1 "interrupted" and a phantom run 2.)
TEST(SimulateCliTest, TwoProcessesOnOneSessionNeverBothRunIt) {
  TempDir dir;
  const std::string protocol = dir / "protocol.toml";
  WriteFile(protocol, Lengthen(testing::SmallConstantProtocol(),
                               "repetitions = 4", "repetitions = 20"));
  const std::string model = std::string(kModel) + ",realtime=false";
  const std::string reference = dir / "reference";
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(Relief({"simulate", protocol, "--model", model, "--data", reference,
                    "--quiet"},
                   dir)
                .status,
            0);
  const long duration_us =
      static_cast<long>(std::chrono::duration_cast<std::chrono::microseconds>(
                            std::chrono::steady_clock::now() - t0)
                            .count());
  const LogTable want =
      ReadLog(MakeSessionPaths(reference, "sim01", 1, "small").log_tsv);
  internal::Rng rng(12);
  int overlapped = 0, waited_and_found_complete = 0;
  for (int round = 0; round < 5; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    const std::string data = dir / ("data" + std::to_string(round));
    const std::vector<std::string> args = {
        "simulate", protocol, "--model", model, "--data", data, "--resume"};
    const long delay =
        static_cast<long>(rng.Below(static_cast<uint64_t>(duration_us) + 1));
    const auto start_a = std::chrono::steady_clock::now();
    const pid_t a = Spawn(args, dir, "a");
    std::this_thread::sleep_for(std::chrono::microseconds(delay));
    const pid_t b = Spawn(args, dir, "b");
    const int status_a = ::relief::testing::WaitForExit(a);
    const auto end_a = std::chrono::steady_clock::now();
    const int status_b = ::relief::testing::WaitForExit(b);
    if (end_a > start_a + std::chrono::microseconds(delay)) ++overlapped;
    for (const auto& [status, tag] :
         {std::pair{status_a, "a"}, std::pair{status_b, "b"}}) {
      const std::string err = ReadFile(dir / (std::string(tag) + ".err"));
      const std::string out = ReadFile(dir / (std::string(tag) + ".out"));
      // 0: it ran the session, or found it complete; 1: it gave up waiting
      // for the other.
      ASSERT_TRUE(status == 0 ||
                  (status == 1 &&
                   err.find("in use by another process") != std::string::npos))
          << tag << " exit " << status << ": " << err;
      if (out.find("already complete") != std::string::npos) {
        ++waited_and_found_complete;
      }
    }
    ASSERT_EQ(ExistingSessions(data, "sim01"), std::vector<int>{1});
    const SessionPaths p = MakeSessionPaths(data, "sim01", 1, "small");
    const nlohmann::json j = nlohmann::json::parse(ReadFile(p.session_json));
    EXPECT_EQ(j["status"], "completed");
    ASSERT_EQ(j["runs"].size(), 1u) << j["runs"].dump();
    EXPECT_EQ(j["runs"][0]["status"], "completed");
    EXPECT_FALSE(j["runs"][0]["ended"].is_null());
    const LogTable got = ReadLog(p.log_tsv);
    ASSERT_EQ(got.rows.size(), want.rows.size());
    EXPECT_EQ(j["trials_logged"], got.rows.size());
    for (size_t row = 0; row < got.rows.size(); ++row) {
      EXPECT_EQ(got.Get(row, "run"), "1");
      for (size_t c = 0; c < got.header.size(); ++c) {
        if (got.header[c] == "onset") continue;
        ASSERT_EQ(got.rows[row][c], want.rows[row][c])
            << "row " << row + 1 << " column " << got.header[c];
      }
    }
    for (const auto& entry : fs::recursive_directory_iterator(data)) {
      const std::string name = entry.path().filename().string();
      EXPECT_EQ(name.find(".partial"), std::string::npos) << entry.path();
      EXPECT_EQ(name.find(".tmp"), std::string::npos) << entry.path();
    }
    fs::remove_all(data);
  }
  std::printf("%d of 5 rounds overlapped, %d runs found it complete\n",
              overlapped, waited_and_found_complete);
  // The delays span one run, so the two processes mostly overlap.
  EXPECT_GE(overlapped, 3);
}

}  // namespace
}  // namespace relief::protocols
