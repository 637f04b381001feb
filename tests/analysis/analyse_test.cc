// Inputs, outputs and the `relief analyse` command end to end.
#include "relief/analysis/analyse.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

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
  for (const char* f : {"fits.tsv", "fits.json", "models.tsv", "report.html"}) {
    const std::string text = Read(out / f);
    EXPECT_EQ(text.find("nan"), std::string::npos) << f;
    EXPECT_EQ(text.find("inf\t"), std::string::npos) << f;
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

}  // namespace
}  // namespace relief::analysis
