// End-to-end tests of `relief stimuli` (and of the contrast observer of
// `relief simulate`) through the executable: skip what is done, shards and
// merge, equality with `relief render`, interruptions, bad input.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <set>
#include <thread>

#include "app/progress.h"
#include "relief/protocols/data_log.h"
#include "relief/protocols/stimulus_manifest.h"
#include "relief/stimuli/image_io.h"
#include "tests/protocols/test_util.h"
#include "tests/stimuli/process.h"

namespace relief::protocols {
namespace {

namespace fs = std::filesystem;
using testing::ExamplesDir;
using testing::ReadFile;
using testing::TempDir;
using testing::WriteFile;

const std::string kRelief = ::relief::testing::ReliefBinary();

using RunResult = ::relief::testing::ProcessResult;

// Runs relief with `args`; with kill_after_ms >= 0, sends `signal` after
// that many milliseconds (if it is still running).
RunResult Relief(const std::vector<std::string>& args, const TempDir& dir,
                 long kill_after_ms = -1, int signal = SIGKILL) {
  std::vector<std::string> argv = {kRelief};
  argv.insert(argv.end(), args.begin(), args.end());
  ::relief::testing::ProcessOptions options;
  options.kill_after = std::chrono::milliseconds(kill_after_ms);
  options.kill_signal = signal;
  return ::relief::testing::RunProcess(argv, dir.path(), options);
}

// "... N rendered, M up to date ..." of the summary line.
std::pair<int, int> Counts(const RunResult& r) {
  const size_t rendered = r.out.find(" rendered, ");
  const size_t colon = r.out.rfind(": ", rendered);
  if (rendered == std::string::npos || colon == std::string::npos ||
      r.out.find(" up to date", rendered) == std::string::npos) {
    ADD_FAILURE() << "no summary in: " << r.out << r.err;
    return {-1, -1};
  }
  return {std::stoi(r.out.substr(colon + 2)),
          std::stoi(r.out.substr(rendered + 11))};
}

std::vector<ManifestRow> Manifest(const std::string& path) {
  Result<std::vector<ManifestRow>> rows = ParseManifest(ReadFile(path));
  EXPECT_TRUE(rows.ok()) << path << ": " << rows.status().message();
  return rows.ok() ? std::move(*rows) : std::vector<ManifestRow>{};
}

// Every file under `dir` (names relative to it) and its bytes.
std::map<std::string, std::string> Files(const std::string& dir) {
  std::map<std::string, std::string> files;
  if (!fs::exists(dir)) return files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    files[fs::relative(e.path(), dir).string()] = ReadFile(e.path().string());
  }
  return files;
}

ino_t Inode(const std::string& path) {
  struct stat st {};
  EXPECT_EQ(stat(path.c_str(), &st), 0) << path;
  return st.st_ino;
}

// The small constant protocol (8 stimuli at offset 0) at `size` pixels.
std::string SmallProtocol(const std::string& size = "24",
                          const std::string& s_levels = "[0.0, 0.05, 0.1]") {
  std::string text = testing::SmallConstantProtocol();
  text.replace(text.find("[0.0, 0.05, 0.1]"), 16, s_levels);
  return text + "[stimulus]\nsize_px = " + size + "\n";
}

const std::string kDefaultProtocol = ExamplesDir() + "/roughness-2afc.toml";

TEST(StimuliCliTest, TheDefaultProtocolTwiceRendersNothingTheSecondTime) {
  TempDir dir;
  const std::string out = dir / "out";
  const RunResult first =
      Relief({"stimuli", kDefaultProtocol, "--out", out}, dir);
  ASSERT_EQ(first.status, 0) << first.err;
  EXPECT_EQ(Counts(first), std::make_pair(28, 0));
  EXPECT_EQ(first.err, "");  // not a terminal: no progress bar
  const std::vector<ManifestRow> rows = Manifest(out + "/manifest.tsv");
  ASSERT_EQ(rows.size(), 28u);
  std::map<std::string, ino_t> inodes;
  for (const ManifestRow& row : rows) {
    inodes[row[1]] = Inode(out + "/" + row[1]);
  }
  const std::map<std::string, std::string> before = Files(out);
  EXPECT_EQ(before.size(), 28u + 2);
  const RunResult second =
      Relief({"stimuli", kDefaultProtocol, "--out", out}, dir);
  ASSERT_EQ(second.status, 0) << second.err;
  EXPECT_EQ(Counts(second), std::make_pair(0, 28));
  EXPECT_EQ(Files(out), before);
  for (const auto& [file, inode] : inodes) {
    EXPECT_EQ(Inode(out + "/" + file), inode) << file << " was rewritten";
  }
  // --force renders all of them again, to the same bytes.
  const RunResult forced =
      Relief({"stimuli", kDefaultProtocol, "--out", out, "--force"}, dir);
  EXPECT_EQ(Counts(forced), std::make_pair(28, 0));
  EXPECT_EQ(Files(out), before);
}

TEST(StimuliCliTest, OneChangedLevelRendersOnlyItsStimuli) {
  TempDir dir;
  const std::string protocol = dir / "p.toml";
  std::string text = ReadFile(kDefaultProtocol);
  WriteFile(protocol, text);
  const std::string out = dir / "out";
  ASSERT_EQ(Relief({"stimuli", protocol, "--out", out}, dir).status, 0);
  const std::vector<ManifestRow> before = Manifest(out + "/manifest.tsv");
  text.replace(text.find("0.04, 0.08"), 10, "0.05, 0.08");
  WriteFile(protocol, text);
  const RunResult r = Relief({"stimuli", protocol, "--out", out}, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  // s = 0.05 at four theta: four new 2.5d stimuli; the rest is up to date.
  EXPECT_EQ(Counts(r), std::make_pair(4, 24));
  const std::vector<ManifestRow> after = Manifest(out + "/manifest.tsv");
  ASSERT_EQ(after.size(), 28u);
  std::set<std::string> old_files;
  for (const ManifestRow& row : before) old_files.insert(row[1]);
  int fresh = 0;
  for (const ManifestRow& row : after) {
    if (!old_files.count(row[1])) {
      ++fresh;
      EXPECT_EQ(ManifestValue(row, "s"), "0.050000000000000003");
    }
  }
  EXPECT_EQ(fresh, 4);
}

TEST(StimuliCliTest, ShardsUnionIsTheUnshardedSetByteForByte) {
  TempDir dir;
  const std::string protocol = dir / "p.toml";
  WriteFile(protocol, SmallProtocol());
  const std::string whole = dir / "whole";
  ASSERT_EQ(Relief({"stimuli", protocol, "--out", whole}, dir).status, 0);
  std::map<std::string, std::string> images;
  int rendered = 0;
  std::vector<std::string> dirs;
  for (int i = 1; i <= 3; ++i) {
    const std::string shard = std::to_string(i) + "/3";
    dirs.push_back(dir / ("shard" + std::to_string(i)));
    const RunResult r = Relief({"stimuli", protocol, "--out", dirs.back(),
                                "--shard", shard, "--jobs", "1"},
                               dir);
    ASSERT_EQ(r.status, 0) << r.err;
    rendered += Counts(r).first;
    for (const auto& [name, bytes] : Files(dirs.back())) {
      if (name.rfind("manifest", 0) == 0) continue;
      EXPECT_TRUE(images.emplace(name, bytes).second) << name << " twice";
    }
  }
  EXPECT_EQ(rendered, 8);
  std::map<std::string, std::string> expected = Files(whole);
  expected.erase("manifest.tsv");
  expected.erase("manifest.json");
  EXPECT_EQ(images, expected);
  std::vector<std::string> merge = {"stimuli", "--merge"};
  merge.insert(merge.end(), dirs.begin(), dirs.end());
  merge.push_back("--out");
  merge.push_back(dir / "merged");
  const RunResult m = Relief(merge, dir);
  ASSERT_EQ(m.status, 0) << m.err;
  EXPECT_EQ(Files(dir / "merged"), Files(whole));
  // Shards written into one folder at the same time merge in place.
  const std::string shared = dir / "shared";
  std::vector<std::thread> runs;
  for (int i = 1; i <= 3; ++i) {
    runs.emplace_back([&, i] {
      TempDir own;
      const RunResult r = Relief({"stimuli", protocol, "--out", shared,
                                  "--shard", std::to_string(i) + "/3"},
                                 own);
      EXPECT_EQ(r.status, 0) << r.err;
    });
  }
  for (std::thread& t : runs) t.join();
  ASSERT_EQ(Relief({"stimuli", "--merge", shared}, dir).status, 0);
  EXPECT_EQ(ReadFile(shared + "/manifest.tsv"),
            ReadFile(whole + "/manifest.tsv"));
  EXPECT_EQ(ReadFile(shared + "/manifest.json"),
            ReadFile(whole + "/manifest.json"));
}

TEST(StimuliCliTest, MergeRefusesShardsOfDifferentSets) {
  TempDir dir;
  const std::string protocol = dir / "p.toml";
  WriteFile(protocol, SmallProtocol());
  ASSERT_EQ(
      Relief({"stimuli", protocol, "--out", dir / "a", "--shard", "1/2"}, dir)
          .status,
      0);
  // The other half of another protocol, of a grid, of a 3-way split.
  const std::string other = dir / "q.toml";
  WriteFile(other, SmallProtocol("24", "[0.0, 0.05, 0.2]"));
  ASSERT_EQ(
      Relief({"stimuli", other, "--out", dir / "b", "--shard", "2/2"}, dir)
          .status,
      0);
  ASSERT_EQ(Relief({"stimuli", "--grid", "s=0,0.1", "--size", "8x8", "--out",
                    dir / "c", "--shard", "2/2"},
                   dir)
                .status,
            0);
  ASSERT_EQ(
      Relief({"stimuli", protocol, "--out", dir / "d", "--shard", "2/3"}, dir)
          .status,
      0);
  for (const char* other_dir : {"b", "c", "d"}) {
    const RunResult r =
        Relief({"stimuli", "--merge", dir / "a", dir / other_dir}, dir);
    EXPECT_EQ(r.status, 2) << other_dir;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("relief stimuli: --merge: ", 0), 0u) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "a/manifest.tsv"));
  const RunResult missing = Relief({"stimuli", "--merge", dir / "a"}, dir);
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.err.find("shard 2/2 is missing"), std::string::npos);
}

TEST(StimuliCliTest, ImagesEqualReliefRenderOfTheSameCondition) {
  TempDir dir;
  const std::string protocol = dir / "p.toml";
  // Every mode, a curved object and non-zero offsets (one session's).
  std::string text = testing::SmallConstantProtocol();
  text.replace(text.find("object = \"plane\""), 16, "object = \"sphere\"");
  text.replace(text.find("[practice]"), 10,
               "[reference]\nmode = \"blackshot\"\n[practice]");
  WriteFile(protocol, text +
                          "[stimulus]\nsize_px = [40, 30]\nroughness = 0.5\n"
                          "profile = \"smooth\"\nfiducial = 0.45\n");
  const std::string out = dir / "out";
  const RunResult r =
      Relief({"stimuli", protocol, "--out", out, "--observer", "sim01"}, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::vector<ManifestRow> rows = Manifest(out + "/manifest.tsv");
  ASSERT_GT(rows.size(), 20u);
  std::set<std::string> modes;
  for (size_t i = 0; i < rows.size(); i += 9) {  // a sample, for time
    const ManifestRow& row = rows[i];
    auto v = [&row](const char* c) { return ManifestValue(row, c); };
    modes.insert(v("mode"));
    std::vector<std::string> args = {"render",
                                     "--texture",
                                     v("texture"),
                                     "--object",
                                     v("object"),
                                     "--mode",
                                     v("mode"),
                                     "--size",
                                     v("width_px") + "x" + v("height_px"),
                                     "--offset",
                                     v("offset_x") + "," + v("offset_y"),
                                     "--texture-scale",
                                     v("texture_scale"),
                                     "--background",
                                     v("background"),
                                     "--theta",
                                     v("theta_deg"),
                                     "--phi",
                                     v("phi_deg"),
                                     "--out",
                                     dir / "render.png"};
    if (v("s") != "n/a") {
      args.insert(args.end(), {"--s", v("s"), "--fiducial", v("fiducial"),
                               "--profile", v("profile")});
    }
    if (v("roughness") != "n/a") {
      args.insert(args.end(), {"--roughness", v("roughness")});
    }
    const RunResult rendered = Relief(args, dir);
    ASSERT_EQ(rendered.status, 0) << rendered.err;
    EXPECT_EQ(ReadFile(dir / "render.png"), ReadFile(out + "/" + v("file")))
        << v("file");
    EXPECT_NE(v("offset_x") + v("offset_y"), "00");
  }
  EXPECT_EQ(modes, (std::set<std::string>{"2.5d", "blackshot"}));
}

TEST(StimuliCliTest, TheGridRendersEachDistinctImageOnce) {
  TempDir dir;
  const std::string out = dir / "out";
  const RunResult r = Relief(
      {"stimuli", "--grid", "mode=diffuse,2.5d;s=0,0.05,0.09;theta=10:80:10",
       "--object", "cylinder", "--size", "16x12", "--out", out},
      dir);
  ASSERT_EQ(r.status, 0) << r.err;
  // Diffuse ignores s: 8 diffuse + 24 2.5d stimuli from 48 cells.
  EXPECT_EQ(Counts(r), std::make_pair(32, 0));
  const std::vector<ManifestRow> rows = Manifest(out + "/manifest.tsv");
  ASSERT_EQ(rows.size(), 32u);
  EXPECT_EQ(ManifestValue(rows[0], "mode"), "diffuse");
  EXPECT_EQ(ManifestValue(rows[0], "conditions"), "1,9,17");
  EXPECT_EQ(ManifestValue(rows[0], "object"), "cylinder");
  EXPECT_EQ(ManifestValue(rows[8], "s"), "0");
  EXPECT_EQ(ManifestValue(rows[31], "theta_deg"), "80");
  // The plane without a size takes the texture's (the plane contract).
  const RunResult plane =
      Relief({"stimuli", "--grid", "theta=30", "--out", dir / "plane"}, dir);
  ASSERT_EQ(plane.status, 0) << plane.err;
  const std::vector<ManifestRow> p = Manifest(dir / "plane/manifest.tsv");
  ASSERT_EQ(p.size(), 1u);
  ASSERT_EQ(
      Relief({"render", "--theta", "30", "--out", dir / "r.png"}, dir).status,
      0);
  EXPECT_EQ(ReadFile(dir / ("plane/" + p[0][1])), ReadFile(dir / "r.png"));
}

TEST(StimuliCliTest, GridErrorsAreOneLineNamingTheBadPart) {
  TempDir dir;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"thta=10", "--grid 'thta=10': unknown key 'thta'"},
      {"theta=10:x:10", "--grid theta '10:x:10'"},
      {"s=0,2", "--grid 's=0,2': s = 2 is outside [0, 1]"},
      {"mode=diffuse,difuse", "--grid 'mode=diffuse,difuse': mode 'difuse'"},
      {"theta", "--grid 'theta': not KEY=VALUES"},
      {"theta=", "--grid 'theta=': no values"},
      {"s=0;s=1", "--grid 's=1': key 's' given twice"},
      {"s=0;;theta=1", "--grid: an empty part"},
      {"offset_x=0.5", "--grid 'offset_x=0.5': offset 0.5 is not a whole"},
      {"size=0x4", "--grid 'size=0x4': size '0x4'"},
      {"texture=builtin:nope", "'builtin:nope' is not a built-in texture"},
      {"theta=200", "theta = 200 degrees is outside [0, 180]"},
      {"object=cube", "object 'cube' is not plane"},
      {"theta=10,10", "value '10' given twice"},
  };
  for (const auto& [grid, message] : cases) {
    const RunResult r =
        Relief({"stimuli", "--grid", grid, "--out", dir / "out"}, dir);
    EXPECT_EQ(r.status, 2) << grid;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << grid << ": " << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(StimuliCliTest, BadInputIsOneLineAndStatus2) {
  TempDir dir;
  const std::string protocol = dir / "p.toml";
  WriteFile(protocol, SmallProtocol());
  WriteFile(dir / "file", "x");
  const std::string out = dir / "out";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"stimuli", protocol, "--out", out, "--shard", "0/3"}, "'0/3'"},
      {{"stimuli", protocol, "--out", out, "--shard", "4/3"}, "'4/3'"},
      {{"stimuli", protocol, "--out", out, "--shard", "x"}, "--shard 'x'"},
      {{"stimuli", protocol, "--out", dir / "file/sub"}, "--out"},
      {{"stimuli", protocol, "--out", "/proc/relief-nope"}, "--out"},
      {{"stimuli", protocol, "--out", out, "--backend", "vulkan"},
       "--backend 'vulkan'"},
      {{"stimuli", protocol, "--out", out, "--format", "xyz"}, "--format xyz"},
      {{"stimuli", protocol, "--out", out, "--texture", "a.png"},
       "--texture is only used with --grid"},
      {{"stimuli", protocol, "--out", out, "--levels", "0.1"},
       "--levels is for staircase designs"},
      {{"stimuli", protocol, "--out", out, "--session", "2"},
       "--session needs --observer"},
      {{"stimuli", protocol, "--out", out, "--observer", "a-b"},
       "--observer 'a-b'"},
      {{"stimuli", protocol, "--grid", "s=0", "--out", out}, "exactly one"},
      {{"stimuli", "--out", out}, "exactly one"},
      {{"stimuli", protocol}, "--out DIR is required"},
      {{"stimuli", dir / "none.toml", "--out", out}, "none.toml: file: cannot"},
      {{"stimuli", "--merge", dir / "nothing"}, "--merge"},
      {{"stimuli", "--merge", out, "--force"}, "--force is not used"},
  };
  for (const auto& [args, message] : cases) {
    const RunResult r = Relief(args, dir);
    EXPECT_EQ(r.status, 2) << message;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(out));
  // A bad protocol: every problem, one per line, status 2.
  WriteFile(dir / "bad.toml", "[experiment]\ntask = \"t\"\n");
  const RunResult bad =
      Relief({"stimuli", dir / "bad.toml", "--out", out}, dir);
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("bad.toml:"), std::string::npos) << bad.err;
}

// Interruptions at many moments: SIGKILL leaves only whole images (under
// their final names) and a manifest of whole images; SIGINT stops cleanly
// with status 130; a rerun completes the set, equal to an uninterrupted run.
TEST(StimuliCliTest, InterruptedRunsLeaveNoPartialFilesAndRerunsComplete) {
  TempDir dir;
  const std::string protocol = dir / "p.toml";
  std::string text = SmallProtocol("96");  // ~480 stimuli
  text.replace(text.find("repetitions = 4"), 15, "repetitions = 40");
  WriteFile(protocol, text);
  const std::vector<std::string> base = {"stimuli", protocol, "--observer",
                                         "sim01",   "--jobs", "2"};
  auto with_out = [&base](const std::string& out) {
    std::vector<std::string> args = base;
    args.push_back("--out");
    args.push_back(out);
    return args;
  };
  const std::string reference = dir / "reference";
  const auto t0 = std::chrono::steady_clock::now();
  const RunResult full = Relief(with_out(reference), dir);
  const long full_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                           std::chrono::steady_clock::now() - t0)
                           .count();
  ASSERT_EQ(full.status, 0) << full.err;
  const std::map<std::string, std::string> expected = Files(reference);
  ASSERT_GT(expected.size(), 100u);

  const std::string out = dir / "out";
  int interrupted = 0;
  int listed = 0;  // interruptions after a manifest checkpoint
  for (int k = 1; k <= 8; ++k) {
    const int signal = k % 4 == 0 ? SIGINT : SIGKILL;
    const RunResult r = Relief(with_out(out), dir, full_ms * k / 9, signal);
    if (r.status == 0) continue;  // finished first: nothing to check
    ++interrupted;
    // SIGINT stops cleanly (130) once relief stimuli runs; one that comes
    // during start-up, before it has written anything, kills it.
    if (signal == SIGINT) {
      EXPECT_TRUE(r.status == 130 || r.status == -SIGINT) << r.status << r.err;
    } else {
      EXPECT_EQ(r.status, -SIGKILL) << r.err;
    }
    // Every file under its final name is whole: equal to the reference.
    for (const auto& [name, bytes] : Files(out)) {
      if (name.find(".partial") != std::string::npos) {
        EXPECT_EQ(signal, SIGKILL) << name << " left by SIGINT";
        EXPECT_EQ(name.rfind(".relief-stimuli-all.partial/", 0), 0u) << name;
        continue;
      }
      if (name.rfind("manifest", 0) == 0) continue;
      // A temporary beside its final name (".NAME.PID.N.tmp", never read
      // as the file), left by a kill in the middle of an atomic write.
      const std::string base_name = fs::path(name).filename().string();
      if (base_name.front() == '.' && base_name.ends_with(".tmp")) {
        EXPECT_EQ(signal, SIGKILL) << name << " left by SIGINT";
        continue;
      }
      ASSERT_TRUE(expected.count(name)) << name;
      EXPECT_EQ(bytes, expected.at(name)) << name << " is not whole";
    }
    // The manifest (once there) lists only whole images, rows equal to the
    // reference's.
    if (fs::exists(out + "/manifest.tsv")) {
      std::vector<ManifestRow> ref_rows = Manifest(reference + "/manifest.tsv");
      std::set<ManifestRow> ref(ref_rows.begin(), ref_rows.end());
      const std::vector<ManifestRow> rows = Manifest(out + "/manifest.tsv");
      for (const ManifestRow& row : rows) {
        EXPECT_TRUE(ref.count(row)) << row[1];
        EXPECT_TRUE(fs::exists(out + "/" + row[1])) << row[1];
      }
      listed += !rows.empty() && rows.size() < ref.size();
    }
  }
  const RunResult rest = Relief(with_out(out), dir);
  ASSERT_EQ(rest.status, 0) << rest.err;
  EXPECT_EQ(Files(out), expected);  // and no staging folder
  EXPECT_GT(interrupted, 0);
  // (How many interruptions came after a checkpoint depends on the
  // machine's speed; at least the first ones do not.)
  std::printf("%d interrupted runs, %d after a manifest checkpoint\n",
              interrupted, listed);
}

TEST(StimuliCliTest, AProgressBarOnATerminalOnly) {
  // 40 columns: "go [" + 29 + "] 0/10" (4 columns kept free).
  EXPECT_EQ(app::ProgressBar::Line("go", 0, 10, 0, 40),
            "go [" + std::string(29, '.') + "] 0/10");
  // Half done in 2 s: half the bar, 2.5 per second, 2 s left.
  EXPECT_EQ(app::ProgressBar::Line("go", 5, 10, 2.0, 80),
            "go [" + std::string(20, '#') + std::string(20, '.') +
                "] 5/10 2.5/s 0:02 left");
  EXPECT_EQ(app::ProgressBar::Line("go", 10, 10, 0.5, 12), "go 10/10 20/s");
  TempDir dir;
  const std::string protocol = dir / "p.toml";
  WriteFile(protocol, SmallProtocol());
  // Under a pseudo-terminal (script(1)), the bar is drawn on stderr.
  const std::string command = "script -qec '" + kRelief + " stimuli " +
                              protocol + " --out " + (dir / "out") +
                              "' /dev/null > " + (dir / "tty.txt");
  if (std::system(command.c_str()) != 0) GTEST_SKIP() << "no script(1)";
  const std::string tty = ReadFile(dir / "tty.txt");
  EXPECT_NE(tty.find("relief stimuli ["), std::string::npos) << tty;
  EXPECT_NE(tty.find("8/8"), std::string::npos) << tty;
  // Not a terminal: nothing on stderr.
  const RunResult quiet =
      Relief({"stimuli", protocol, "--out", dir / "out2"}, dir);
  EXPECT_EQ(quiet.status, 0);
  EXPECT_EQ(quiet.err, "");
}

TEST(SimulateContrastCliTest, TheContrastObserverJudgesRenderedStimuli) {
  TempDir dir;
  const std::string protocol = dir / "p.toml";
  WriteFile(protocol, SmallProtocol("32"));
  const std::string data = dir / "data";
  const RunResult r = Relief({"simulate", protocol, "--model",
                              "contrast:noise=0.01,seed=3,realtime=false",
                              "--observers", "2", "--data", data},
                             dir);
  ASSERT_EQ(r.status, 0) << r.err;
  // Its stimuli are those `relief stimuli --observer sim01` generates.
  const RunResult gen = Relief(
      {"stimuli", protocol, "--observer", "sim01", "--out", dir / "stim"}, dir);
  ASSERT_EQ(gen.status, 0) << gen.err;
  std::map<std::string, std::string> contrast_of;
  for (const ManifestRow& row : Manifest(dir / "stim/manifest.tsv")) {
    contrast_of[ManifestValue(row, "stimulus_hash")] =
        ManifestValue(row, "contrast");
  }
  const SessionPaths paths = MakeSessionPaths(data, "sim01", 1, "small");
  LogRead log = ParseLog(ReadFile(paths.log_tsv));
  ASSERT_TRUE(log.table.has_value()) << log.error;
  const LogTable& t = *log.table;
  ASSERT_EQ(t.rows.size(), 26u);
  int chose_higher = 0;
  for (size_t i = 0; i < t.rows.size(); ++i) {
    const std::string test = t.Get(i, "test_contrast");
    const std::string reference = t.Get(i, "reference_contrast");
    ASSERT_NE(test, "n/a");
    ASSERT_NE(reference, "n/a");
    // The logged contrast is the manifest's (shortest vs %.17g text).
    ASSERT_TRUE(contrast_of.count(t.Get(i, "test_hash")));
    EXPECT_EQ(std::stod(contrast_of[t.Get(i, "test_hash")]), std::stod(test));
    EXPECT_EQ(std::stod(contrast_of[t.Get(i, "reference_hash")]),
              std::stod(reference));
    const bool test_higher = std::stod(test) > std::stod(reference);
    chose_higher += (t.Get(i, "chose_test") == "1") == test_higher;
  }
  EXPECT_GE(chose_higher, 20);  // small noise: mostly the higher contrast
  EXPECT_NE(ReadFile(paths.session_json).find("cpu renderer"),
            std::string::npos);
  // Simulated again, the same responses (deterministic).
  const RunResult again = Relief(
      {"simulate", protocol, "--model",
       "contrast:noise=0.01,seed=3,realtime=false", "--data", dir / "data2"},
      dir);
  ASSERT_EQ(again.status, 0);
  const std::string a = ReadFile(paths.log_tsv);
  const std::string b =
      ReadFile(MakeSessionPaths(dir / "data2", "sim01", 1, "small").log_tsv);
  ASSERT_EQ(ParseLog(b).table->rows.size(), t.rows.size());
  for (size_t i = 0; i < t.rows.size(); ++i) {
    EXPECT_EQ(ParseLog(b).table->Get(i, "chose_test"), t.Get(i, "chose_test"));
  }
  // A parametric observer renders nothing.
  const RunResult psy =
      Relief({"simulate", protocol, "--model", "psychometric:alpha=0.05,beta=2",
              "--data", dir / "data3"},
             dir);
  ASSERT_EQ(psy.status, 0) << psy.err;
  LogRead plog = ParseLog(
      ReadFile(MakeSessionPaths(dir / "data3", "sim01", 1, "small").log_tsv));
  EXPECT_EQ(plog.table->Get(0, "test_contrast"), "n/a");
  // Physical stimuli are measured by the same observer: see
  // SimulateCliTest.ContrastObserverAgainstThePhysicalReference.
}

}  // namespace
}  // namespace relief::protocols
