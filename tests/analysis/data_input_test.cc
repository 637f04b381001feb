// The input reader of `relief analyse` (analysis/data_input.cc): files of
// other tools (PsychoPy, jsPsych) against the equivalent table of counts,
// the formats' details, the column mapping, and every refusal's file, line
// and column.
#include "relief/analysis/data_input.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "relief/base/text.h"

namespace relief::analysis {
namespace {

namespace fs = std::filesystem;

const fs::path kExamples =
    fs::path(RELIEF_SOURCE_DIR) / "tests/analysis/data/tools";
const char kPsychoPy[] = "P01_roughness2afc_2024-03-14_10h22.31.456.csv";
const char kPsychoPyYesNo[] = "P02_roughness_yesno_2024-03-15_09h02.11.020.csv";
const char kJsPsychJson[] = "jspsych_roughness2afc_P01.json";
const char kJsPsychCsv[] = "jspsych_roughness2afc_P01.csv";
const char kCounts[] = "roughness2afc_P01_counts.tsv";

fs::path Scratch(const std::string& name) {
  const fs::path p =
      fs::path(RELIEF_BINARY_DIR) / "tests/analysis/scratch/input" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string Write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
  return p.string();
}

InputData Read(const InputOptions& o, const std::vector<std::string>& paths) {
  Result<InputData> r = ReadInputs(o, paths);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? std::move(r).value() : InputData();
}

InputData ReadText(const std::string& text, const InputOptions& o = {},
                   const std::string& name = "t.csv") {
  return Read(o, {Write(Scratch("ok") / name, text)});
}

// The one-line error of reading `text` as file `name`.
std::string Error(const std::string& text, const InputOptions& o = {},
                  const std::string& name = "t.csv") {
  const std::string path = Write(Scratch("errors") / name, text);
  Result<InputData> r = ReadInputs(o, {path});
  EXPECT_FALSE(r.ok()) << "accepted: " << text.substr(0, 80);
  if (r.ok()) return "";
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidInput);
  const std::string& m = r.status().message();
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  EXPECT_EQ(m.rfind(path, 0), 0u) << "does not start with the file: " << m;
  return m.substr(path.size());  // ":LINE: column ..."
}

#define EXPECT_HAS(text, part) \
  EXPECT_NE((text).find(part), std::string::npos) << (text)

// Every curve of every group as "observer|condition|theta|x:n/k ..." so
// that two inputs can be compared whatever the observer is called.
std::string Counts(const InputData& d, bool with_observer = false) {
  std::ostringstream s;
  for (const CurveGroup& g : d.groups) {
    if (with_observer) s << g.observer << "|";
    for (const std::string& c : g.condition) s << c << "|";
    for (const CurveData& c : g.curves) {
      s << "theta " << (c.theta_deg ? std::to_string(*c.theta_deg) : "none")
        << ":";
      for (const BinomialPoint& p : c.points) {
        s << " " << p.x << ":" << p.n << "/" << p.k;
      }
      s << "\n";
    }
  }
  return s.str();
}

// ------------------------------------------------ other tools' files

TEST(DataInputTools, PsychoPyAndJsPsychGiveTheEstimatesOfTheCountsTable) {
  InputOptions psychopy;
  psychopy.correct_column = "key_resp.corr";
  InputOptions jspsych;
  jspsych.correct_column = "correct";
  const InputData p = Read(psychopy, {(kExamples / kPsychoPy).string()});
  const InputData j = Read(jspsych, {(kExamples / kJsPsychJson).string()});
  const InputData jc = Read(jspsych, {(kExamples / kJsPsychCsv).string()});
  const InputData counts = Read({}, {(kExamples / kCounts).string()});

  EXPECT_EQ(p.kind, InputKind::kTrialLog);
  EXPECT_EQ(j.kind, InputKind::kTrialLog);
  EXPECT_EQ(counts.kind, InputKind::kAggregated);
  EXPECT_EQ(p.observers, std::vector<std::string>{"P01"});  // participant
  EXPECT_EQ(j.observers, std::vector<std::string>{"P01"});  // subject
  EXPECT_EQ(p.trials, 100);
  EXPECT_EQ(j.trials, 100);
  EXPECT_EQ(jc.trials, 100);
  EXPECT_EQ(counts.trials, 100);
  ASSERT_EQ(counts.groups.size(), 1u);
  ASSERT_EQ(counts.groups[0].curves.size(), 2u);
  EXPECT_EQ(Counts(p, true), Counts(counts, true));
  EXPECT_EQ(Counts(j, true), Counts(counts, true));
  EXPECT_EQ(Counts(jc, true), Counts(counts, true));
  EXPECT_HAS(p.files[0].second, "CSV from PsychoPy");
  EXPECT_HAS(p.files[0].second, "key_resp.corr");
  EXPECT_HAS(j.files[0].second, "JSON from jsPsych");
  EXPECT_HAS(jc.files[0].second, "CSV from jsPsych");
  EXPECT_HAS(p.yes_rule, "accuracy-coded");
  EXPECT_EQ(p.x_column, "s");

  // The same fits: two-alternative (guess 0.5), lapse fixed.
  PsychometricFitOptions fo;
  fo.family = Family::kWeibull;
  fo.guess = RateOption{false, 0.5, 0.0, 0.5};
  fo.lapse = RateOption{false, 0.0, 0.0, 0.06};
  fo.models = {ThetaModel::kIndependent, ThetaModel::kTanPower};
  fo.threads = 1;
  const PsychometricSummary ref = FitPsychometric(fo, counts.groups[0].curves);
  const ModelFit* ref_tp = ref.Find(ThetaModel::kTanPower);
  ASSERT_NE(ref_tp, nullptr);
  ASSERT_TRUE(ref_tp->k.value.has_value());
  for (const InputData* d : {&p, &j, &jc}) {
    ASSERT_EQ(d->groups.size(), 1u);
    const PsychometricSummary s = FitPsychometric(fo, d->groups[0].curves);
    for (ThetaModel m : fo.models) {
      const ModelFit* a = s.Find(m);
      const ModelFit* b = ref.Find(m);
      ASSERT_TRUE(a && b);
      EXPECT_DOUBLE_EQ(a->loglik, b->loglik);
      ASSERT_EQ(a->curves.size(), b->curves.size());
      for (size_t c = 0; c < a->curves.size(); ++c) {
        ASSERT_TRUE(a->curves[c].threshold.value &&
                    b->curves[c].threshold.value);
        EXPECT_DOUBLE_EQ(*a->curves[c].threshold.value,
                         *b->curves[c].threshold.value);
      }
    }
    EXPECT_DOUBLE_EQ(*s.Find(ThetaModel::kTanPower)->k.value, *ref_tp->k.value);
  }
}

TEST(DataInputTools, PsychoPyYesNoWithAResponseValue) {
  InputOptions o;
  ASSERT_TRUE(ParseResponseMapping("key_resp.keys=y", &o).ok());
  EXPECT_EQ(o.response_column, "key_resp.keys");
  EXPECT_EQ(*o.response_value, "y");
  const InputData d = Read(o, {(kExamples / kPsychoPyYesNo).string()});
  ASSERT_EQ(d.groups.size(), 1u);
  EXPECT_FALSE(d.has_theta);
  EXPECT_EQ(d.trials, 29);  // 30 trials, one without a key (None)
  int64_t n = 0, k = 0;
  for (const BinomialPoint& p : d.groups[0].curves[0].points) {
    n += p.n;
    k += p.k;
  }
  EXPECT_EQ(n, 29);
  EXPECT_EQ(k, 18);  // 'y' answers, counted by the generator's output
  bool skipped = false;
  for (const std::string& w : d.warnings) {
    skipped |=
        w.find("1 row without a key_resp.keys value") != std::string::npos;
  }
  EXPECT_TRUE(skipped);

  // A value that never occurs (a typo, or the wrong case) is refused.
  ASSERT_TRUE(ParseResponseMapping("key_resp.keys=Y", &o).ok());
  const Result<InputData> r =
      ReadInputs(o, {(kExamples / kPsychoPyYesNo).string()});
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.status().message(), "no row has the value 'Y'");
  EXPECT_HAS(r.status().message(), "'n', 'y'");
  EXPECT_FALSE(ParseResponseMapping("=y", &o).ok());
}

TEST(DataInputTools, ToolFilesWithoutAMappingSayWhatToDo) {
  const std::string path = (kExamples / kPsychoPy).string();
  const Result<InputData> r = ReadInputs({}, {path});
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.status().message(), path + ":1: cannot tell the input kind");
  EXPECT_HAS(r.status().message(), "PsychoPy");
  EXPECT_HAS(r.status().message(), "--correct");
}

// --------------------------------------------------------------- formats

TEST(DataInputFormats, ByteOrderMarkCrlfTrailingCommasAndQuotedFields) {
  // As PsychoPy writes on Windows: BOM, CRLF, a comma after every field,
  // quotes only around fields with a comma or a line break.
  const std::string csv =
      "\xEF\xBB\xBFs,theta_deg,notes,chose_test,participant,\r\n"
      "0.1,30,\"dim, then\r\nbright\",1,p1,\r\n"
      "0.1,30,plain,True,p1,\r\n"
      ",,,,,\r\n"
      "0.2,30,\"say \"\"hi\"\"\",false,p1,\r\n"
      "0.2,30,\"a \"stray\" quote\",0,p1,\r\n";
  const InputData d = ReadText(csv);
  ASSERT_EQ(d.groups.size(), 1u);
  EXPECT_EQ(Counts(d), "theta 30.000000: 0.1:2/2 0.2:2/0\n");
  EXPECT_EQ(d.rows, 4);

  // PsychoPy scores a trial without a key press as incorrect; it is a
  // missing response.
  InputOptions o;
  o.correct_column = "key_resp.corr";
  const InputData nokey = ReadText(
      "\xEF\xBB\xBFs,key_resp.keys,key_resp.corr,participant,expName,\n"
      "0.1,left,1,p1,rough,\n0.1,None,0,p1,rough,\n0.1,right,0,p1,rough,\n"
      ",,,p1,rough,\n",
      o);
  EXPECT_EQ(Counts(nokey), "theta none: 0.1:2/1\n");
  bool skipped = false;
  for (const std::string& w : nokey.warnings) {
    skipped |=
        w.find("2 rows without a key_resp.keys value") != std::string::npos;
  }
  EXPECT_TRUE(skipped);

  // A bad cell after a field with a line break: the line is the record's
  // first line, counted over the break.
  EXPECT_EQ(Error("s,theta_deg,notes,chose_test,\r\n"
                  "0.1,30,\"two\nlines\",1,\r\n"
                  "0.1,30,x,maybe,\r\n"),
            ":4: column 'chose_test': 'maybe' is not 1, 0, true, false or "
            "missing");
}

TEST(DataInputFormats, DelimitersAndLineEnds) {
  const std::string expected = "theta none: 0.1:10/3 0.2:10/7\n";
  EXPECT_EQ(Counts(ReadText("x\tn\tk\n0.1\t10\t3\n0.2\t10\t7\n")), expected);
  EXPECT_EQ(Counts(ReadText("x,n,k\r\n0.1,10,3\r\n0.2,10,7\r\n")), expected);
  EXPECT_EQ(Counts(ReadText("x;n;k\r0.1;10;3\r0.2;10;7")), expected);
  EXPECT_EQ(Counts(ReadText("x  n  k\n 0.1 10 3\n0.2   10\t7\n")), expected);
  EXPECT_EQ(Counts(ReadText("# made by hand\n\nx,n,k\n0.1, 10, 3\n"
                            "# a comment\n0.2,10,7.0\n")),
            expected);
  EXPECT_EQ(Counts(ReadText("\"x\",\"n\",\"k\"\n\"0.1\",\"10\",\"3\"\n"
                            "\"0.2\",\"10\",\"7\"\n")),
            expected);
}

TEST(DataInputFormats, CommentLinesAfterTheHeaderAreReported) {
  const InputData d =
      ReadText("color,s,chose_test\nred,0.1,1\n#ff0000,0.1,1\n#00ff00,0.1,0\n");
  EXPECT_EQ(Counts(d), "theta none: 0.1:1/1\n");
  bool warned = false;
  for (const std::string& w : d.warnings) {
    warned |= w.find(
                  "2 lines starting with '#' after the header skipped as "
                  "comments (the first is line 3)") != std::string::npos;
  }
  EXPECT_TRUE(warned);
}

TEST(DataInputFormats, LevelColumnOfTablesOfCounts) {
  EXPECT_EQ(Counts(ReadText("s,n,k\n0.1,10,3\n")), "theta none: 0.1:10/3\n");
  InputOptions o;
  o.x_column = "contrast";
  EXPECT_EQ(Counts(ReadText("contrast,n,k\n0.1,10,3\n", o)),
            "theta none: 0.1:10/3\n");
  EXPECT_EQ(ReadText("contrast,n,k\n0.1,10,3\n", o).x_column, "contrast");
}

TEST(DataInputFormats, BooleansAndMissingResponses) {
  const InputData d = ReadText(
      "s,chose_test\n0.1,1\n0.1,true\n0.1,TRUE\n0.1,1.0\n0.1,0\n0.1,false\n"
      "0.1,False\n0.1,0.0\n0.1,n/a\n0.1,\n0.1,NA\n0.1,None\n0.1,null\n");
  EXPECT_EQ(Counts(d), "theta none: 0.1:8/4\n");
  bool noted = false;
  for (const std::string& w : d.warnings) {
    noted |= w.find("5 rows without a chose_test value") != std::string::npos;
  }
  EXPECT_TRUE(noted);
  EXPECT_EQ(Error("s,chose_test\n0.1,yes\n"),
            ":2: column 'chose_test': 'yes' is not 1, 0, true, false or "
            "missing");
  EXPECT_EQ(Error("s,chose_test\n0.1,2\n"),
            ":2: column 'chose_test': '2' is not 1, 0, true, false or "
            "missing");
}

TEST(DataInputFormats, JsonTrials) {
  InputOptions o;
  o.correct_column = "correct";
  const std::string json =
      "[\n"
      "  {\"trial_type\": \"instructions\", \"rt\": 5000},\n"
      "  {\"s\": 0.1, \"correct\": true, \"subject\": \"a\",\n"
      "   \"extra\": {\"nested\": [1, 2, {\"deep\": null}]}},\n"
      "  {\"s\": 0.1, \"correct\": false, \"subject\": \"a\"},\n"
      "  {\"s\": 0.2, \"correct\": 1, \"subject\": \"a\"}\n"
      "]\n";
  const InputData d = ReadText(json, o, "t.json");
  EXPECT_EQ(Counts(d, true), "a|theta none: 0.1:2/1 0.2:1/1\n");
  EXPECT_EQ(d.rows, 4);

  // The line of a bad record is the line of its '{'.
  EXPECT_EQ(Error("[\n{\"s\": 0.1, \"correct\": true},\n\n{\"s\": 0.1,\n"
                  " \"correct\": \"perhaps\"}]",
                  o, "t.json"),
            ":4: column 'correct': 'perhaps' is not 1, 0, true, false or "
            "missing");
  EXPECT_EQ(Error("[{\"s\": {\"a\": 1}, \"correct\": true}]", o, "t.json"),
            ":1: column 's': a JSON object where a single value was expected");
  EXPECT_HAS(Error("[\n{\"s\": 0.1,, \"correct\": true}]", o, "t.json"),
             ":2:11: not valid JSON");
  EXPECT_HAS(Error("{\"trials\": []}", o, "t.json"),
             ":1: a JSON object where an array of trials was expected");
  EXPECT_HAS(Error("[1, 2]", o, "t.json"), ":1: a value inside the array");
  EXPECT_HAS(Error("[[{}]]", o, "t.json"), ":1: an array inside the array");
  EXPECT_EQ(Error("[{\"correct\": true}]", o, "t.json"),
            ": no record has the key 's' (the x column; see --x)");
}

// --------------------------------------------------------------- mapping

TEST(DataInputMapping, ObserverXThetaAndByColumns) {
  InputOptions o;
  o.response_column = "resp";
  o.x_column = "contrast";
  o.theta_column = "light";
  o.observer_column = "who";
  o.by = {"object"};
  const InputData d = ReadText(
      "who,contrast,light,object,resp\n"
      "a,0.1,30,plane,1\nb,0.1,30,plane,0\na,0.1,30,sphere,1\n"
      "a,0.2,60,plane,0\n",
      o);
  EXPECT_EQ(Counts(d, true),
            "a|plane|theta 30.000000: 0.1:1/1\ntheta 60.000000: 0.2:1/0\n"
            "b|plane|theta 30.000000: 0.1:1/0\n"
            "a|sphere|theta 30.000000: 0.1:1/1\n");
  EXPECT_EQ(d.condition_columns, std::vector<std::string>{"object"});
  EXPECT_EQ(Error("who,contrast,resp\na,0.1,1\n", o),
            ":1: column 'light' missing (named by --theta)");
  o.theta_column = "theta_deg";
  EXPECT_EQ(Error("contrast,resp,object\n0.1,1,plane\n", o),
            ":1: column 'who' missing (named by --observer)");
  EXPECT_EQ(Error("who,contrast,resp,object\n,0.1,1,plane\n", o),
            ":2: column 'who': no observer");

  InputOptions both;
  both.response_column = "a";
  both.correct_column = "b";
  std::string why;
  EXPECT_FALSE(both.IsValid(&why));
  EXPECT_HAS(why, "exclude each other");
}

TEST(DataInputMapping, ResponseValueNeedsTwoValues) {
  InputOptions o;
  ASSERT_TRUE(ParseResponseMapping("key=f", &o).ok());
  EXPECT_EQ(Counts(ReadText("s,key\n0.1,f\n0.1,j\n0.1,None\n", o)),
            "theta none: 0.1:2/1\n");
  EXPECT_EQ(Error("s,key\n0.1,f\n0.1,j\n0.1,space\n", o),
            ":4: column 'key': a third value 'space' after 'f' and 'j': "
            "--response COL=VALUE needs a column of two values");
  // An observer who never answered f: a warning for that file only.
  const fs::path dir = Scratch("two_files");
  const InputData d = Read(o, {Write(dir / "a.csv", "s,key\n0.1,f\n0.1,j\n"),
                               Write(dir / "b.csv", "s,key\n0.1,j\n0.2,j\n")});
  EXPECT_EQ(d.trials, 4);
  bool warned = false;
  for (const std::string& w : d.warnings) {
    warned |= w.find("b.csv: column 'key': no row has the value 'f'") !=
              std::string::npos;
  }
  EXPECT_TRUE(warned);
}

TEST(DataInputMapping, PooledFactorColumnsAreNamed) {
  const InputData d = ReadText(
      "s,theta_deg,object,chose_test\n0.1,30,plane,1\n0.1,30,sphere,0\n");
  bool warned = false;
  for (const std::string& w : d.warnings) {
    warned |= w.find("column 'object' takes 2 values (plane, sphere)") !=
                  std::string::npos &&
              w.find("--by object") != std::string::npos;
  }
  EXPECT_TRUE(warned);
}

// ----------------------------------------- silent errors, now refused

TEST(DataInputRefusals, UnnamedColumnsOfTablesOfCounts) {
  // An extra column used to become a condition of its own.
  EXPECT_EQ(Error("x,n,k,theta_deg,p\n0.1,10,3,30,0.3\n"),
            ":1: column 'p' is not x, n, k, theta_deg or an observer "
            "column; name it with --by to fit its values apart, or remove "
            "it");
  EXPECT_EQ(Error(",x,n,k\n0,0.1,10,3\n"),
            ":1: column 1 has no name (a pandas index? write the table with "
            "index=False)");
  EXPECT_HAS(Error("a,b,a_wins,b_wins,session\nu,v,3,1,1\n"),
             ":1: column 'session' is not a, b, a_wins, b_wins");
  InputOptions o;
  o.by = {"object"};
  const InputData d = ReadText(
      "x,n,k,theta_deg,object,observer\n0.1,10,3,30,plane,a\n"
      "0.1,10,4,30,sphere,a\n",
      o);
  EXPECT_EQ(Counts(d, true),
            "a|plane|theta 30.000000: 0.1:10/3\n"
            "a|sphere|theta 30.000000: 0.1:10/4\n");
  EXPECT_HAS(Error("a,b,a_wins,b_wins\nu,v,3,1\n", o),
             ":1: --by does not apply to paired comparisons");
  EXPECT_EQ(Error("x,n,k,x\n1,2,1,3\n"),
            ":1: column 'x' appears twice (columns 1 and 4)");
}

TEST(DataInputRefusals, MixedDesignsInOneLog) {
  // One paired row used to switch the whole log to paired analysis.
  const std::string head =
      "trial\tdesign\ts\ttheta_deg\ttest_mode\treference_mode\tchose_test\n";
  EXPECT_EQ(Error(head + "1\tconstant\t0.1\t30\t2.5d\tdiffuse\t1\n"
                         "2\tconstant\t0.1\t30\t2.5d\tdiffuse\t0\n"
                         "3\tpaired\t0.1\t30\t2.5d\twarp\t1\n",
                  {}, "t.tsv"),
            ":4: column 'design': design 'paired' here but 'constant' on "
            "line 2: one log holds one design (split the file)");
  EXPECT_HAS(Error(head + "1\tpaired\t0.1\t30\t2.5d\twarp\t1\n"
                          "2\tconstant\t0.1\t30\t2.5d\tdiffuse\t0\n",
                   {}, "t.tsv"),
             ":3: column 'design': design 'constant' here but 'paired'");
  const InputData d =
      ReadText(head + "1\tstaircase\t0.1\t30\t2.5d\tdiffuse\t1\n", {}, "t.tsv");
  EXPECT_EQ(d.kind, InputKind::kTrialLog);
}

TEST(DataInputRefusals, CountsAreSixtyFourBit) {
  // Totals above 2^31 used to overflow to "no trials".
  const InputData ok = ReadText(
      "x,n,k,theta_deg\n0.1,2000000000,1000000000,30\n"
      "0.2,2000000000,3,60\n");
  EXPECT_EQ(ok.trials, 4000000000);
  EXPECT_EQ(Error("x,n,k\n0.1,2000000000,1\n0.1,2000000000,1\n"),
            ":3: column 'n': the trials of this curve add up to more than "
            "2147483647 (the fits' limit)");
  EXPECT_EQ(Error("x,n,k\n0.1,3000000000,1\n"),
            ":2: column 'n': 3000000000 is more than the 2147483647 trials "
            "a curve may hold");
  EXPECT_EQ(Error("x,n,k\n0.1,99999999999999999999,1\n"),
            ":2: column 'n': 1e+20 is not a non-negative integer");
  EXPECT_EQ(Error("a,b,a_wins,b_wins\nu,v,2000000000,0\nu,v,2000000000,0\n"),
            ":3: the comparisons of this pair add up to more than 2147483647 "
            "(the fits' limit)");
}

TEST(DataInputRefusals, RangeErrorsAreShort) {
  const std::string big = "1" + std::string(300, '0');
  const std::string e = Error("x,n,k\n" + big + ",10,3\n");
  EXPECT_EQ(e, ":2: column 'x': 1e+300 is outside [-1e12, 1e12]");
  EXPECT_EQ(Error("x,n,k\n0.1,1" + std::string(300, '0') + ",3\n"),
            ":2: column 'n': 1e+300 is not a non-negative integer");
  EXPECT_EQ(Error("x,n,k\n1e999,10,3\n"),
            ":2: column 'x': '1e999' is not a finite number");
  const std::string junk(500, 'z');
  EXPECT_EQ(Error("x,n,k\n" + junk + ",10,3\n"),
            ":2: column 'x': '" + std::string(40, 'z') +
                "...' is not a finite number");
}

TEST(DataInputRefusals, ThetaOutOfRange) {
  EXPECT_EQ(Error("x,n,k,theta_deg\n0.1,10,3,30\n0.1,10,3,4999\n"),
            ":3: column 'theta_deg': 4999 degrees is outside [0, 180]");
  EXPECT_EQ(Error("s,theta_deg,chose_test\n0.1,-1,1\n"),
            ":2: column 'theta_deg': -1 degrees is outside [0, 180]");
  EXPECT_EQ(Error("x,n,k,theta_deg\n0.1,10,3,n/a\n"),
            ":2: column 'theta_deg': missing value");
}

TEST(DataInputRefusals, ByteOrderMarkIsRead) {
  // Used to be "cannot tell the input kind".
  const InputData d = ReadText("\xEF\xBB\xBFx\tn\tk\n0.1\t10\t3\n");
  EXPECT_EQ(d.kind, InputKind::kAggregated);
  EXPECT_HAS(Error("\xFF\xFEx\0n"), ": UTF-16 text; save it as UTF-8");
  EXPECT_HAS(Error(std::string("x,n,k\n0.1,10,3\n\0\0", 17)),
             ":3: a NUL byte: not a text table");
}

// ------------------------------------------------ special files, limits

TEST(DataInputLimits, OnlyRegularFilesAreRead) {
  const fs::path dir = Scratch("special");
  const std::string fifo = (dir / "table.tsv").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  Result<InputData> r = ReadInputs({}, {fifo});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(),
            fifo + ": not a regular file (a FIFO, device or socket)");
  r = ReadInputs({}, {"/dev/zero"});
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.status().message(), "/dev/zero: not a regular file");
  r = ReadInputs({}, {(dir / "missing.tsv").string()});
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.status().message(), "missing.tsv: no such file");
}

TEST(DataInputLimits, DocumentedLimitsAreCheckedUpFront) {
  InputOptions o;
  o.limits.max_file_bytes = 64;
  EXPECT_EQ(Error("x,n,k\n" + std::string(100, '#') + "\n", o),
            ": 107 bytes, more than the limit of 64 for one input file "
            "(--max-input-mib raises it)");
  o = InputOptions();
  o.limits.max_angles = 2;
  EXPECT_EQ(Error("x,n,k,theta_deg\n0.1,1,1,10\n0.1,1,1,20\n0.1,1,1,30\n", o),
            ":4: column 'theta_deg': more than 2 angles for observer 'all' "
            "(the limit of one observer and condition)");
  o = InputOptions();
  o.limits.max_groups = 2;
  o.by = {"c"};
  EXPECT_EQ(Error("x,n,k,c\n0.1,1,1,a\n0.1,1,1,b\n0.1,1,1,c\n", o),
            ":4: more than 2 observer and condition groups (the limit of one "
            "analysis)");
  o = InputOptions();
  o.limits.max_rows = 2;
  EXPECT_EQ(Error("x,n,k\n0.1,1,1\n0.2,1,1\n0.3,1,1\n", o),
            ":4: more than 2 data rows (the limit of one file)");
  EXPECT_EQ(Error("[{\"s\":1},{\"s\":1},{\"s\":1}]", o, "t.json"),
            ":1: more than 2 records (the limit of one file)");
  o = InputOptions();
  o.limits.max_columns = 3;
  EXPECT_EQ(Error("x,n,k,theta_deg\n", o),
            ":1: more than 3 columns (the limit of one file)");
  EXPECT_EQ(Error("[{\"a\":1,\"b\":1,\"c\":1,\"d\":1}]", o, "t.json"),
            ":1: more than 3 distinct keys (the limit of one file)");
  o = InputOptions();
  o.limits.max_file_bytes = int64_t{2} << 30;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
}

// -------------------------------------------------------- the command

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int RunRelief(const std::string& args) {
  const std::string cmd = std::string(RELIEF_BINARY_DIR) + "/relief analyse " +
                          args + " > /dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WEXITSTATUS(status);
}

// The values of one column of fits.tsv.
std::vector<std::string> Column(const fs::path& tsv, const std::string& name) {
  std::istringstream in(Slurp(tsv));
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> head = Split(line, '\t');
  const auto at = std::find(head.begin(), head.end(), name);
  std::vector<std::string> out;
  if (at == head.end()) return out;
  while (std::getline(in, line)) {
    out.push_back(Split(line, '\t')[at - head.begin()]);
  }
  return out;
}

TEST(DataInputCommand, DocumentedExamplesRun) {
  const fs::path out = Scratch("cli");
  const std::string common = " --family weibull --model independent --no-plots";
  ASSERT_EQ(RunRelief((kExamples / kPsychoPy).string() + " --out " +
                      (out / "psychopy").string() + " --correct key_resp.corr" +
                      common),
            0);
  ASSERT_EQ(RunRelief((kExamples / kCounts).string() + " --out " +
                      (out / "counts").string() + " --guess 0.5 --lapse free" +
                      common),
            0);
  const auto a = Column(out / "psychopy" / "fits.tsv", "threshold");
  const auto b = Column(out / "counts" / "fits.tsv", "threshold");
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a, b);
  EXPECT_HAS(Slurp(out / "psychopy" / "fits.json"), "CSV from PsychoPy");
  ASSERT_EQ(RunRelief((kExamples / kPsychoPyYesNo).string() + " --out " +
                      (out / "yesno").string() +
                      " --response key_resp.keys=y --guess 0" + common),
            0);
  EXPECT_EQ(RunRelief((kExamples / kJsPsychJson).string() + " --out " +
                      (out / "both").string() +
                      " --correct correct --response response"),
            2);
  EXPECT_EQ(RunRelief("/dev/zero --out " + (out / "zero").string()), 2);
  EXPECT_EQ(RunRelief((kExamples / kCounts).string() + " --out " +
                      (out / "cap").string() + " --max-input-mib 0"),
            2);
}

}  // namespace
}  // namespace relief::analysis
