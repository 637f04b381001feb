// relief reference, relief calibrate and relief figures end to end: files,
// formats, fast against brute, bad flags (exit 2, one line), and the
// claims of docs/REFERENCE.md "6. Figure 3 regenerated" on the default
// figure3.tsv.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "relief/stimuli/image_io.h"
#include "tests/stimuli/test_util.h"

namespace relief {
namespace {

using testing::CountLines;
using testing::ReadBytes;
using testing::ReadTsv;
using testing::RunRelief;
using testing::TempDir;

TEST(ReferenceCliTest, ImagesStatsAndSurface) {
  TempDir dir;
  const auto r = RunRelief(
      "reference --size 48 --supersample 1 --theta "
      "20,60:80:20 --out " +
      dir.File("out"));
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* name :
       {"low_theta20.png", "low_theta60.png", "low_theta80.png"}) {
    stimuli::ImageData img;
    std::string error;
    ASSERT_TRUE(stimuli::ReadImage(dir.File("out/") + name, {}, &img, &error))
        << error;
    EXPECT_EQ(img.width, 48);
    EXPECT_EQ(img.channels, 1);
    EXPECT_EQ(img.format, stimuli::SampleFormat::kUInt8);
  }
  const auto rows = ReadTsv(dir.File("out/stats.tsv"));
  ASSERT_EQ(rows.size(), 4u);
  const std::vector<std::string> header = rows[0];
  std::map<std::string, size_t> col;
  for (size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  for (const char* c : {"file", "theta_deg", "pixels", "mean", "sd", "p5",
                        "p50", "p95", "contrast", "blackshot", "bimodality",
                        "shadowed", "attached", "cast", "smith"}) {
    EXPECT_TRUE(col.count(c)) << c;
  }
  EXPECT_EQ(rows[1][col["theta_deg"]], "20");
  EXPECT_EQ(rows[1][col["pixels"]], "2304");
  // Contrast rises toward grazing.
  EXPECT_LT(std::stod(rows[1][col["contrast"]]),
            std::stod(rows[3][col["contrast"]]));
  std::ifstream in(dir.File("out/surface.json"));
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_NEAR(j["surface"]["measured"]["alpha"].get<double>(), 0.15, 1e-12);
  EXPECT_EQ(j["surface"]["preset"], "low");
  EXPECT_TRUE(j["surface"]["customized"].get<bool>());  // --size 48
  EXPECT_FALSE(j["builtin"].get<bool>());
}

TEST(ReferenceCliTest, FastAndBruteWriteIdenticalFiles) {
  TempDir dir;
  for (const char* method : {"fast", "brute"}) {
    const auto r = RunRelief(
        "reference --preset high --size 40 --theta 30,75,85 --phi 20 "
        "--shadows " +
        std::string(method) + " --out " + dir.File(method));
    ASSERT_EQ(r.status, 0) << r.err;
  }
  for (const char* name : {"high_theta30.png", "high_theta75.png",
                           "high_theta85.png", "stats.tsv"}) {
    EXPECT_EQ(ReadBytes(dir.File(std::string("fast/") + name)),
              ReadBytes(dir.File(std::string("brute/") + name)))
        << name;
  }
}

TEST(ReferenceCliTest, SixteenBitAndFloatImages) {
  TempDir dir;
  for (const auto& [format, expected] :
       std::vector<std::pair<std::string, stimuli::SampleFormat>>{
           {"png16", stimuli::SampleFormat::kUInt16},
           {"exr", stimuli::SampleFormat::kFloat}}) {
    const auto r =
        RunRelief("reference --size 32 --theta 40 --format " + format +
                  " --ambient 0.1 --interreflection "
                  "--rays 4 --out " +
                  dir.File(format));
    ASSERT_EQ(r.status, 0) << r.err;
    const std::string file =
        dir.File(format + "/low_theta40." + (format == "exr" ? "exr" : "png"));
    stimuli::ImageData img;
    std::string error;
    ASSERT_TRUE(stimuli::ReadImage(file, {}, &img, &error)) << error;
    EXPECT_EQ(img.format, expected) << format;
  }
}

TEST(ReferenceCliTest, BadFlagsExitTwoWithOneLine) {
  TempDir dir;
  const std::string out = " --out " + dir.File("bad");
  for (const std::string& args : std::vector<std::string>{
           "reference --preset medium" + out, "reference --theta 95" + out,
           "reference --theta 10:x" + out, "reference --shadows exact" + out,
           "reference --supersample 9" + out,
           "reference --alpha 0.2 --rms-height 1" + out,
           "reference --format jpg" + out, "reference --seed abc" + out,
           "reference --size 4" + out, "reference --rays 0" + out,
           "reference --albedo 2" + out, "reference --exposure 0" + out,
           "reference --nonsense" + out, "reference",
           "calibrate --theta 40 --size 32", "calibrate --profile bumpy",
           "calibrate --fiducial 2", "figures --vector png" + out,
           "figures --s 2" + out}) {
    const auto r = RunRelief(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    EXPECT_EQ(CountLines(r.err), 1) << args << "\n" << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir.File("bad/stats.tsv")));
}

TEST(CalibrateCliTest, FitsSAndPrintsTheResidualCurve) {
  TempDir dir;
  const auto r =
      RunRelief("calibrate --size 64 --supersample 1 --theta 10:80:10 --out " +
                dir.File("cal.tsv"));
  ASSERT_EQ(r.status, 0) << r.err;
  std::map<std::string, std::string> kv;
  std::stringstream ss(r.out);
  std::string line;
  int table_rows = 0;
  bool in_table = false;
  while (std::getline(ss, line)) {
    if (line.rfind("theta_deg\t", 0) == 0) {
      in_table = true;
      continue;
    }
    const size_t tab = line.find('\t');
    if (in_table) {
      ++table_rows;
    } else if (tab != std::string::npos) {
      kv[line.substr(0, tab)] = line.substr(tab + 1);
    }
  }
  ASSERT_TRUE(kv.count("s")) << r.out;
  const double s = std::stod(kv["s"]);
  EXPECT_GT(s, 0.0);
  EXPECT_LT(s, 1.0);
  EXPECT_NE(kv["s_se"], "n/a");
  EXPECT_EQ(kv["paper_s"], "0.09");
  EXPECT_EQ(table_rows, 8);
  EXPECT_EQ(ReadTsv(dir.File("cal.tsv")).size(), 9u);
}

// The checks of docs/REFERENCE.md "6. Figure 3 regenerated" on a figures
// run: columns, the 2D contrast constant
// over theta, the reference's and 2.5D's rising monotonically and steepest
// near grazing, and Sarle's bimodality of 2.5D at grazing above 5/9 where
// 2D's is not.
void CheckFigure3(const std::string& path, size_t angles, bool strict) {
  const auto rows = ReadTsv(path);
  ASSERT_EQ(rows.size(), 1 + 2 * 3 * angles);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"surface", "method", "theta_deg",
                                               "p5", "p50", "p95", "contrast",
                                               "blackshot", "bimodality"}));
  std::map<std::string, std::vector<std::vector<std::string>>> by;
  for (size_t i = 1; i < rows.size(); ++i) {
    by[rows[i][0] + "/" + rows[i][1]].push_back(rows[i]);
  }
  for (const char* surface : {"low", "high"}) {
    const std::string s(surface);
    const auto& d2 = by[s + "/2d"];
    ASSERT_EQ(d2.size(), angles);
    double lo = 1e9, hi = -1e9;
    for (const auto& row : d2) {
      lo = std::min(lo, std::stod(row[6]));
      hi = std::max(hi, std::stod(row[6]));
    }
    EXPECT_LT((hi - lo) / lo, 0.01) << s;
    for (const char* method : {"reference", "2.5d"}) {
      const auto& m = by[s + "/" + method];
      double last_step = -1;
      for (size_t i = 1; i < m.size(); ++i) {
        const double step = std::stod(m[i][6]) - std::stod(m[i - 1][6]);
        EXPECT_GT(step, 0) << s << " " << method << " at " << m[i][2];
        last_step = step;
        if (i + 1 == m.size()) {
          for (size_t k = 1; k + 1 < m.size(); ++k) {
            EXPECT_GT(last_step, std::stod(m[k][6]) - std::stod(m[k - 1][6]))
                << s << " " << method;
          }
        }
      }
    }
    if (strict) {
      const double b25 = std::stod(by[s + "/2.5d"].back()[8]);
      const double b2 = std::stod(d2.back()[8]);
      EXPECT_GT(b25, 5.0 / 9.0) << s;
      EXPECT_LT(b2, 5.0 / 9.0) << s;
    }
  }
}

TEST(FiguresCliTest, SmallRunWritesEveryFile) {
  TempDir dir;
  const auto r = RunRelief(
      "figures --size 48 --supersample 1 --theta 20,50,80 --vector both "
      "--figure1-size 64 --out " +
      dir.File("fig"));
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* stem : {"figure1", "figure3", "smith", "calibration"}) {
    const std::string png =
        ReadBytes(dir.File(std::string("fig/") + stem + ".png"));
    ASSERT_GT(png.size(), 1000u) << stem;
    EXPECT_EQ(png.substr(1, 3), "PNG") << stem;
    EXPECT_EQ(
        ReadBytes(dir.File(std::string("fig/") + stem + ".pdf")).substr(0, 4),
        "%PDF")
        << stem;
    EXPECT_NE(
        ReadBytes(dir.File(std::string("fig/") + stem + ".svg")).find("<svg"),
        std::string::npos)
        << stem;
  }
  CheckFigure3(dir.File("fig/figure3.tsv"), 3, /*strict=*/false);
  EXPECT_EQ(ReadTsv(dir.File("fig/smith.tsv")).size(), 1u + 2 * 17);
}

TEST(FiguresCliTest, DefaultFigure3MeetsTheIssuesChecks) {
  TempDir dir;
  const auto r = RunRelief("figures --vector none --out " + dir.File("fig"));
  ASSERT_EQ(r.status, 0) << r.err;
  CheckFigure3(dir.File("fig/figure3.tsv"), 8, /*strict=*/true);
  // The 2D and 2.5D sets were fed with the built-in textures: at 40 degrees
  // the 2D median is cos 40 times the texture's.
  const auto rows = ReadTsv(dir.File("fig/figure3.tsv"));
  for (const auto& row : rows) {
    if (row[0] == "high" && row[1] == "reference" && row[2] == "80") {
      EXPECT_GT(std::stod(row[8]), 5.0 / 9.0);  // high relief: bimodal
      EXPECT_GT(std::stod(row[4]), 0.0);        // the median stays above 0
    }
  }
}

}  // namespace
}  // namespace relief
