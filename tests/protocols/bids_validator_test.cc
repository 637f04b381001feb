// The official BIDS validator (npm bids-validator, installed by
// scripts/setup.sh in build/tools) on datasets written by `relief simulate`
// and the session engine: every design, a resumed session, two sessions of
// one observer, observers writing at once, two protocols in one dataset.
// Each must have 0 errors; the warnings are printed.
//
// Without the validator the tests fail (run scripts/setup.sh), unless
// RELIEF_SKIP_BIDS_VALIDATOR=1 (local development) makes them skip.
// RELIEF_BIDS_VALIDATOR may name another validator script.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <latch>
#include <nlohmann/json.hpp>
#include <thread>

#include "relief/protocols/simulate.h"
#include "tests/protocols/test_util.h"
#include "tests/stimuli/process.h"

namespace relief::protocols {
namespace {

namespace fs = std::filesystem;
using ::relief::testing::ProcessResult;
using ::relief::testing::ReliefBinary;
using ::relief::testing::RunProcess;
using testing::ExamplesDir;
using testing::ReadFile;
using testing::TempDir;

const std::string kRelief = ReliefBinary();
const char* const kModel =
    "psychometric:family=weibull,kappa=0.05,k=1,beta=3,lapse=0.02,seed=7";

std::string ValidatorPath() {
  if (const char* env = std::getenv("RELIEF_BIDS_VALIDATOR")) return env;
  return std::string(RELIEF_SOURCE_DIR) +
         "/build/tools/node_modules/bids-validator/bin/bids-validator";
}

class BidsValidatorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* skip = std::getenv("RELIEF_SKIP_BIDS_VALIDATOR");
    const bool may_skip = skip && std::string(skip) == "1";
    // Asked once per process: node takes a moment to start.
    static const std::string missing = [this] {
      if (!fs::exists(ValidatorPath())) {
        return "the BIDS validator is not installed at " + ValidatorPath() +
               " (scripts/setup.sh installs it)";
      }
      const ProcessResult v =
          RunProcess({"node", ValidatorPath(), "--version"}, scratch_.path());
      if (v.status != 0) {
        return "node " + ValidatorPath() + " --version failed (status " +
               std::to_string(v.status) + "): " + v.err;
      }
      Version() = v.out;
      if (!Version().empty() && Version().back() == '\n') Version().pop_back();
      return std::string();
    }();
    if (missing.empty()) return;
    if (may_skip) GTEST_SKIP() << missing << "; RELIEF_SKIP_BIDS_VALIDATOR=1";
    FAIL() << missing
           << "; set RELIEF_SKIP_BIDS_VALIDATOR=1 to skip these tests locally";
  }

  static std::string& Version() {
    static std::string version;
    return version;
  }

  // `text` written to the scratch folder as `name`; its path.
  std::string WriteProtocol(const std::string& name, const std::string& text) {
    testing::WriteFile(scratch_ / name, text);
    return scratch_ / name;
  }

  // relief simulate PROTOCOL --model kModel --data data ARGS...
  void Simulate(const std::string& protocol, const std::string& data,
                std::vector<std::string> args = {}) {
    std::vector<std::string> argv = {kRelief, "simulate", protocol, "--model",
                                     kModel,  "--data",   data,     "--quiet"};
    argv.insert(argv.end(), args.begin(), args.end());
    const ProcessResult e = RunProcess(argv, scratch_.path());
    ASSERT_EQ(e.status, 0) << e.err;
  }

  // Runs the validator on `data`; expects 0 errors and prints the summary.
  void ExpectValid(const std::string& name, const std::string& data) {
    const ProcessResult e =
        RunProcess({"node", ValidatorPath(), data, "--json"}, scratch_.path());
    nlohmann::json j = nlohmann::json::parse(e.out, nullptr, false);
    ASSERT_TRUE(j.is_object() && j.contains("issues"))
        << "bids-validator output is not its JSON report (status " << e.status
        << "): " << e.out.substr(0, 2000) << e.err.substr(0, 2000);
    const nlohmann::json& errors = j["issues"]["errors"];
    const nlohmann::json& warnings = j["issues"]["warnings"];
    std::string summary = "bids-validator " + Version() + " on " + name + ": " +
                          std::to_string(errors.size()) + " errors, " +
                          std::to_string(warnings.size()) + " warnings";
    auto describe = [](const nlohmann::json& issue) {
      std::string text = issue.value("key", "?");
      const nlohmann::json& files = issue["files"];
      if (files.is_array()) {
        int shown = 0;
        for (const nlohmann::json& f : files) {
          if (!f.is_object() || !f.contains("file") || !f["file"].is_object()) {
            continue;
          }
          text += (shown == 0 ? " (" : ", ") +
                  f["file"].value("relativePath", std::string("?"));
          if (++shown == 3) break;
        }
        if (shown > 0) {
          if (files.size() > 3) {
            text += ", ... " + std::to_string(files.size()) + " files";
          }
          text += ")";
        }
      }
      return text;
    };
    for (const nlohmann::json& w : warnings)
      summary += "\n  warning " + describe(w);
    for (const nlohmann::json& x : errors)
      summary += "\n  ERROR " + describe(x);
    std::cout << summary << "\n";
    EXPECT_EQ(errors.size(), 0u) << summary;
    EXPECT_EQ(e.status, 0) << summary;
    const nlohmann::json& s = j["summary"];
    ASSERT_TRUE(s.is_object()) << e.out.substr(0, 2000);
    EXPECT_GE(s["subjects"].size(), 1u);
    // The sessions' trial logs are what was validated (the other files are
    // ignored by .bidsignore, not missing).
    EXPECT_GE(s["totalFiles"].get<int>(), 6);
    EXPECT_EQ(s["dataTypes"], nlohmann::json::array({"beh"}));
  }

  TempDir scratch_;
  TempDir data_;
};

// The examples that run quickly (each trial is fsynced) and the test
// helpers' small protocols for the others: the validator judges names,
// sidecars and tables, not the number of trials.
TEST_F(BidsValidatorTest, ConstantDesign) {
  Simulate(ExamplesDir() + "/roughness-2afc.toml", data_.path());
  ExpectValid("constant (roughness-2afc.toml)", data_.path());
}

TEST_F(BidsValidatorTest, UpDownStaircase) {
  Simulate(WriteProtocol("stairs.toml", testing::SmallStaircaseProtocol()),
           data_.path());
  ExpectValid("up/down staircase (tests' stairs.toml)", data_.path());
}

TEST_F(BidsValidatorTest, QuestStaircaseAgainstThePhysicalReference) {
  Simulate(ExamplesDir() + "/quest-physical.toml", data_.path());
  ExpectValid("QUEST staircase (quest-physical.toml)", data_.path());
}

TEST_F(BidsValidatorTest, PairedDesign) {
  Simulate(ExamplesDir() + "/modes-paired.toml", data_.path(),
           {"--observers", "2"});
  ExpectValid("paired (modes-paired.toml, 2 observers)", data_.path());
}

TEST_F(BidsValidatorTest, ResumedSession) {
  // Stopped after 10 trials (as Esc + quit would), then resumed by the CLI.
  const std::string path =
      WriteProtocol("small.toml", testing::SmallConstantProtocol());
  const LoadResult loaded = LoadProtocol(path);
  ASSERT_TRUE(loaded.ok());
  SimulateOptions o;
  o.session.data_dir = data_.path();
  o.session.observer = "sim01";
  o.stop_after = 10;
  const SimulateSummary first =
      SimulateSession(*loaded.protocol, *ParseObserverModel(kModel).model, o);
  ASSERT_EQ(first.error, "");
  ASSERT_FALSE(first.completed);
  Simulate(path, data_.path(), {"--resume"});
  const std::string session = ReadFile(
      MakeSessionPaths(data_.path(), "sim01", 1, "small").session_json);
  EXPECT_NE(session.find("\"completed\""), std::string::npos);
  EXPECT_NE(session.find("\"run\": 2"), std::string::npos);
  ExpectValid("resumed session (tests' small.toml)", data_.path());
}

TEST_F(BidsValidatorTest, TwoSessionsOfOneObserver) {
  const std::string path =
      WriteProtocol("stairs.toml", testing::SmallStaircaseProtocol());
  Simulate(path, data_.path());
  Simulate(path, data_.path());
  EXPECT_TRUE(fs::exists(data_ / "sub-sim01/ses-2"));
  ExpectValid("two sessions of sim01 (tests' stairs.toml)", data_.path());
}

TEST_F(BidsValidatorTest, ObserversStartingAtOnce) {
  const LoadResult loaded = LoadProtocol(
      WriteProtocol("small.toml", testing::SmallConstantProtocol()));
  ASSERT_TRUE(loaded.ok());
  constexpr int kObservers = 6;
  std::latch start(kObservers);
  std::vector<std::string> errors(kObservers);
  std::vector<std::thread> threads;
  for (int i = 0; i < kObservers; ++i) {
    threads.emplace_back([&, i] {
      SimulateOptions o;
      o.session.data_dir = data_.path();
      o.session.observer = "c" + std::to_string(i + 1);
      o.session.software_version = "test";
      o.session.command_line =
          "relief simulate (observer c" + std::to_string(i + 1) + ")";
      o.observer_index = i + 1;
      start.arrive_and_wait();
      errors[static_cast<size_t>(i)] =
          SimulateSession(*loaded.protocol, *ParseObserverModel(kModel).model,
                          o)
              .error;
    });
  }
  for (std::thread& t : threads) t.join();
  for (const std::string& e : errors) EXPECT_EQ(e, "");
  ExpectValid("6 observers at once (tests' small.toml)", data_.path());
}

TEST_F(BidsValidatorTest, TwoProtocolsInOneDataset) {
  Simulate(WriteProtocol("small.toml", testing::SmallConstantProtocol()),
           data_.path(), {"--observers", "2"});
  Simulate(ExamplesDir() + "/quest-physical.toml", data_.path());
  ExpectValid("two protocols (tests' small.toml, quest-physical.toml)",
              data_.path());
}

TEST_F(BidsValidatorTest, TheValidatorSeesWhatTheIgnoreFileHides) {
  // The check can fail: without .bidsignore the session files are errors.
  Simulate(WriteProtocol("small.toml", testing::SmallConstantProtocol()),
           data_.path());
  fs::remove(data_ / ".bidsignore");
  const ProcessResult e = RunProcess(
      {"node", ValidatorPath(), data_.path(), "--json"}, scratch_.path());
  const nlohmann::json j = nlohmann::json::parse(e.out, nullptr, false);
  ASSERT_TRUE(j.is_object() && j.contains("issues")) << e.out.substr(0, 2000);
  EXPECT_NE(e.status, 0);
  bool not_included = false;
  for (const nlohmann::json& x : j["issues"]["errors"]) {
    not_included |= x.value("key", "") == "NOT_INCLUDED";
  }
  EXPECT_TRUE(not_included) << e.out.substr(0, 2000);
}

}  // namespace
}  // namespace relief::protocols
