#include "relief/protocols/dataset.h"

#include <gtest/gtest.h>
#include <sys/file.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <latch>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "relief/base/text.h"
#include "relief/protocols/session.h"
#include "relief/protocols/simulate.h"
#include "tests/protocols/test_util.h"

namespace relief::protocols {
namespace {

namespace fs = std::filesystem;
using testing::ReadFile;
using testing::TempDir;
using testing::WriteFile;

Protocol Load(const std::string& text,
              const std::string& path = "/tmp/small.toml") {
  LoadResult r = ParseProtocol(text, path);
  for (const Diagnostic& d : r.diagnostics) ADD_FAILURE() << d.ToString();
  return r.ok() ? *r.protocol : Protocol{};
}

// Opens (and leaves unfinished) a new session of `observer`; "" or the
// error.
std::string OpenSession(const Protocol& p, const std::string& data,
                        const std::string& observer,
                        const std::string& model = "",
                        const std::string& command = "relief run x") {
  SessionOptions o;
  o.data_dir = data;
  o.observer = observer;
  o.observer_model = model;
  o.software_version = "9.8.7";
  o.command_line = command;
  SessionOpen open = Session::Open(p, o);
  return open.session ? "" : open.error;
}

nlohmann::ordered_json ReadJson(const std::string& path) {
  return nlohmann::ordered_json::parse(ReadFile(path));
}

// participants.tsv as rows of fields (header first).
std::vector<std::vector<std::string>> ReadTsv(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  for (const std::string& line : Split(ReadFile(path), '\n')) {
    if (!line.empty()) rows.push_back(Split(line, '\t'));
  }
  return rows;
}

TEST(DatasetTest, ANewSessionMakesTheDatasetFiles) {
  TempDir dir;
  const Protocol p = Load(testing::SmallConstantProtocol());
  ASSERT_EQ(OpenSession(p, dir.path(), "p01", "", "relief run small.toml"), "");

  const auto description = ReadJson(dir / "dataset_description.json");
  EXPECT_EQ(description["Name"], "Relief: task small");
  EXPECT_EQ(description["BIDSVersion"], kBidsVersion);
  EXPECT_EQ(description["DatasetType"], "raw");
  ASSERT_EQ(description["GeneratedBy"].size(), 1u);
  EXPECT_EQ(description["GeneratedBy"][0]["Name"], "Relief");
  EXPECT_EQ(description["GeneratedBy"][0]["Version"], "9.8.7");
  EXPECT_EQ(description["GeneratedBy"][0]["Description"],
            "Command line: relief run small.toml");

  const auto rows = ReadTsv(dir / "participants.tsv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0], ParticipantColumns());
  EXPECT_EQ(rows[1], (std::vector<std::string>{"sub-p01", "person", "n/a"}));
  const auto dictionary = ReadJson(dir / "participants.json");
  for (const std::string& column : ParticipantColumns()) {
    EXPECT_TRUE(dictionary.contains(column)) << column;
  }
  EXPECT_TRUE(dictionary["observer_type"]["Levels"].contains("simulated"));

  const std::string readme = ReadFile(dir / "README.md");
  EXPECT_NE(readme.find("# Relief: task small\n"), std::string::npos);
  EXPECT_NE(readme.find("- `task-small`: small.toml, constant design, "
                        "SHA-256 " +
                        p.sha256),
            std::string::npos)
      << readme;

  const std::vector<std::string> ignore =
      Split(ReadFile(dir / ".bidsignore"), '\n');
  for (const std::string& pattern : BidsIgnorePatterns()) {
    EXPECT_NE(std::find(ignore.begin(), ignore.end(), pattern), ignore.end())
        << pattern;
  }
  // The session's own non-BIDS files match a pattern.
  const SessionPaths paths = MakeSessionPaths(dir.path(), "p01", 1, "small");
  EXPECT_TRUE(fs::exists(paths.session_json));
  EXPECT_TRUE(paths.session_json.ends_with("_session.json"));
  EXPECT_TRUE(paths.trial_list_tsv.ends_with("_trials.tsv"));
}

TEST(DatasetTest, UpdatesAreIdempotentAndAddOneLinePerProtocolAndCommand) {
  TempDir dir;
  const Protocol p = Load(testing::SmallConstantProtocol());
  ASSERT_EQ(OpenSession(p, dir.path(), "p01"), "");
  const std::vector<std::string> files = {
      "dataset_description.json", "participants.tsv", "participants.json",
      "README.md", ".bidsignore"};
  std::vector<std::string> before;
  for (const std::string& f : files) before.push_back(ReadFile(dir / f));
  DatasetUpdate same;
  same.data_dir = dir.path();
  same.software_version = "9.8.7";
  same.command_line = "relief run x";
  ASSERT_TRUE(UpdateDataset(p, same).ok());
  for (size_t i = 0; i < files.size(); ++i) {
    EXPECT_EQ(ReadFile(dir / files[i]), before[i]) << files[i];
  }

  // A second observer with another command and another protocol.
  const Protocol stairs =
      Load(testing::SmallStaircaseProtocol(), "/tmp/stairs.toml");
  ASSERT_EQ(OpenSession(stairs, dir.path(), "sim02", "psychometric:alpha=0.1",
                        "relief simulate stairs.toml"),
            "");
  const auto description = ReadJson(dir / "dataset_description.json");
  EXPECT_EQ(description["Name"], "Relief: task small");  // the first stays
  ASSERT_EQ(description["GeneratedBy"].size(), 2u);
  EXPECT_EQ(description["GeneratedBy"][1]["Description"],
            "Command line: relief simulate stairs.toml");
  const auto rows = ReadTsv(dir / "participants.tsv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[2], (std::vector<std::string>{"sub-sim02", "simulated",
                                               "psychometric:alpha=0.1"}));
  const std::string readme = ReadFile(dir / "README.md");
  EXPECT_NE(readme.find("SHA-256 " + p.sha256), std::string::npos);
  EXPECT_NE(readme.find("- `task-stairs`: stairs.toml, staircase design, "
                        "SHA-256 " +
                        stairs.sha256),
            std::string::npos);
  // Each protocol once, however many sessions it ran.
  ASSERT_EQ(OpenSession(stairs, dir.path(), "sim02", "psychometric:alpha=0.1",
                        "relief simulate stairs.toml"),
            "");
  const std::string again = ReadFile(dir / "README.md");
  EXPECT_EQ(again, readme);
  EXPECT_EQ(ReadTsv(dir / "participants.tsv").size(), 3u);
}

TEST(DatasetTest, KeepsWhatAPersonWroteAndAddsOnlyWhatIsMissing) {
  TempDir dir;
  WriteFile(dir / "dataset_description.json",
            R"({"Name": "Roughness study", "BIDSVersion": "1.8.0",
                "Authors": ["A. Person"], "License": "CC0",
                "GeneratedBy": [{"Name": "hand"}]})");
  // Excel-style: a byte-order mark, CRLF, an extra column, a person's row.
  WriteFile(
      dir / "participants.tsv",
      "\xEF\xBB\xBFparticipant_id\tage\r\nsub-p01\t31\r\nsub-p09\t45\r\n");
  WriteFile(dir / "participants.json", R"({"age": {"Units": "year"}})");
  WriteFile(dir / "README", "Our study.\nDo not lose this line.");
  WriteFile(dir / ".bidsignore", "extra/\n*_trials.tsv");
  const Protocol p = Load(testing::SmallConstantProtocol());
  ASSERT_EQ(OpenSession(p, dir.path(), "p01"), "");

  const auto description = ReadJson(dir / "dataset_description.json");
  EXPECT_EQ(description["Name"], "Roughness study");
  EXPECT_EQ(description["BIDSVersion"], "1.8.0");
  EXPECT_EQ(description["Authors"][0], "A. Person");
  EXPECT_EQ(description["License"], "CC0");
  EXPECT_EQ(description["DatasetType"], "raw");
  ASSERT_EQ(description["GeneratedBy"].size(), 2u);
  EXPECT_EQ(description["GeneratedBy"][0]["Name"], "hand");
  EXPECT_EQ(description["GeneratedBy"][1]["Name"], "Relief");

  const auto rows = ReadTsv(dir / "participants.tsv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0],
            (std::vector<std::string>{"participant_id", "age", "observer_type",
                                      "observer_model"}));
  EXPECT_EQ(rows[1],
            (std::vector<std::string>{"sub-p01", "31", "person", "n/a"}));
  // A row without a folder is kept as the person wrote it.
  EXPECT_EQ(rows[2], (std::vector<std::string>{"sub-p09", "45", "n/a", "n/a"}));

  const auto dictionary = ReadJson(dir / "participants.json");
  EXPECT_EQ(dictionary["age"]["Units"], "year");
  EXPECT_TRUE(dictionary.contains("observer_model"));

  const std::string readme = ReadFile(dir / "README");
  EXPECT_EQ(readme.rfind("Our study.\nDo not lose this line.\n", 0), 0u)
      << readme;
  EXPECT_NE(readme.find("## Protocols\n\n- `task-small`"), std::string::npos)
      << readme;
  EXPECT_FALSE(fs::exists(dir / "README.md"));  // the README stays the one

  EXPECT_EQ(ReadFile(dir / ".bidsignore"),
            "extra/\n*_trials.tsv\n*_session.json\n*_frames.tsv\n");
}

TEST(DatasetTest, MalformedDatasetFilesAreRefusedBeforeASessionIsWritten) {
  const Protocol p = Load(testing::SmallConstantProtocol());
  struct Case {
    std::string file, text, message;
  };
  const std::vector<Case> cases = {
      {"dataset_description.json", "{\"Name\": \"x\",\n \"BIDSVersion\"}",
       "dataset_description.json: not valid JSON: parse error at line 2"},
      {"dataset_description.json", "[1, 2]",
       "dataset_description.json: not a JSON object"},
      {"dataset_description.json", R"({"GeneratedBy": {"Name": "x"}})",
       "dataset_description.json: GeneratedBy must be an array of objects"},
      {"dataset_description.json", R"({"Name": 7})",
       "dataset_description.json: Name must be a string"},
      {"participants.json", "{", "participants.json: not valid JSON"},
      {"participants.tsv", "participant_id\tage\nsub-a\t1\nsub-b\n",
       "participants.tsv: line 3 has 1 fields, the header 2"},
      {"participants.tsv", "subject\tage\n",
       "participants.tsv: line 1: the header has no participant_id column"},
      {"participants.tsv", "\n\n", "participants.tsv: empty (no header row)"},
  };
  for (const Case& c : cases) {
    TempDir dir;
    WriteFile(dir / c.file, c.text);
    const std::string error = OpenSession(p, dir.path(), "p01");
    EXPECT_NE(error.find(dir / c.message), std::string::npos)
        << c.file << ": " << error;
    EXPECT_FALSE(fs::exists(dir / "sub-p01")) << c.file;
    EXPECT_EQ(ReadFile(dir / c.file), c.text);  // untouched
    EXPECT_EQ(CheckDatasetFiles(dir.path()).code(), StatusCode::kInvalidInput);
  }
  TempDir empty;
  EXPECT_TRUE(CheckDatasetFiles(empty.path()).ok());
  EXPECT_TRUE(CheckDatasetFiles(empty / "not-there").ok());
}

TEST(DatasetTest, RowsLostInACrashComeBackFromTheSessionsOnDisk) {
  TempDir dir;
  const Protocol p = Load(testing::SmallConstantProtocol());
  ASSERT_EQ(OpenSession(p, dir.path(), "p01"), "");
  ASSERT_EQ(OpenSession(p, dir.path(), "sim07", "contrast:noise=0.1"), "");
  // A folder that is not a subject yet (no session file) gets no row.
  fs::create_directories(dir / "sub-x9/ses-1/beh");
  WriteFile(dir / "participants.tsv", "participant_id\n");
  // A writer killed while replacing it left its temporary.
  WriteFile(dir / ".participants.tsv.2147483647.0.tmp", "partial");
  DatasetUpdate update;
  update.data_dir = dir.path();
  ASSERT_TRUE(UpdateDataset(p, update).ok());
  const auto rows = ReadTsv(dir / "participants.tsv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1], (std::vector<std::string>{"sub-p01", "person", "n/a"}));
  EXPECT_EQ(rows[2], (std::vector<std::string>{"sub-sim07", "simulated",
                                               "contrast:noise=0.1"}));
  EXPECT_FALSE(fs::exists(dir / ".participants.tsv.2147483647.0.tmp"));
  // No command line: GeneratedBy names the version only.
  const auto by = ReadJson(dir / "dataset_description.json")["GeneratedBy"];
  ASSERT_EQ(by.size(), 2u);
  EXPECT_EQ(by[1], (nlohmann::ordered_json{{"Name", "Relief"},
                                           {"Version", "unknown"}}));
}

TEST(DatasetTest, ConcurrentObserversLoseNoParticipantRow) {
  // Each thread opens its own descriptor of the lock file, so the flock
  // excludes them as it excludes processes.
  TempDir dir;
  const Protocol p = Load(testing::SmallConstantProtocol());
  constexpr int kObservers = 16;
  std::latch start(kObservers);
  std::vector<std::string> errors(kObservers);
  std::vector<std::thread> threads;
  for (int i = 0; i < kObservers; ++i) {
    threads.emplace_back([&, i] {
      start.arrive_and_wait();
      // snprintf: GCC 12 warns falsely (-Wrestrict) on "c" + to_string(i).
      char id[16];
      std::snprintf(id, sizeof id, "c%d", i);
      errors[static_cast<size_t>(i)] = OpenSession(
          p, dir.path(), id, "", std::string("relief run --observer ") + id);
    });
  }
  for (std::thread& t : threads) t.join();
  for (const std::string& e : errors) EXPECT_EQ(e, "");
  const auto rows = ReadTsv(dir / "participants.tsv");
  ASSERT_EQ(rows.size(), kObservers + 1u);
  std::set<std::string> ids;
  for (size_t r = 1; r < rows.size(); ++r) ids.insert(rows[r][0]);
  EXPECT_EQ(ids.size(), static_cast<size_t>(kObservers));
  EXPECT_EQ(ReadJson(dir / "dataset_description.json")["GeneratedBy"].size(),
            static_cast<size_t>(kObservers));
}

TEST(DatasetTest, AHeldLockIsWaitedForThenReported) {
  TempDir dir;
  const Protocol p = Load(testing::SmallConstantProtocol());
  DatasetUpdate update;
  update.data_dir = dir.path();
  ASSERT_TRUE(UpdateDataset(p, update).ok());
  std::latch locked(1), release(1);
  std::thread holder([&] {
    // Another writer: the same lock, on its own descriptor.
    const std::string lock = dir / kDatasetLockName;
    std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(lock.c_str(), "r"),
                                            &std::fclose);
    ASSERT_TRUE(f);
    ASSERT_EQ(flock(fileno(f.get()), LOCK_EX), 0);
    locked.count_down();
    release.wait();
  });
  locked.wait();
  update.lock_wait_ms = 50;
  const Status held = UpdateDataset(p, update);
  release.count_down();
  holder.join();
  EXPECT_EQ(held.code(), StatusCode::kIoError);
  EXPECT_NE(held.message().find(kDatasetLockName), std::string::npos)
      << held.message();
  EXPECT_TRUE(UpdateDataset(p, update).ok());  // released
}

}  // namespace
}  // namespace relief::protocols
