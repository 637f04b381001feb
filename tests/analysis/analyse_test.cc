// Inputs, outputs and the `relief analyse` command end to end.
#include "relief/analysis/analyse.h"

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

namespace relief::analysis {
namespace {

namespace fs = std::filesystem;

fs::path Scratch(const std::string& name) {
  const fs::path p =
      fs::path(RELIEF_BINARY_DIR) / "tests/analysis/scratch" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string Write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
  return p.string();
}

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string ReadError(const std::string& text,
                      InputKind kind = InputKind::kAuto) {
  const fs::path dir = Scratch("errors");
  const std::string path = Write(dir / "t.tsv", text);
  InputOptions o;
  o.kind = kind;
  InputData data;
  std::string error;
  EXPECT_FALSE(ReadInputs(o, {path}, &data, &error));
  return error;
}

TEST(DataInput, BadTablesNameFileLineAndColumn) {
  std::string e = ReadError("x\tn\tk\n0.1\t10\t3\n0.2\t10\t12\n");
  EXPECT_NE(e.find("t.tsv:3: column 'k'"), std::string::npos) << e;
  e = ReadError("x\tn\tk\n0.1\tten\t3\n");
  EXPECT_NE(e.find("t.tsv:2: column 'n'"), std::string::npos) << e;
  e = ReadError("x\tn\tk\n# comment\n\nnan\t10\t3\n");
  EXPECT_NE(e.find("t.tsv:4: column 'x'"), std::string::npos) << e;
  e = ReadError("x\tn\tk\n0.1\t10\n");
  EXPECT_NE(e.find("t.tsv:2: expected 3 columns, found 2"), std::string::npos)
      << e;
  e = ReadError("foo\tbar\n1\t2\n");
  EXPECT_NE(e.find("cannot tell the input kind"), std::string::npos) << e;
  e = ReadError("x\tn\n1\t2\n", InputKind::kAggregated);
  EXPECT_NE(e.find("column 'k' missing"), std::string::npos) << e;
  e = ReadError("a\tb\ta_wins\tb_wins\nu\tv\t3\t-1\n");
  EXPECT_NE(e.find("t.tsv:2: column 'b_wins'"), std::string::npos) << e;
  e = ReadError("trial\ts\tchose_test\n1\t0.1\tyes\n");
  EXPECT_NE(e.find("t.tsv:2: column 'chose_test'"), std::string::npos) << e;
  e = ReadError("");
  EXPECT_NE(e.find("no header"), std::string::npos) << e;
  e = ReadError("x,n,k,theta_deg\n0.1,10,3,abc\n");
  EXPECT_NE(e.find("t.tsv:2: column 'theta_deg'"), std::string::npos) << e;
}

TEST(DataInput, TrialLogsGroupByObserverAngleAndColumns) {
  const fs::path dir = Scratch("logs");
  const std::string head =
      "trial\tblock\ts\ttheta_deg\ttest_mode\treference_mode\ttest_side\t"
      "response\tchose_test\tobject\n";
  Write(dir / "sub-01/ses-1/beh/sub-01_ses-1_task-rough_beh.tsv",
        head +
            "1\t1\t0.05\t30\t2.5d\tdiffuse\tleft\tf\t1\tplane\n"
            "2\t1\t0.05\t30\t2.5d\tdiffuse\tright\tj\t0\tplane\n"
            "3\t1\t0.1\t60\t2.5d\tdiffuse\tleft\tn/a\tn/a\tplane\n"
            "4\t1\t0.1\t60\tblackshot\tdiffuse\tleft\tf\t1\tplane\n");
  Write(dir / "sub-02/ses-1/beh/sub-02_ses-1_task-rough_beh.tsv",
        head + "1\t1\t0.05\t30\t2.5d\tdiffuse\tleft\tf\t1\tplane\n");
  InputOptions o;
  o.by = {"test_mode"};
  InputData d;
  std::string error;
  ASSERT_TRUE(ReadInputs(o, {dir.string()}, &d, &error)) << error;
  EXPECT_EQ(d.kind, InputKind::kTrialLog);
  EXPECT_EQ(d.observers, (std::vector<std::string>{"01", "02"}));
  EXPECT_EQ(d.condition_columns, (std::vector<std::string>{"test_mode"}));
  ASSERT_EQ(d.groups.size(), 3u);            // 01/2.5d, 01/blackshot, 02/2.5d
  EXPECT_EQ(d.groups[0].curves.size(), 1u);  // the n/a trial is skipped
  EXPECT_EQ(d.groups[0].curves[0].points[0].n, 2);
  EXPECT_EQ(d.groups[0].curves[0].points[0].k, 1);
  EXPECT_EQ(*d.groups[0].curves[0].theta_deg, 30.0);
  EXPECT_FALSE(d.warnings.empty());
  o.by = {"nope"};
  EXPECT_FALSE(ReadInputs(o, {dir.string()}, &d, &error));
  EXPECT_NE(error.find("'nope' missing"), std::string::npos) << error;
}

TEST(DataInput, PracticeTrialsAreExcluded) {
  const fs::path dir = Scratch("practice");
  const std::string path = Write(dir / "sub-03_ses-1_task-rough_beh.tsv",
                                 "trial\tpractice\ts\ttheta_deg\tchose_test\n"
                                 "1\t1\t0.12\t40\t1\n2\t1\t0.0\t40\t0\n"
                                 "3\t0\t0.12\t40\t0\n4\t0\t0.12\t40\t1\n");
  InputData d;
  std::string error;
  ASSERT_TRUE(ReadInputs({}, {path}, &d, &error)) << error;
  ASSERT_EQ(d.groups.size(), 1u);
  ASSERT_EQ(d.groups[0].curves.size(), 1u);
  ASSERT_EQ(d.groups[0].curves[0].points.size(), 1u);  // s = 0 was practice
  EXPECT_EQ(d.groups[0].curves[0].points[0].n, 2);
  EXPECT_EQ(d.groups[0].curves[0].points[0].k, 1);
  bool noted = false;
  for (const std::string& w : d.warnings) {
    noted |= w.find("2 practice trials") != std::string::npos;
  }
  EXPECT_TRUE(noted);
}

TEST(DataInput, PairedTrialLog) {
  const fs::path dir = Scratch("paired");
  const std::string path =
      Write(dir / "sub-07_ses-1_task-modes_beh.tsv",
            "trial\tdesign\ttest_mode\treference_mode\tchose_test\n"
            "1\tpaired\t2.5d\tdiffuse\t1\n2\tpaired\t2.5d\tdiffuse\t0\n"
            "3\tpaired\twarp\t2.5d\t0\n");
  InputData d;
  std::string error;
  ASSERT_TRUE(ReadInputs({}, {path}, &d, &error)) << error;
  EXPECT_EQ(d.kind, InputKind::kPaired);
  ASSERT_EQ(d.pairs.size(), 2u);
  EXPECT_EQ(d.pairs[0].a_wins, 1);
  EXPECT_EQ(d.pairs[0].b_wins, 1);
  EXPECT_EQ(d.pairs[1].b_wins, 1);
}

int RunRelief(const std::string& args) {
  const std::string cmd = std::string(RELIEF_BINARY_DIR) + "/relief analyse " +
                          args + " > /dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WEXITSTATUS(status);
}

TEST(AnalyseCommand, WritesEveryOutputAndNoNan) {
  const fs::path dir = Scratch("cli");
  const std::string table =
      Write(dir / "agg.tsv",
            "x\tn\tk\ttheta_deg\n"
            "0.02\t40\t22\t30\n0.05\t40\t27\t30\n0.1\t40\t36\t30\n"
            "0.15\t40\t39\t30\n0.02\t40\t25\t60\n0.05\t40\t35\t60\n"
            "0.1\t40\t40\t60\n0.15\t40\t40\t60\n");
  const fs::path out = dir / "out";
  ASSERT_EQ(RunRelief(table + " --out " + out.string() +
                      " --family weibull --guess 0.5 --lapse free "
                      "--bootstrap 50 --criterion 0.75"),
            0);
  for (const char* f :
       {"fits.tsv", "fits.json", "models.tsv", "tests.tsv", "report.html",
        "curves_all.png", "curves_all.svg", "thresholds_all.png"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  for (const char* f : {"fits.tsv", "fits.json", "models.tsv", "report.html",
                        "intervals.tsv"}) {
    std::string text = Read(out / f);
    // Leave out the embedded images (base64 can spell anything).
    for (size_t at = text.find("base64,"); at != std::string::npos;
         at = text.find("base64,", at + 1)) {
      text.erase(at, text.find('"', at) - at);
    }
    EXPECT_FALSE(std::regex_search(text, std::regex("\\b(nan|inf)\\b"))) << f;
  }
  EXPECT_NE(Read(out / "fits.tsv").find("threshold_0.75_se"),
            std::string::npos);
  EXPECT_NE(Read(out / "report.html").find("aggregated"), std::string::npos);
}

TEST(AnalyseCommand, ExitStatusTwoForBadInput) {
  const fs::path dir = Scratch("cli_bad");
  const std::string bad = Write(dir / "bad.tsv", "x\tn\tk\n0.1\t5\t9\n");
  EXPECT_EQ(RunRelief(bad + " --out " + (dir / "o").string()), 2);
  EXPECT_EQ(RunRelief((dir / "missing.tsv").string() + " --out " +
                      (dir / "o").string()),
            2);
  const std::string good = Write(dir / "ok.tsv", "x\tn\tk\n0.1\t5\t3\n");
  EXPECT_EQ(RunRelief(good + " --out " + (dir / "o").string() + " --family no"),
            2);
  EXPECT_EQ(RunRelief(good + " --out " + (dir / "o").string() +
                      " --guess 0.3 --lapse 0.9"),
            2);
  // Degenerate (single level): warnings, exit 0.
  EXPECT_EQ(RunRelief(good + " --out " + (dir / "o").string()), 0);
  EXPECT_EQ(Read(dir / "o" / "fits.tsv").find("nan"), std::string::npos);
}

TEST(AnalyseCommand, PairedTableScales) {
  const fs::path dir = Scratch("cli_pairs");
  const std::string t = Write(dir / "p.tsv",
                              "a\tb\ta_wins\tb_wins\n2.5d\tdiffuse\t30\t10\n"
                              "2.5d\twarp\t35\t5\ndiffuse\twarp\t28\t12\n");
  ASSERT_EQ(RunRelief(t + " --out " + (dir / "o").string() + " --bootstrap 20"),
            0);
  EXPECT_TRUE(fs::exists(dir / "o" / "scaling.tsv"));
  EXPECT_TRUE(fs::exists(dir / "o" / "scale_bradley-terry.png"));
  EXPECT_TRUE(fs::exists(dir / "o" / "scale_thurstone.svg"));
}

// Flags that would do nothing are refused (exit 2, one line).
TEST(AnalyseCommand, FlagsThatDoNothingAreRefused) {
  const fs::path dir = Scratch("cli_flags");
  const std::string t =
      Write(dir / "t.tsv", "x\tn\tk\n0.1\t10\t2\n0.2\t10\t5\n0.3\t10\t9\n");
  const std::string out = " --out " + (dir / "o").string();
  EXPECT_EQ(RunRelief(t + out + " --lapse-bounds 0,0.1"), 2);
  EXPECT_EQ(RunRelief(t + out + " --lapse 0.02 --lapse-bounds 0,0.1"), 2);
  EXPECT_EQ(RunRelief(t + out + " --lapse free --lapse-bounds 0.1,0.05"), 2);
  EXPECT_EQ(RunRelief(t + out + " --guess-bounds 0,0.2"), 2);
  EXPECT_EQ(RunRelief(t + out + " --seed 3"), 2);
  EXPECT_EQ(RunRelief(t + out + " --bootstrap-kind nonparametric"), 2);
  EXPECT_EQ(RunRelief(t + out + " --threads 2"), 2);
  EXPECT_EQ(RunRelief(t + out + " --scaling thurstone"), 2);
  EXPECT_EQ(RunRelief(t + out + " --prior nowhere.toml"), 2);
  EXPECT_EQ(RunRelief(t + out + " --lapse free --lapse-bounds 0,0.1"), 0);
  EXPECT_EQ(RunRelief(t + out + " --bootstrap 10 --seed 3 --threads 1"), 0);
  const std::string p =
      Write(dir / "p.tsv", "a\tb\ta_wins\tb_wins\nu\tv\t3\t5\n");
  EXPECT_EQ(RunRelief(p + out + " --family weibull"), 2);
  EXPECT_EQ(RunRelief(p + out + " --prior default"), 2);
}

// Estimates at a bound stay out of the group mean, and are counted.
TEST(AnalyseCommand, GroupSummariesLeaveOutEstimatesAtBounds) {
  const fs::path dir = Scratch("cli_group");
  std::string table = "observer\tx\tn\tk\n";
  for (const char* obs : {"a", "b", "c"}) {
    const bool flat = std::string(obs) == "c";
    const int ks[] = {22, 26, 33, 38};
    const double xs[] = {0.02, 0.05, 0.1, 0.15};
    for (int i = 0; i < 4; ++i) {
      table += std::string(obs) + "\t" + std::to_string(xs[i]) + "\t40\t" +
               std::to_string(flat ? 20 : ks[i] + (obs[0] == 'b')) + "\n";
    }
  }
  const std::string t = Write(dir / "g.tsv", table);
  const fs::path out = dir / "o";
  ASSERT_EQ(
      RunRelief(t + " --out " + out.string() + " --family weibull --guess 0.5"),
      0);
  const std::string group = Read(out / "group.tsv");
  std::istringstream lines(group);
  std::string line;
  std::getline(lines, line);
  bool seen = false;
  while (std::getline(lines, line)) {
    if (line.find("\tthreshold\t") == std::string::npos) continue;
    // model, theta_deg, quantity, n_observers, n_excluded, n_outside, mean
    std::istringstream cells(line);
    std::string model, theta, quantity;
    int n = 0, excluded = 0, outside = 0;
    double mean = 0;
    cells >> model >> theta >> quantity >> n >> excluded >> outside >> mean;
    EXPECT_EQ(n, 2) << line;
    EXPECT_EQ(excluded, 1) << line;
    EXPECT_GT(mean, 0.0);
    EXPECT_LT(mean, 0.2) << line;
    seen = true;
  }
  EXPECT_TRUE(seen) << group;
}

// report.html stands alone: images embedded, links only to files that
// exist, provenance, and words that follow what was computed.
TEST(AnalyseCommand, ReportIsSelfContainedWithProvenance) {
  const fs::path dir = Scratch("cli_report");
  const std::string table =
      Write(dir / "agg.tsv",
            "x\tn\tk\ttheta_deg\n"
            "0.02\t40\t22\t30\n0.05\t40\t27\t30\n0.1\t40\t36\t30\n"
            "0.15\t40\t39\t30\n0.02\t40\t25\t60\n0.05\t40\t35\t60\n"
            "0.1\t40\t38\t60\n0.15\t40\t40\t60\n");
  const fs::path out = dir / "o";
  ASSERT_EQ(RunRelief(table + " --out " + out.string() +
                      " --family weibull --guess 0.5 --lapse free"),
            0);
  const std::string html = Read(out / "report.html");
  // (std::regex recurses per character: too deep for a base64 image.)
  auto attributes = [&](const std::string& name) {
    std::vector<std::string> out;
    const std::string key = name + "=\"";
    for (size_t at = html.find(key); at != std::string::npos;
         at = html.find(key, at + 1)) {
      const size_t start = at + key.size();
      out.push_back(html.substr(start, html.find('"', start) - start));
    }
    return out;
  };
  int images = 0;
  for (const std::string& v : attributes("src")) {
    EXPECT_EQ(v.rfind("data:image/png;base64,", 0), 0u);
    ++images;
  }
  EXPECT_GE(images, 2);
  int links = 0;
  for (const std::string& v : attributes("href")) {
    EXPECT_TRUE(fs::exists(out / v)) << v;
    ++links;
  }
  EXPECT_GE(links, 5);
  EXPECT_EQ(html.find("group.tsv"), std::string::npos);  // one observer
  EXPECT_EQ(html.find("scaling.tsv"), std::string::npos);
  EXPECT_NE(html.find("relief "), std::string::npos);
  EXPECT_NE(html.find("relief analyse"), std::string::npos);
  EXPECT_NE(html.find("no bootstrap was run"), std::string::npos);
  EXPECT_EQ(html.find("bootstrap percentile"), std::string::npos);
  EXPECT_NE(html.find("profile-likelihood"), std::string::npos);
  // The input's SHA-256, as sha256sum would print it.
  const std::string cmd =
      "sha256sum " + table + " > " + (dir / "sum.txt").string();
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string sum = Read(dir / "sum.txt").substr(0, 64);
  EXPECT_NE(html.find(sum), std::string::npos);
  EXPECT_NE(Read(out / "fits.json").find(sum), std::string::npos);
  // SVG with text, not glyph outlines.
  EXPECT_NE(Read(out / "curves_all.svg").find("<text"), std::string::npos);
  // Copied alone it still shows its plots: nothing refers outside it but
  // the links to its sibling tables.
  fs::copy_file(out / "report.html", dir / "alone.html",
                fs::copy_options::overwrite_existing);
  EXPECT_EQ(Read(dir / "alone.html").find("src=\"curves_"), std::string::npos);
  // With a bootstrap, the words change.
  ASSERT_EQ(RunRelief(table + " --out " + out.string() +
                      " --family weibull --guess 0.5 --bootstrap 30"),
            0);
  const std::string boot = Read(out / "report.html");
  EXPECT_EQ(boot.find("no bootstrap was run"), std::string::npos);
  EXPECT_NE(boot.find("30 parametric bootstrap replicates"), std::string::npos);
  EXPECT_NE(Read(out / "intervals.tsv").find("\tbca\t"), std::string::npos);
}

// Ctrl-C during a long bootstrap: exit 130 soon after, one line on
// stderr, the point estimates written.
TEST(AnalyseCommand, InterruptStopsAndWritesTheEstimates) {
  const fs::path dir = Scratch("cli_sigint");
  std::string table = "x\tn\tk\ttheta_deg\n";
  for (int th : {20, 40, 60, 75}) {
    for (int i = 1; i <= 6; ++i) {
      table += std::to_string(0.02 * i) + "\t20\t" +
               std::to_string(std::min(20, 8 + 2 * i + th / 20)) + "\t" +
               std::to_string(th) + "\n";
    }
  }
  const std::string t = Write(dir / "t.tsv", table);
  const fs::path out = dir / "o";
  const fs::path err = dir / "stderr.txt";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string relief = std::string(RELIEF_BINARY_DIR) + "/relief";
    std::freopen(err.c_str(), "w", stderr);
    std::freopen("/dev/null", "w", stdout);
    execl(relief.c_str(), relief.c_str(), "analyse", t.c_str(), "--out",
          out.c_str(), "--family", "weibull", "--guess", "0.5", "--bootstrap",
          "1000000", "--threads", "1", "--no-plots",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait until the bootstrap is under way (the first data set's fits take
  // well under this), then interrupt.
  std::this_thread::sleep_for(std::chrono::seconds(2));
  ASSERT_EQ(kill(pid, SIGINT), 0);
  const auto sent = std::chrono::steady_clock::now();
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - sent)
          .count();
  std::printf("relief analyse stopped %.2f s after SIGINT\n", secs);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  const std::string message = Read(err);
  EXPECT_EQ(std::count(message.begin(), message.end(), '\n'), 1) << message;
  EXPECT_NE(message.find("interrupted"), std::string::npos) << message;
  const std::string fits = Read(out / "fits.tsv");
  EXPECT_NE(fits.find("tanpower"), std::string::npos);
  EXPECT_NE(Read(out / "report.html").find("interrupted"), std::string::npos);
  EXPECT_NE(Read(out / "fits.json").find("bootstrap_cancelled"),
            std::string::npos);
}

// Cost linear in the number of conditions: many one-row angles are fitted
// independently; the models across angle refuse above their limit.
TEST(AnalyseCommand, ManyAnglesStayLinear) {
  const fs::path dir = Scratch("cli_many");
  std::string table = "x\tn\tk\ttheta_deg\n";
  for (int i = 0; i < 300; ++i) {
    table += "0.05\t10\t" + std::to_string(i % 11) + "\t" +
             std::to_string(0.1 + 0.29 * i) + "\n";
  }
  const std::string t = Write(dir / "t.tsv", table);
  const fs::path out = dir / "o";
  ASSERT_EQ(RunRelief(t + " --out " + out.string() + " --no-plots"), 0);
  const std::string models = Read(out / "models.tsv");
  EXPECT_NE(models.find("more than the 100"), std::string::npos);
  std::istringstream fits(Read(out / "fits.tsv"));
  std::string line;
  int rows = 0;
  while (std::getline(fits, line)) ++rows;
  EXPECT_EQ(rows, 301);
}

}  // namespace
}  // namespace relief::analysis
