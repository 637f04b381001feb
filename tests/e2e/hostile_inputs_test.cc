// Every subcommand of `relief` under hostile inputs: the seed corpora of the
// fuzzers and the cases that once crashed, hung or grew without bound
// (deep TOML, FIFOs and devices as files, oversized files, OBJ files with
// nan, huge indices, hostile material files and huge faces, undecodable
// textures, bad flags). Each run must exit 0, 1 or 2 (never a signal), say
// what is wrong on one line per problem, stay under a memory ceiling and end
// within a bound far above its normal time (a hang detector, not a
// performance test).
//
// RELIEF_HOSTILE_BINARY=PATH runs another build of relief against the same
// cases (to compare releases); the table of every case's exit status, peak
// memory and time is printed either way.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/stimuli/process.h"

namespace relief {
namespace {

namespace fs = std::filesystem;

// Far above any case's normal run (under a second on an idle 2-core
// machine, ten on a loaded one), far below a hang.
constexpr double kTimeBoundSeconds = 60;
// Peak resident memory of one run.
constexpr long kMemoryCeilingKb = 1L << 20;  // 1 GiB
// Lines of a message are one line each; none is longer than this.
constexpr size_t kMaxLineLength = 600;

struct Case {
  std::string name;
  std::vector<std::string> args;
};

struct Outcome {
  int exit_status = -1;  // -1: not exited normally
  int signal = 0;
  bool timed_out = false;
  long peak_rss_kb = 0;
  double seconds = 0;
  std::string err;
};

std::string Binary() {
  if (const char* b = std::getenv("RELIEF_HOSTILE_BINARY")) return b;
  return std::string(RELIEF_BINARY_DIR) + "/relief";
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

class Runner {
 public:
  explicit Runner(fs::path dir) : dir_(std::move(dir)) {}

  // Runs every case, `parallel` at a time, in its own working folder.
  std::vector<Outcome> RunAll(const std::vector<Case>& cases, int parallel) {
    std::vector<Outcome> out(cases.size());
    struct Running {
      pid_t pid;
      size_t index;
      std::chrono::steady_clock::time_point start;
    };
    std::vector<Running> running;
    size_t next = 0;
    while (next < cases.size() || !running.empty()) {
      while (next < cases.size() && int(running.size()) < parallel) {
        running.push_back(
            {Start(cases[next], next), next, std::chrono::steady_clock::now()});
        ++next;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      for (size_t r = 0; r < running.size();) {
        Outcome& o = out[running[r].index];
        const double elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                          running[r].start)
                .count();
        int status = 0;
        struct rusage usage {};
        pid_t done = wait4(running[r].pid, &status, WNOHANG, &usage);
        if (done == 0 && elapsed > kTimeBoundSeconds) {
          kill(running[r].pid, SIGKILL);
          o.timed_out = true;
          done = wait4(running[r].pid, &status, 0, &usage);
        }
        if (done == 0) {
          ++r;
          continue;
        }
        o.seconds = elapsed;
        o.peak_rss_kb = usage.ru_maxrss;
        if (WIFEXITED(status)) o.exit_status = WEXITSTATUS(status);
        if (WIFSIGNALED(status)) o.signal = WTERMSIG(status);
        o.err = Slurp(Folder(running[r].index) / "stderr.txt");
        running.erase(running.begin() + long(r));
      }
    }
    return out;
  }

  fs::path Folder(size_t index) const {
    return dir_ / ("run" + std::to_string(index));
  }

 private:
  pid_t Start(const Case& c, size_t index) {
    const fs::path folder = Folder(index);
    fs::create_directories(folder);
    const std::string binary = Binary();
    const std::string out = (folder / "stdout.txt").string();
    const std::string err = (folder / "stderr.txt").string();
    std::vector<std::string> args = c.args;
    for (std::string& a : args) {
      // {dir}: the case folder (outputs go there).
      for (size_t at; (at = a.find("{dir}")) != std::string::npos;) {
        a.replace(at, 5, folder.string());
      }
    }
    // No window may open: `relief run` and `view` must fail on their own.
    testing::ProcessOptions options;
    options.cwd = folder.string();
    options.null_stdin = true;
    options.unset_env = {"DISPLAY", "WAYLAND_DISPLAY"};
    args.insert(args.begin(), binary);
    return testing::StartProcess(args, out, err, options);
  }

  fs::path dir_;
};

// The hostile files, made in `dir`.
struct Inputs {
  explicit Inputs(const fs::path& dir) : dir(dir) {}
  fs::path dir;
  std::string P(const std::string& name) const { return (dir / name).string(); }
};

std::string Repeat(const std::string& s, int n, const std::string& sep = "") {
  std::string out;
  for (int i = 0; i < n; ++i) {
    if (i) out += sep;
    out += s;
  }
  return out;
}

// A small protocol that simulates in a moment, with `object` and `texture`.
std::string SmallProtocol(const std::string& object = "plane",
                          const std::string& texture = "builtin:plaster",
                          const std::string& extra = "") {
  return "schema = 1\n[experiment]\ntask = \"hostile\"\nseed = 3\n"
         "[design]\ntype = \"constant\"\nrepetitions = 2\n"
         "[factors]\ns = [0.0, 0.1]\ntheta_deg = [40]\nobject = \"" +
         object + "\"\ntexture = \"" + texture +
         "\"\n[stimulus]\nsize_px = 32\n" + extra;
}

const char kTriangle[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

// Long by design: a flat list of the hostile files and the cases that use
// them, one short entry each, read top to bottom.
std::vector<Case> MakeCases(const fs::path& dir,
                            std::vector<Case>* images_and_tables) {
  const Inputs in(dir);
  const std::string source = RELIEF_SOURCE_DIR;
  // Files that cannot be read as they claim to be.
  fs::create_directories(dir);
  EXPECT_EQ(mkfifo(in.P("fifo").c_str(), 0644), 0);
  EXPECT_EQ(mkfifo(in.P("fifo.mtl").c_str(), 0644), 0);
  {
    // Sparse: larger than every text limit, costs no disk.
    std::ofstream(in.P("huge.toml"));
    EXPECT_EQ(truncate(in.P("huge.toml").c_str(), int64_t{80} << 20), 0);
  }
  WriteText(in.P("deep-key.toml"), Repeat("a", 32000, ".") + " = 1\n");
  WriteText(in.P("deep-header.toml"), "[" + Repeat("a", 50000, ".") + "]\n");
  WriteText(in.P("deep-array.toml"),
            SmallProtocol() + "[x]\ny = " + std::string(100000, '[') + "\n");
  WriteText(in.P("long-number.toml"), SmallProtocol() +
                                          "[display]\nbackground = 1" +
                                          std::string(300, '0') + ".5\n");
  WriteText(in.P("binary.toml"), std::string("\x00\xff\xfe[[\x01=\"", 9));
  WriteText(in.P("empty.toml"), "");
  // Meshes.
  WriteText(in.P("nan.obj"), "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  WriteText(in.P("inf.obj"), "v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n");
  WriteText(in.P("index.obj"),
            std::string(kTriangle) + "f 1 2 100000000000000000000\n");
  WriteText(in.P("mtl-zero.obj"),
            "mtllib /dev/zero\n" + std::string(kTriangle) + "f 1 2 3\n");
  WriteText(in.P("mtl-fifo.obj"),
            "mtllib fifo.mtl\n" + std::string(kTriangle) + "f 1 2 3\n");
  {
    // 200,000 vertices on a circle, one face (minutes of ear clipping).
    std::string text;
    char line[96];
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
      std::snprintf(line, sizeof(line), "v %.9f %.9f 0\n",
                    std::cos(2 * M_PI * i / n), std::sin(2 * M_PI * i / n));
      text += line;
    }
    text += "f";
    for (int i = 1; i <= n; ++i) {
      text += ' ';
      text += std::to_string(i);
    }
    WriteText(in.P("polygon.obj"), text + "\n");
  }
  // A face of 4.5 million vertices: over the triangle limit.
  WriteText(in.P("face.obj"),
            std::string(kTriangle) + "f" + Repeat(" 1 2 3", 1500000) + "\n");
  // Textures that are not what they claim.
  WriteText(in.P("truncated.pgm"), "P5\n64 64\n255\n");
  WriteText(in.P("text.png"), "not an image\n");

  const std::vector<std::string> meshes = {
      "nan.obj",     "inf.obj",  "index.obj", "mtl-zero.obj", "mtl-fifo.obj",
      "polygon.obj", "face.obj", "fifo",      "/dev/zero"};
  // Protocols: as given, and the small protocol around each hostile asset.
  std::vector<std::pair<std::string, std::string>> protocols = {
      {"deep-key", in.P("deep-key.toml")},
      {"deep-header", in.P("deep-header.toml")},
      {"deep-array", in.P("deep-array.toml")},
      {"long-number", in.P("long-number.toml")},
      {"binary", in.P("binary.toml")},
      {"empty", in.P("empty.toml")},
      {"huge", in.P("huge.toml")},
      {"fifo", in.P("fifo")},
      {"dev-zero", "/dev/zero"},
      {"folder", dir.string()},
  };
  for (const std::string& m : meshes) {
    const std::string name = "mesh-" + fs::path(m).filename().string();
    const std::string mesh = m[0] == '/' ? m : in.P(m);
    WriteText(in.P(name + ".toml"), SmallProtocol(mesh));
    protocols.emplace_back(name, in.P(name + ".toml"));
  }
  for (const std::string& t : {in.P("truncated.pgm"), in.P("text.png"),
                               in.P("fifo"), std::string("/dev/zero")}) {
    const std::string name = "texture-" + fs::path(t).filename().string();
    WriteText(in.P(name + ".toml"), SmallProtocol("plane", t));
    protocols.emplace_back(name, in.P(name + ".toml"));
  }
  for (const auto& e :
       fs::directory_iterator(source + "/tests/fuzz/corpus/protocol_fuzzer")) {
    protocols.emplace_back("seed-" + e.path().filename().string(),
                           e.path().string());
  }
  WriteText(in.P("small.toml"), SmallProtocol());
  protocols.emplace_back("small", in.P("small.toml"));

  const std::string model =
      "psychometric:family=weibull,kappa=0.05,k=1,beta=3,lapse=0.02,seed=7,"
      "realtime=false";
  auto simulate = [&](const std::string& path) {
    return std::vector<std::string>{"simulate", path,         "--model", model,
                                    "--data",   "{dir}/data", "--quiet"};
  };
  // Every protocol is checked; every command that loads protocols shares
  // one loader, so the others run on the cases that were reported against
  // them and on valid protocols. (Each run costs the executable's start-up,
  // so the corpus stays near 80 runs.)
  std::vector<Case> cases;
  for (const auto& [name, path] : protocols) {
    cases.push_back({"check " + name, {"protocol", "check", path}});
  }
  for (const char* name :
       {"deep-key", "deep-header", "fifo", "dev-zero", "mesh-mtl-fifo.obj",
        "mesh-mtl-zero.obj", "texture-fifo", "seed-roughness-2afc.toml",
        "seed-staircase-theta.toml", "small"}) {
    for (const auto& [n, path] : protocols) {
      if (n == name) cases.push_back({"simulate " + n, simulate(path)});
    }
  }
  for (const char* name :
       {"deep-key", "fifo", "mesh-mtl-zero.obj", "mesh-polygon.obj", "small"}) {
    for (const auto& [n, path] : protocols) {
      if (n != name) continue;
      cases.push_back({"stimuli " + n, {"stimuli", path, "--out", "{dir}/s"}});
    }
  }
  for (const std::string& p :
       {in.P("deep-key.toml"), in.P("fifo"), in.P("mesh-mtl-fifo.obj.toml"),
        in.P("small.toml")}) {
    cases.push_back({"run " + fs::path(p).filename().string(),
                     {"run", p, "--observer", "x1", "--data", "{dir}/data"}});
  }
  for (const char* m :
       {"nan.obj", "index.obj", "mtl-zero.obj", "polygon.obj", "fifo"}) {
    cases.push_back({"render --object " + std::string(m),
                     {"render", "--object", in.P(m), "--size", "48x48", "--out",
                      "{dir}/o.png"}});
  }
  for (const std::string& t : {in.P("truncated.pgm"), in.P("text.png")}) {
    cases.push_back({"render --texture " + fs::path(t).filename().string(),
                     {"render", "--texture", t, "--out", "{dir}/o.png"}});
    cases.push_back({"stats " + fs::path(t).filename().string(), {"stats", t}});
  }
  {
    Case stats{"stats of every image seed", {"stats"}};
    for (const auto& e :
         fs::directory_iterator(source + "/tests/fuzz/corpus/image_fuzzer")) {
      stats.args.push_back(e.path().string());
    }
    cases.push_back(stats);
  }
  for (const char* seed :
       {"table_fuzzer/aggregated.tsv", "table_fuzzer/pairs.tsv",
        "table_fuzzer/staircase-log.tsv",
        "trial_log_fuzzer/roughness-log.tsv"}) {
    cases.push_back({"analyse seed " + std::string(seed),
                     {"analyse", source + "/tests/fuzz/corpus/" + seed, "--out",
                      "{dir}/a"}});
  }
  // Special files given as images and tables (their readers are being
  // bounded apart from this suite; see the disabled test below).
  for (const std::string& t : {in.P("fifo"), std::string("/dev/zero")}) {
    const std::string name = fs::path(t).filename().string();
    images_and_tables->push_back(
        {"render --texture " + name,
         {"render", "--texture", t, "--out", "{dir}/o.png"}});
    images_and_tables->push_back({"stats " + name, {"stats", t}});
    images_and_tables->push_back(
        {"analyse " + name, {"analyse", t, "--out", "{dir}/a"}});
  }
  images_and_tables->push_back(
      {"analyse huge", {"analyse", in.P("huge.toml"), "--out", "{dir}/a"}});
  // Flags.
  const std::vector<std::vector<std::string>> flags = {
      {},
      {"--nope"},
      {"protocol"},
      {"render", "--size", "99999999999999999999x1", "--out", "o.png"},
      {"render", "--theta", "nan", "--out", "o.png"},
      {"render", "--s", "1e300", "--out", "o.png"},
      {"render", "--stats", "{dir}/none/s.json", "--out", "o.png"},
      {"simulate", in.P("small.toml"), "--model", model, "--observers", "0"},
      {"simulate", in.P("small.toml"), "--model", "psychometric:alpha=1e999",
       "--data", "d"},
      {"analyse", "--out", "a"},
      {"reference", "--theta", "1e400", "--out", "r"},
      {"figures", "--out", "/dev/null/x"},
      {"stimuli", "--out", "s"},
      {"view", "--nope"},
      {"calibrate", "--nope"},
  };
  for (const std::vector<std::string>& f : flags) {
    std::string name = "flags";
    for (const std::string& a : f) name += " " + a.substr(0, 30);
    cases.push_back({name, f});
  }
  return cases;
}

// Whether `err` says what is wrong as the contract asks: at least one line,
// every line short and ending in a newline.
bool OneLinePerProblem(const std::string& err, std::string* why) {
  if (err.empty() || err.back() != '\n') {
    *why = "no message, or one without an end of line";
    return false;
  }
  size_t start = 0;
  while (start < err.size()) {
    const size_t end = err.find('\n', start);
    if (end - start > kMaxLineLength) {
      *why = "a line of " + std::to_string(end - start) + " characters";
      return false;
    }
    start = end + 1;
  }
  return true;
}

void RunAndCheck(const std::vector<Case>& cases, const fs::path& dir) {
  Runner runner(dir / "runs");
  const auto start = std::chrono::steady_clock::now();
  const int parallel =
      std::max(2, static_cast<int>(std::thread::hardware_concurrency()));
  const std::vector<Outcome> outcomes = runner.RunAll(cases, parallel);
  const double total =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  std::printf("%-58s %5s %9s %7s\n", "case", "exit", "peak MB", "s");
  for (size_t i = 0; i < cases.size(); ++i) {
    const Outcome& o = outcomes[i];
    const std::string exit = o.timed_out ? "hang"
                             : o.signal  ? "sig" + std::to_string(o.signal)
                                         : std::to_string(o.exit_status);
    std::printf("%-58s %5s %9.1f %7.2f\n", cases[i].name.substr(0, 58).c_str(),
                exit.c_str(), o.peak_rss_kb / 1024.0, o.seconds);
  }
  std::printf("%zu cases in %.1f s, %d at a time\n", cases.size(), total,
              parallel);
  for (size_t i = 0; i < cases.size(); ++i) {
    const Outcome& o = outcomes[i];
    const std::string err = o.err.substr(0, 2000);
    SCOPED_TRACE(cases[i].name);
    EXPECT_FALSE(o.timed_out) << "ran past " << kTimeBoundSeconds << " s";
    EXPECT_EQ(o.signal, 0) << "killed by signal " << o.signal << "\n" << err;
    EXPECT_TRUE(o.timed_out || o.signal != 0 || o.exit_status == 0 ||
                o.exit_status == 1 || o.exit_status == 2)
        << "exit status " << o.exit_status << "\n"
        << err;
    EXPECT_LE(o.peak_rss_kb, kMemoryCeilingKb);
    if (o.exit_status > 0) {
      std::string why;
      EXPECT_TRUE(OneLinePerProblem(o.err, &why)) << why << "\n" << err;
    }
    // Exit status 1 is for internal failures and write errors; none of
    // these inputs is either, except a run that finds no display and an
    // output under /dev/null.
    bool may_fail_to_write =
        cases[i].args.empty() ? false : cases[i].args[0] == "run";
    for (const std::string& a : cases[i].args) {
      if (a.find("/dev/null/") != std::string::npos) may_fail_to_write = true;
    }
    if (o.exit_status == 1 && !may_fail_to_write) {
      ADD_FAILURE() << "bad input reported as an internal failure: " << err;
    }
    // Refused input leaves no session behind (not even an empty one).
    const fs::path data = runner.Folder(i) / "data";
    if (o.exit_status != 0 && fs::exists(data)) {
      for (const auto& e : fs::recursive_directory_iterator(data)) {
        const std::string name = e.path().filename().string();
        EXPECT_FALSE(name.rfind("ses-", 0) == 0 ||
                     name.find(".partial") != std::string::npos)
            << e.path();
      }
    }
  }
}

class HostileInputsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char pattern[] = "/tmp/relief-hostile-XXXXXX";
    ASSERT_NE(mkdtemp(pattern), nullptr);
    dir_ = pattern;
    cases_ = MakeCases(dir_ / "inputs", &images_and_tables_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path dir_;
  std::vector<Case> cases_;
  std::vector<Case> images_and_tables_;
};

TEST_F(HostileInputsTest, EveryCommandExitsWithOneLineWithinItsBounds) {
  ASSERT_GT(cases_.size(), 60u);
  RunAndCheck(cases_, dir_);
}

// Textures, images and tables that are FIFOs, devices or oversized: each
// refused before its reader blocks or allocates.
TEST_F(HostileInputsTest, SpecialFilesAsImagesAndTables) {
  RunAndCheck(images_and_tables_, dir_);
}

}  // namespace
}  // namespace relief
