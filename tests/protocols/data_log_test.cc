#include "relief/protocols/data_log.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tests/protocols/test_util.h"

namespace relief::protocols {
namespace {

using stimuli::Mode;

TEST(DataLogTest, ColumnsIncludeTheContract) {
  const std::vector<std::string>& c = LogColumns();
  for (const char* name : {"trial",
                           "block",
                           "s",
                           "theta_deg",
                           "phi_deg",
                           "object",
                           "texture",
                           "test_mode",
                           "reference_mode",
                           "test_side",
                           "response",
                           "chose_test",
                           "response_time",
                           "onset",
                           "run",
                           "dropped_frames",
                           "timing",
                           "test_offset_x",
                           "test_offset_y",
                           "reference_offset_x",
                           "reference_offset_y",
                           "test_hash",
                           "reference_hash",
                           "test_contrast",
                           "reference_contrast",
                           "practice",
                           "design",
                           "staircase"}) {
    EXPECT_NE(std::find(c.begin(), c.end(), name), c.end()) << name;
  }
  EXPECT_EQ(c.front(), "trial");
  EXPECT_EQ(LogHeader().back(), '\n');
}

TEST(DataLogTest, SidecarDescribesEveryColumn) {
  const LoadResult r =
      LoadProtocol(testing::ExamplesDir() + "/staircase-theta.toml");
  ASSERT_TRUE(r.ok());
  const nlohmann::json j = nlohmann::json::parse(SidecarJson(*r.protocol));
  // The columns and the BIDS task metadata, nothing else.
  ASSERT_EQ(j.size(), LogColumns().size() + 3);
  EXPECT_EQ(j["TaskName"], r.protocol->experiment.task);
  EXPECT_EQ(j["TaskDescription"], r.protocol->experiment.description);
  EXPECT_EQ(j["Instructions"], r.protocol->instructions.text);
  EXPECT_FALSE(j["Instructions"].get<std::string>().empty());
  for (const std::string& name : LogColumns()) {
    ASSERT_TRUE(j.contains(name)) << name;
    EXPECT_FALSE(j[name]["LongName"].get<std::string>().empty());
    EXPECT_FALSE(j[name]["Description"].get<std::string>().empty());
  }
  for (const char* level :
       {"synchronized", "approximate", "unchecked", "nominal"}) {
    EXPECT_TRUE(j["timing"]["Levels"].contains(level)) << level;
  }
  EXPECT_EQ(j["onset"]["Units"], "s");
  EXPECT_EQ(j["response_time"]["Units"], "s");
  EXPECT_EQ(j["theta_deg"]["Units"], "degree");
  EXPECT_TRUE(j["test_side"]["Levels"].contains("first"));  // sequential
  EXPECT_TRUE(j["staircase"]["Levels"].contains("sc08"));
  EXPECT_TRUE(j["response"]["Levels"].contains("2"));
  EXPECT_TRUE(j["chose_test"]["Levels"].contains("1"));
  EXPECT_TRUE(j["condition"]["Levels"].contains("4"));
}

TEST(DataLogTest, TheReadmeDocumentsEveryColumn) {
  const std::string readme =
      testing::ReadFile(testing::ExamplesDir() + "/README.md");
  for (const std::string& name : LogColumns()) {
    EXPECT_NE(readme.find("`" + name + "`"), std::string::npos) << name;
  }
}

TEST(DataLogTest, RowsHaveOneFieldPerColumnAndNaForMissing) {
  Trial t;
  t.number = 3;
  t.block = 1;
  t.design = DesignType::kConstant;
  t.condition = 2;
  t.s = 0.09;
  t.test.mode = Mode::k25D;
  t.test.s = 0.09;
  t.test.object = "cylinder";
  t.test.texture = "builtin:plaster";
  t.test.theta_deg = 40;
  t.reference.mode = Mode::kDiffuse;
  t.test_interval = 1;
  TrialOutcome o;
  o.onset_s = 12.5;
  o.run = 2;
  const std::string row = FormatLogRow(t, o);
  ASSERT_EQ(row.back(), '\n');
  const LogRead read = ParseLog(LogHeader() + row);
  ASSERT_TRUE(read.table.has_value()) << read.error;
  const LogTable& table = *read.table;
  ASSERT_EQ(table.rows.size(), 1u);
  EXPECT_EQ(table.Get(0, "trial"), "3");
  EXPECT_EQ(table.Get(0, "s"), "0.09");
  EXPECT_EQ(table.Get(0, "reference_s"), "n/a");
  EXPECT_EQ(table.Get(0, "staircase"), "n/a");
  EXPECT_EQ(table.Get(0, "test_side"), "right");
  EXPECT_EQ(table.Get(0, "response"), "n/a");
  EXPECT_EQ(table.Get(0, "chose_test"), "n/a");
  EXPECT_EQ(table.Get(0, "response_time"), "n/a");
  EXPECT_EQ(table.Get(0, "onset"), "12.5");
  EXPECT_EQ(table.Get(0, "run"), "2");
  EXPECT_EQ(table.Get(0, "test_hash"), t.test.ContentHash());
  EXPECT_EQ(table.Get(0, "test_contrast"), "n/a");
}

TEST(DataLogTest, ParseRejectsTornAndRaggedLines) {
  EXPECT_FALSE(ParseLog("a\tb\n1\t2").table.has_value());
  const LogRead ragged = ParseLog("a\tb\n1\t2\n3\n");
  EXPECT_FALSE(ragged.table.has_value());
  EXPECT_NE(ragged.error.find("line 3"), std::string::npos);
  EXPECT_TRUE(ParseLog("a\tb\n").table.has_value());
}

TEST(DataLogTest, BidsNames) {
  const SessionPaths p = MakeSessionPaths("data", "sim01", 2, "roughness2afc");
  EXPECT_EQ(
      p.log_tsv,
      "data/sub-sim01/ses-2/beh/sub-sim01_ses-2_task-roughness2afc_beh.tsv");
  EXPECT_EQ(
      p.sidecar_json,
      "data/sub-sim01/ses-2/beh/sub-sim01_ses-2_task-roughness2afc_beh.json");
  EXPECT_EQ(p.session_json,
            "data/sub-sim01/ses-2/beh/"
            "sub-sim01_ses-2_task-roughness2afc_session.json");
}

}  // namespace
}  // namespace relief::protocols
