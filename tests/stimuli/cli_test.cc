// relief render and relief stats end to end: outputs, bit depths, the
// statistics files, and a corpus of bad inputs (exit 2, one line, no
// output file left behind).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "relief/stimuli/image_io.h"
#include "tests/stimuli/test_util.h"

namespace relief {
namespace {

using testing::CountLines;
using testing::RunRelief;
using testing::TempDir;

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

// The object mask travels with the image: relief stats of a rendered
// cylinder counts what render --stats counts (the values then differ only by
// the file's 8-bit rounding), and a photograph is all object.
TEST(StatsCliTest, AgreesWithRenderStats) {
  TempDir dir;
  ASSERT_EQ(RunRelief("render --object cylinder --size 96x64 --out " +
                      dir.File("c.png") + " --stats " + dir.File("c.json") +
                      " --mask " + dir.File("m.png"))
                .status,
            0);
  ASSERT_EQ(RunRelief("render --object cylinder --size 96x64 --out " +
                      dir.File("c.tif"))
                .status,
            0);
  std::ifstream in(dir.File("c.json"));
  const nlohmann::json render = nlohmann::json::parse(in);
  // The PNG carries its mask; the TIFF needs --mask.
  const auto png = RunRelief("stats " + dir.File("c.png"));
  const auto tif =
      RunRelief("stats " + dir.File("c.tif") + " --mask " + dir.File("m.png"));
  const auto whole = RunRelief("stats " + dir.File("c.tif"));
  for (const auto* r : {&png, &tif, &whole}) ASSERT_EQ(r->status, 0) << r->err;
  for (const auto* r : {&png, &tif}) {
    const auto rows = testing::TsvRows(r->out);
    ASSERT_EQ(rows.size(), 2u);
    EXPECT_EQ(rows[1][1], std::to_string(render["pixels"].get<int>()));
    EXPECT_NEAR(std::stod(rows[1][2]), render["mean"].get<double>(), 0.5 / 255);
    EXPECT_NEAR(std::stod(rows[1][5]), render["p50"].get<double>(), 0.5 / 255);
  }
  EXPECT_EQ(testing::TsvRows(whole.out)[1][1], std::to_string(96 * 64));
  // A mask of another size is refused, naming both.
  const auto other =
      RunRelief("stats " + dir.File("c.tif") + " --mask " + dir.File("c.png"));
  EXPECT_EQ(other.status, 0) << other.err;  // same size: fine (all < 1)
  testing::WriteTestImage(dir.File("small.png"), 4, 4, 1,
                          std::vector<double>(16, 1.0), "uint8");
  const auto wrong = RunRelief("stats " + dir.File("c.tif") + " --mask " +
                               dir.File("small.png"));
  EXPECT_EQ(wrong.status, 2);
  EXPECT_EQ(CountLines(wrong.err), 1) << wrong.err;
  EXPECT_NE(wrong.err.find("4x4"), std::string::npos) << wrong.err;
}

// A full disk, simulated by a file-size limit (no privileges needed): exit
// status 1, one line naming the file, nothing left behind, and an older
// file under that name untouched.
TEST(RenderCliTest, FailedWriteIsExitOneAndLeavesNothing) {
  TempDir dir;
  const std::string out = dir.File("o.png");
  const auto ok = RunRelief("render --size 128x128 --out " + out);
  ASSERT_EQ(ok.status, 0) << ok.err;
  const std::string before = testing::ReadBytes(out);
  const auto r = RunRelief("render --size 512x512 --theta 30 --out " + out, "",
                           testing::FileSizeLimit(16 * 1024));
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(out), std::string::npos) << r.err;
  EXPECT_EQ(testing::ReadBytes(out), before);
  EXPECT_EQ(Listing(dir), std::vector<std::string>{"o.png"});
  // The statistics file too.
  const auto s = RunRelief("render --size 32x32 --out " + dir.File("p.pgm") +
                               " --stats " + dir.File("s.json"),
                           "", testing::FileSizeLimit(2048));
  EXPECT_EQ(s.status, 1) << s.err;
  EXPECT_EQ(CountLines(s.err), 1) << s.err;
  EXPECT_NE(s.err.find("s.json"), std::string::npos) << s.err;
  EXPECT_FALSE(std::filesystem::exists(dir.File("s.json")));
}

// A rendering is not possible without writing; a stimulus set that meets a
// full disk stops with exit status 1, lists only the images it verified,
// and a rerun completes it; a file damaged later is rendered again.
TEST(StimuliCliTest, FullDiskThenRerunCompletesTheSet) {
  TempDir dir;
  const std::string out = dir.File("set");
  // Six small stimuli that fit under the limit, each followed by a large
  // one that does not (at --png-level 0 the sizes are known).
  const std::string grid =
      "stimuli --grid 'mode=2.5d;s=0:0.1:0.02;theta=40;size=16x16,96x96' "
      "--jobs 1 --png-level 0 --out " +
      out;
  const auto r = RunRelief(grid, "", testing::FileSizeLimit(8 * 1024));
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(out), std::string::npos) << r.err;
  // The manifest lists exactly the images written, each whole.
  std::istringstream manifest(testing::ReadBytes(out + "/manifest.tsv"));
  std::string line;
  std::getline(manifest, line);
  const std::vector<std::string> header = [&] {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, '\t')) cells.push_back(cell);
    return cells;
  }();
  const size_t file_col =
      std::find(header.begin(), header.end(), "file") - header.begin();
  const size_t bytes_col =
      std::find(header.begin(), header.end(), "file_bytes") - header.begin();
  ASSERT_LT(bytes_col, header.size());
  int rows = 0;
  while (std::getline(manifest, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, '\t')) cells.push_back(cell);
    const std::string file = out + "/" + cells[file_col];
    EXPECT_EQ(std::to_string(testing::ReadBytes(file).size()),
              cells[bytes_col]);
    ++rows;
  }
  int images = 0;
  for (const auto& e : std::filesystem::directory_iterator(out)) {
    if (e.path().extension() != ".png") continue;
    ++images;
    stimuli::Image image;
    EXPECT_TRUE(stimuli::ReadImageFile(e.path().string(), {}, &image).ok())
        << e.path();
  }
  EXPECT_GE(rows, 1);
  EXPECT_EQ(rows, images);
  // The rerun renders what is missing.
  const auto again = RunRelief(grid);
  ASSERT_EQ(again.status, 0) << again.err;
  EXPECT_NE(again.out.find(std::to_string(rows) + " up to date"),
            std::string::npos)
      << again.out;
  // Damage one image: the next run renders exactly that one again.
  std::string victim;
  for (const auto& e : std::filesystem::directory_iterator(out)) {
    if (e.path().extension() == ".png") victim = e.path().string();
  }
  ASSERT_FALSE(victim.empty());
  const std::string bytes = testing::ReadBytes(victim);
  testing::WriteBytes(victim, bytes.substr(0, bytes.size() / 2));
  const auto repair = RunRelief(grid);
  EXPECT_EQ(repair.status, 0) << repair.err;
  EXPECT_NE(repair.out.find("11 up to date"), std::string::npos) << repair.out;
  EXPECT_EQ(testing::ReadBytes(victim), bytes);
}

// The image module is loaded only for the formats that need it: a PNG
// renders without it, an EXR texture then fails with one line saying where
// it was looked for; the relief executable links no OpenImageIO.
TEST(ImageModuleCliTest, LoadedOnlyWhenNeeded) {
  TempDir dir;
  testing::WriteTestImage(dir.File("t.exr"), 8, 8, 1,
                          std::vector<double>(64, 0.5), "float");
  testing::WriteTestImage(dir.File("t.png"), 8, 8, 1,
                          std::vector<double>(64, 0.5), "uint8");
  const std::string none = "RELIEF_IMAGE_MODULE=" + dir.File("none.so") + " ";
  const auto png = RunRelief(
      "render --texture " + dir.File("t.png") + " --out " + dir.File("o.png"),
      "", none);
  EXPECT_EQ(png.status, 0) << png.err;
  const auto exr = RunRelief(
      "render --texture " + dir.File("t.exr") + " --out " + dir.File("o2.png"),
      "", none);
  EXPECT_EQ(exr.status, 2) << exr.err;
  EXPECT_EQ(CountLines(exr.err), 1) << exr.err;
  EXPECT_NE(exr.err.find("RELIEF_IMAGE_MODULE"), std::string::npos) << exr.err;
  const auto with = RunRelief("render --texture " + dir.File("t.exr") +
                              " --out " + dir.File("o3.tif"));
  EXPECT_EQ(with.status, 0) << with.err;
  const std::string ldd = dir.File("ldd.txt");
  ASSERT_EQ(
      std::system(("ldd " + std::string(RELIEF_BINARY_DIR) + "/relief > " + ldd)
                      .c_str()),
      0);
  const std::string libs = testing::ReadBytes(ldd);
  EXPECT_EQ(libs.find("OpenImageIO"), std::string::npos);
  EXPECT_NE(libs.find("libspng"), std::string::npos);
}

// The crafted GIF (a few bytes declaring a 65535 x 65535 screen) in every
// subcommand that reads images: exit status 2, one line, no signal.
TEST(HostileImageCliTest, CraftedGifInEverySubcommand) {
  TempDir dir;
  std::string gif = "GIF89a";
  gif += std::string("\xff\xff\xff\xff\x80\x00\x00", 7);
  gif += std::string("\x00\x00\x00\xff\xff\xff", 6);
  gif += std::string(",\x00\x00\x00\x00\x40\x00\x40\x00\x00", 10);
  gif += std::string("\x02\x02\x4c\x01\x00;", 6);
  const std::string path = dir.File("crafted.gif");
  testing::WriteBytes(path, gif);
  std::string protocol = testing::ReadBytes(std::string(RELIEF_SOURCE_DIR) +
                                            "/protocols/roughness-2afc.toml");
  const std::string builtin = "\"builtin:plaster\"";
  protocol.replace(protocol.find(builtin), builtin.size(), "\"" + path + "\"");
  testing::WriteBytes(dir.File("p.toml"), protocol);
  const std::string p = dir.File("p.toml");
  for (const std::string& args :
       {"render --texture " + path + " --out " + dir.File("o.png"),
        "stats " + path,
        "stimuli --grid 'texture=" + path + "' --out " + dir.File("s"),
        "simulate " + p +
            " --model contrast:noise=0.1,seed=1 --observers 1 "
            "--data " +
            dir.File("d"),
        "run " + p + " --observer x --data " + dir.File("r")}) {
    const auto r = RunRelief(args, "", "DISPLAY= ");
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    EXPECT_EQ(CountLines(r.err), 1) << args << "\n" << r.err;
    EXPECT_NE(r.err.find("crafted.gif"), std::string::npos) << r.err;
  }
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
  ASSERT_EQ(::mkfifo(dir.File("fifo").c_str(), 0644), 0);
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
        BadCase{"out_fifo", "render --out {dir}/fifo"},
        BadCase{"stats_json_fifo", "stats {dir}/ok.png --json {dir}/fifo"},
        BadCase{"texture_fifo",
                "render --texture {dir}/fifo --out {dir}/o.png"},
        BadCase{"stats_fifo", "stats {dir}/fifo"},
        BadCase{"flag", "render --bogus --out {dir}/o.png"},
        BadCase{"no_out", "render"},
        BadCase{"stats_text", "stats {dir}/text.png"},
        BadCase{"stats_nan", "stats {dir}/nan.exr"},
        BadCase{"stats_inf", "stats {dir}/inf.exr"},
        BadCase{"stats_negative", "stats {dir}/neg.exr"},
        BadCase{"stats_huge", "stats {dir}/huge.png"},
        BadCase{"stats_folder", "stats {dir}"},
        BadCase{"stats_budget", "stats {dir}/ok.png --max-memory 100"},
        BadCase{"max_memory", "render --max-memory lots --out {dir}/o.png"},
        BadCase{"png_level", "render --png-level 13 --out {dir}/o.png"},
        BadCase{"stats_trunc", "stats {dir}/trunc.png"}),
    [](const ::testing::TestParamInfo<BadCase>& info) {
      return info.param.name;
    });

}  // namespace
}  // namespace relief
