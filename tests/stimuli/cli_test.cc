// relief render and relief stats end to end: outputs, bit depths, the
// statistics files, and a corpus of bad inputs (exit 2, one line, no
// output file left behind).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "relief/stimuli/image_io.h"
#include "tests/stimuli/test_util.h"

namespace relief {
namespace {

using testing::RunRelief;
using testing::TempDir;

int CountLines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

// Files in `dir` (to prove that nothing partial was left behind).
std::vector<std::string> Listing(const TempDir& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

TEST(RenderCliTest, DefaultsWriteImageStatsAndMask) {
  TempDir dir;
  const auto r = RunRelief("render --object cylinder --size 64x48 --out " +
                           dir.File("c.png") + " --stats " +
                           dir.File("c.json") + " --mask " + dir.File("m.png"));
  ASSERT_EQ(r.status, 0) << r.err;
  stimuli::ImageData img;
  std::string error;
  ASSERT_TRUE(stimuli::ReadImage(dir.File("c.png"), {}, &img, &error)) << error;
  EXPECT_EQ(img.width, 64);
  EXPECT_EQ(img.height, 48);
  EXPECT_EQ(img.channels, 1);
  EXPECT_EQ(img.format, stimuli::SampleFormat::kUInt8);
  std::ifstream in(dir.File("c.json"));
  const nlohmann::json j = nlohmann::json::parse(in);
  for (const char* key : {"pixels", "mean", "sd", "p5", "p50", "p95",
                          "contrast", "blackshot", "histogram"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_GT(j["pixels"].get<int>(), 1000);
  EXPECT_LT(j["pixels"].get<int>(), 64 * 48);  // object pixels only
  EXPECT_EQ(j["histogram"]["counts"].size(), 256u);
  ASSERT_TRUE(stimuli::ReadImage(dir.File("m.png"), {}, &img, &error));
  EXPECT_EQ(img.values[0], 0.0);  // corner: background
}

TEST(RenderCliTest, UndefinedContrastIsNull) {
  TempDir dir;
  const auto r =
      RunRelief("render --mode diffuse --theta 180 --out " + dir.File("d.png") +
                " --stats " + dir.File("d.json"));
  ASSERT_EQ(r.status, 0) << r.err;
  std::ifstream in(dir.File("d.json"));
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_TRUE(j["contrast"].is_null());
  EXPECT_FALSE(j["notes"].empty());
}

TEST(RenderCliTest, BitDepthIsKept) {
  TempDir dir;
  std::vector<double> v(16 * 16);
  for (size_t i = 0; i < v.size(); ++i) v[i] = (i % 97) / 96.0;
  testing::WriteTestImage(dir.File("t16.png"), 16, 16, 1, v, "uint16");
  testing::WriteTestImage(dir.File("tf.exr"), 16, 16, 1, v, "float");
  struct Case {
    std::string in, out;
    stimuli::SampleFormat expected;
  };
  for (const Case& c :
       {Case{"t16.png", "o16.png", stimuli::SampleFormat::kUInt16},
        Case{"tf.exr", "of.exr", stimuli::SampleFormat::kFloat},
        Case{"tf.exr", "of.tif", stimuli::SampleFormat::kFloat},
        Case{"tf.exr", "of.png", stimuli::SampleFormat::kUInt16}}) {
    const auto r = RunRelief("render --mode warp --texture " + dir.File(c.in) +
                             " --out " + dir.File(c.out));
    ASSERT_EQ(r.status, 0) << r.err;
    stimuli::ImageData img;
    std::string error;
    ASSERT_TRUE(stimuli::ReadImage(dir.File(c.out), {}, &img, &error));
    EXPECT_EQ(img.format, c.expected) << c.out;
    for (size_t i = 0; i < v.size(); ++i) {
      const double tol = c.expected == stimuli::SampleFormat::kUInt16
                             ? 0.5 / 65535 + 1e-9
                             : 1e-7;
      ASSERT_NEAR(img.values[i], v[i], tol) << c.out << " " << i;
    }
  }
}

TEST(StatsCliTest, TsvColumnsAlphaMaskAndBadFiles) {
  TempDir dir;
  // Gray + alpha: only the opaque pixels count.
  testing::WriteTestImage(dir.File("ga.png"), 3, 1, 2,
                          {0.2, 1.0, 0.4, 1.0, 0.9, 0.0}, "uint8");
  const auto r =
      RunRelief("stats " + dir.File("ga.png") + " " + dir.File("missing.png") +
                " --json " + dir.File("s.json"));
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  std::istringstream lines(r.out);
  std::string header, row;
  std::getline(lines, header);
  std::getline(lines, row);
  EXPECT_EQ(header,
            "file\tpixels\tmean\tsd\tp5\tp50\tp95\tcontrast\tblackshot");
  std::vector<std::string> cells;
  std::stringstream ss(row);
  std::string cell;
  while (std::getline(ss, cell, '\t')) cells.push_back(cell);
  ASSERT_EQ(cells.size(), 9u);
  EXPECT_EQ(cells[1], "2");
  EXPECT_DOUBLE_EQ(std::stod(cells[2]), (51 + 102) / 2.0 / 255);
  // The JSON has the readable file with its histogram.
  std::ifstream in(dir.File("s.json"));
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j.size(), 1u);
  EXPECT_EQ(j[0]["pixels"], 2);
  EXPECT_EQ(j[0]["histogram"]["counts"][51], 1);
  EXPECT_EQ(j[0]["histogram"]["counts"][102], 1);
}

struct BadCase {
  std::string name;
  std::string args;  // {dir} is replaced by the temp folder
};

class BadInputTest : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInputTest, ExitTwoOneLineNoOutput) {
  TempDir dir;
  // A corpus of broken inputs in the folder.
  testing::WriteBytes(dir.File("text.png"), "not an image\n");
  testing::WriteTestImage(dir.File("ok.png"), 32, 32, 1,
                          std::vector<double>(32 * 32, 0.5), "uint8");
  const std::string ok = testing::ReadBytes(dir.File("ok.png"));
  testing::WriteBytes(dir.File("trunc.png"), ok.substr(0, ok.size() / 2));
  testing::WriteBytes(dir.File("zero.png"), testing::PngHeader(0, 0));
  testing::WriteBytes(dir.File("huge.png"),
                      testing::PngHeader(1000000, 1000000));
  testing::WriteTestImage(dir.File("nan.exr"), 2, 2, 1,
                          {0.5, std::nan(""), 0.5, 0.5}, "float");
  testing::WriteTestImage(
      dir.File("inf.exr"), 2, 2, 1,
      {0.5, std::numeric_limits<double>::infinity(), 0.5, 0.5}, "float");
  testing::WriteTestImage(dir.File("neg.exr"), 2, 2, 1, {0.5, -1.0, 0.5, 0.5},
                          "float");
  const std::vector<std::string> before = Listing(dir);

  std::string args = GetParam().args;
  for (size_t p; (p = args.find("{dir}")) != std::string::npos;) {
    args.replace(p, 5, dir.path().string());
  }
  // A truncated PNG takes OpenImageIO's error path, which leaks inside the
  // library; under AddressSanitizer full malloc stacks let tests/lsan.supp
  // recognise it (slow, so only for these cases).
  const bool truncated = args.find("trunc.png") != std::string::npos;
  const auto r = RunRelief(args, truncated ? "fast_unwind_on_malloc=0" : "");
  EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
  EXPECT_EQ(CountLines(r.err), 1) << args << "\n" << r.err;
  EXPECT_EQ(Listing(dir), before) << "files left behind by " << args;
}

INSTANTIATE_TEST_SUITE_P(
    Corpus, BadInputTest,
    ::testing::Values(
        BadCase{"missing",
                "render --texture {dir}/missing.png --out {dir}/o.png"},
        BadCase{"text", "render --texture {dir}/text.png --out {dir}/o.png"},
        BadCase{"truncated",
                "render --texture {dir}/trunc.png --out {dir}/o.png"},
        BadCase{"zero", "render --texture {dir}/zero.png --out {dir}/o.png"},
        BadCase{"huge", "render --texture {dir}/huge.png --out {dir}/o.png"},
        BadCase{"nan", "render --texture {dir}/nan.exr --out {dir}/o.png"},
        BadCase{"inf", "render --texture {dir}/inf.exr --out {dir}/o.png"},
        BadCase{"negative", "render --texture {dir}/neg.exr --out {dir}/o.png"},
        BadCase{"folder", "render --texture {dir} --out {dir}/o.png"},
        BadCase{"s_high", "render --s 1.5 --out {dir}/o.png"},
        BadCase{"s_low", "render --s -0.01 --out {dir}/o.png"},
        BadCase{"s_nan", "render --s nan --out {dir}/o.png"},
        BadCase{"theta_nan", "render --theta nan --out {dir}/o.png"},
        BadCase{"theta_inf", "render --theta inf --out {dir}/o.png"},
        BadCase{"theta_range", "render --theta 181 --out {dir}/o.png"},
        BadCase{"phi_inf", "render --phi -inf --out {dir}/o.png"},
        BadCase{"size_zero", "render --size 0x10 --out {dir}/o.png"},
        BadCase{"size_text", "render --size big --out {dir}/o.png"},
        BadCase{"mode", "render --mode shiny --out {dir}/o.png"},
        BadCase{"object", "render --object cube --out {dir}/o.png"},
        BadCase{"mesh", "render --object {dir}/none.obj --out {dir}/o.png"},
        BadCase{"fiducial", "render --fiducial 2 --out {dir}/o.png"},
        BadCase{"roughness", "render --roughness -1 --out {dir}/o.png"},
        BadCase{"supersample", "render --supersample 99 --out {dir}/o.png"},
        BadCase{"out_folder", "render --out {dir}/no/such/o.png"},
        BadCase{"out_ext", "render --out {dir}/o.unknownext"},
        BadCase{"flag", "render --bogus --out {dir}/o.png"},
        BadCase{"no_out", "render"},
        BadCase{"stats_text", "stats {dir}/text.png"},
        BadCase{"stats_trunc", "stats {dir}/trunc.png"}),
    [](const ::testing::TestParamInfo<BadCase>& info) {
      return info.param.name;
    });

}  // namespace
}  // namespace relief
