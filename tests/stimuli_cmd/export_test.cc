// `relief stimuli --export` end to end through the executable: the files
// beside the images, read back as PsychoPy's loop reads a conditions file
// (tests/stimuli_cmd/psychopy_conditions.py, pandas) and as JSON, per
// condition and per trial, and the flag errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "tests/protocols/test_util.h"
#include "tests/stimuli/png_tags.h"
#include "tests/stimuli/process.h"

namespace relief::protocols {
namespace {

namespace fs = std::filesystem;
using ::relief::testing::ProcessResult;
using ::relief::testing::ReliefBinary;
using ::relief::testing::RunProcess;
using testing::ReadFile;
using testing::TempDir;
using testing::WriteFile;

const std::string kRelief = ReliefBinary();
// Debian's Python, which has pandas (scripts/setup.sh).
const std::string kPython = "/usr/bin/python3";

ProcessResult Relief(std::vector<std::string> args, const TempDir& dir) {
  args.insert(args.begin(), kRelief);
  return RunProcess(args, dir.path());
}

// The rows PsychoPy's loop would get from each conditions file.
nlohmann::json PsychoPyRows(const std::vector<std::string>& files,
                            const TempDir& dir) {
  std::vector<std::string> argv = {
      kPython, std::string(RELIEF_SOURCE_DIR) +
                   "/tests/stimuli_cmd/psychopy_conditions.py"};
  argv.insert(argv.end(), files.begin(), files.end());
  const ProcessResult e = RunProcess(argv, dir.path());
  EXPECT_EQ(e.status, 0) << e.err
                         << " (needs Debian's python3-pandas: "
                            "scripts/setup.sh installs it)";
  return nlohmann::json::parse(e.out, nullptr, false);
}

std::string SmallProtocol(const TempDir& dir) {
  const std::string path = dir / "small.toml";
  WriteFile(path,
            testing::SmallConstantProtocol() + "[stimulus]\nsize_px = 24\n");
  return path;
}

TEST(StimuliExportCliTest, PsychoPyAndJsPsychFilesBesideTheImages) {
  TempDir dir;
  const std::string out = dir / "stimuli";
  const ProcessResult first =
      Relief({"stimuli", SmallProtocol(dir), "--out", out, "--export",
              "psychopy,jspsych", "--export-prefix", "stimuli/"},
             dir);
  ASSERT_EQ(first.status, 0) << first.err;
  for (const char* name : {"psychopy-conditions.csv", "psychopy-practice.csv",
                           "jspsych-timeline.json", "jspsych-timeline.js"}) {
    EXPECT_TRUE(fs::exists(out + "/" + name)) << name;
    EXPECT_NE(first.out.find(out + "/" + name), std::string::npos) << name;
  }
  const std::string conditions = out + "/psychopy-conditions.csv";
  const std::string practice = out + "/psychopy-practice.csv";
  const nlohmann::json rows = PsychoPyRows({conditions, practice}, dir);
  ASSERT_TRUE(rows.is_object()) << rows;
  ASSERT_EQ(rows[conditions].size(), 12u);  // 6 conditions x 2 placements
  ASSERT_EQ(rows[practice].size(), 36u);    // x 3 practice levels
  auto exists = [&out](const std::string& path) {
    return path.rfind("stimuli/", 0) == 0 &&
           fs::exists(out + "/" + path.substr(8));
  };
  for (const nlohmann::json& r : rows[conditions]) {
    EXPECT_TRUE(exists(r["image_1"])) << r["image_1"];
    EXPECT_TRUE(exists(r["image_2"])) << r["image_2"];
    EXPECT_TRUE(r["reference_s"].is_null());  // an empty cell: None
    EXPECT_TRUE(r["s"].is_number());
    EXPECT_EQ(r["theta_deg"].is_number(), true);
    EXPECT_EQ(r["test_key"], r["test_side"] == "left" ? "left" : "right");
  }
  const nlohmann::json first_row = rows[conditions][0];
  EXPECT_EQ(first_row["condition"], 1);
  EXPECT_EQ(first_row["texture"], "builtin:plaster");

  const nlohmann::json timeline =
      nlohmann::json::parse(ReadFile(out + "/jspsych-timeline.json"));
  ASSERT_FALSE(timeline["preload"].empty());
  for (const nlohmann::json& path : timeline["preload"]) {
    EXPECT_TRUE(exists(path)) << path;
  }
  EXPECT_EQ(timeline["trials"].size(), 12u);
  EXPECT_EQ(timeline["keys"],
            nlohmann::json::array({"arrowleft", "arrowright"}));
  EXPECT_EQ(timeline["trials"][0]["image_1"], first_row["image_1"]);

  // A second run renders nothing and writes the same files.
  const std::string before = ReadFile(conditions);
  const ProcessResult second = Relief(
      {"stimuli", SmallProtocol(dir), "--out", out, "--export", "psychopy",
       "--export", "psychopy", "--export-prefix", "stimuli/"},
      dir);
  ASSERT_EQ(second.status, 0) << second.err;
  EXPECT_NE(second.out.find("0 rendered"), std::string::npos) << second.out;
  EXPECT_EQ(ReadFile(conditions), before);
}

TEST(StimuliExportCliTest, OneRowPerTrialOfAnObserversSession) {
  TempDir dir;
  const std::string out = dir / "stimuli";
  const ProcessResult e =
      Relief({"stimuli", SmallProtocol(dir), "--out", out, "--observer", "p02",
              "--session", "3", "--export", "psychopy,jspsych", "--quiet"},
             dir);
  ASSERT_EQ(e.status, 0) << e.err;
  EXPECT_EQ(e.out, "");
  const std::string csv = out + "/psychopy-sub-p02_ses-3.csv";
  const nlohmann::json rows = PsychoPyRows({csv}, dir);
  ASSERT_TRUE(rows.is_object());
  ASSERT_EQ(rows[csv].size(), 26u);  // every trial, practice first
  EXPECT_EQ(rows[csv][0]["practice"], 1);
  EXPECT_EQ(rows[csv][0]["block"], 0);
  EXPECT_EQ(rows[csv][25]["practice"], 0);
  std::set<int> trials;
  for (const nlohmann::json& r : rows[csv]) {
    trials.insert(r["trial"].get<int>());
    EXPECT_TRUE(fs::exists(out + "/" + r["test_image"].get<std::string>()));
  }
  EXPECT_EQ(trials.size(), 26u);
  const nlohmann::json timeline =
      nlohmann::json::parse(ReadFile(out + "/jspsych-sub-p02_ses-3.json"));
  EXPECT_EQ(timeline["trials"].size(), 26u);
  EXPECT_FALSE(timeline.contains("practice"));
  EXPECT_TRUE(fs::exists(out + "/jspsych-sub-p02_ses-3.js"));
}

TEST(StimuliExportCliTest, FlagErrorsAreOneLineAndStatus2) {
  TempDir dir;
  const std::string protocol = SmallProtocol(dir);
  const std::string stairs = dir / "stairs.toml";
  WriteFile(stairs, testing::SmallStaircaseProtocol());
  const std::string out = dir / "out";
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"stimuli", protocol, "--out", out, "--export", "opensesame"},
       "--export 'opensesame' is not psychopy or jspsych"},
      {{"stimuli", "--grid", "s=0,0.1", "--out", out, "--export", "psychopy"},
       "--export needs a PROTOCOL"},
      {{"stimuli", protocol, "--out", out, "--export", "jspsych", "--shard",
        "1/2"},
       "--export needs the whole set"},
      {{"stimuli", protocol, "--out", out, "--export-prefix", "x/"},
       "--export-prefix is only used with --export"},
      {{"stimuli", stairs, "--out", out, "--observer", "p01", "--export",
        "psychopy"},
       "is a staircase design, whose levels are decided at run time"},
  };
  for (const Case& c : cases) {
    const ProcessResult e = Relief(c.args, dir);
    EXPECT_EQ(e.status, 2) << c.message << ": " << e.err;
    EXPECT_NE(e.err.find(c.message), std::string::npos) << e.err;
    EXPECT_EQ(std::count(e.err.begin(), e.err.end(), '\n'), 1) << e.err;
    EXPECT_FALSE(fs::exists(out)) << "nothing rendered: " << c.message;
  }
}

// The jsPsych file says how the images are encoded (--encode).
TEST(StimuliExportCliTest, TheTimelineSaysHowTheImagesAreEncoded) {
  TempDir dir;
  const std::string out = dir / "stimuli";
  ProcessResult e = Relief(
      {"stimuli", SmallProtocol(dir), "--out", out, "--export", "jspsych"},
      dir);
  ASSERT_EQ(e.status, 0) << e.err;
  nlohmann::json j =
      nlohmann::json::parse(ReadFile(out + "/jspsych-timeline.json"));
  EXPECT_EQ(j["image_encoding"]["values"], "linear");
  EXPECT_EQ(j["image_encoding"]["tag"], "none");
  e = Relief({"stimuli", SmallProtocol(dir), "--out", out, "--export",
              "jspsych", "--encode", "srgb"},
             dir);
  ASSERT_EQ(e.status, 0) << e.err;
  j = nlohmann::json::parse(ReadFile(out + "/jspsych-timeline.json"));
  EXPECT_EQ(j["image_encoding"]["values"], "srgb");
  EXPECT_EQ(j["image_encoding"]["tag"], "sRGB");
  EXPECT_NE(j["image_encoding"]["description"].get<std::string>().find(
                "sRGB-encoded"),
            std::string::npos);
}

// --encode display: the protocol's own transfer, as relief run applies it.
TEST(StimuliExportCliTest, EncodeDisplayUsesTheProtocolsTransfer) {
  TempDir dir;
  const std::string table = dir / "table.toml";
  WriteFile(table, testing::SmallConstantProtocol() +
                       "[stimulus]\nsize_px = 24\n[display]\ncalibration = "
                       "[[0, 0.5], [128, 20], [255, 120]]\n");
  const std::string out = dir / "stimuli";
  ProcessResult e =
      Relief({"stimuli", table, "--out", out, "--export", "jspsych", "--encode",
              "display", "--bit-depth", "16"},
             dir);
  ASSERT_EQ(e.status, 0) << e.err;
  nlohmann::json j =
      nlohmann::json::parse(ReadFile(out + "/jspsych-timeline.json"));
  EXPECT_EQ(j["image_encoding"]["values"],
            "calibration:" + table + " [display]");
  EXPECT_EQ(j["image_encoding"]["tag"], "iCCP");
  const std::string image = out + "/" + j["preload"][0].get<std::string>();
  const relief::testing::PngTags tags = relief::testing::ReadPngTags(image);
  EXPECT_EQ(tags.bit_depth, 16);
  const relief::testing::IccProfile icc = relief::testing::ParseIcc(tags.icc);
  ASSERT_EQ(icc.curve.size(), 256u);
  EXPECT_EQ(icc.curve[0], std::lround(65535 * 0.5 / 120));
  EXPECT_EQ(icc.curve[128], std::lround(65535 * 20.0 / 120));
  EXPECT_EQ(icc.curve[255], 65535);
  // Without a table: the protocol's gamma (2.2 by default).
  e = Relief({"stimuli", SmallProtocol(dir), "--out", dir / "gamma", "--export",
              "jspsych", "--encode", "display"},
             dir);
  ASSERT_EQ(e.status, 0) << e.err;
  j = nlohmann::json::parse(ReadFile(dir / "gamma/jspsych-timeline.json"));
  EXPECT_EQ(j["image_encoding"]["values"], "gamma:2.2");
  const std::string gamma_image =
      dir / ("gamma/" + j["preload"][0].get<std::string>());
  EXPECT_EQ(relief::testing::ReadPngTags(gamma_image).gama, 45455u);
  // A grid has no display.
  e = Relief({"stimuli", "--grid", "s=0,0.1", "--out", dir / "grid", "--encode",
              "display"},
             dir);
  EXPECT_EQ(e.status, 2);
  EXPECT_NE(e.err.find("--encode display needs a PROTOCOL"), std::string::npos)
      << e.err;
}

}  // namespace
}  // namespace relief::protocols
