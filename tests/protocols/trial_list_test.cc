#include "relief/protocols/trial_list.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "protocols/internal/sha256.h"
#include "tests/protocols/test_util.h"

// SHA-256 prefix of FormatTrialList(SmallConstantProtocol(), seed 2024).
#define GOLDEN_SMALL_LIST "cdd8941842dc08a1"

namespace relief::protocols {
namespace {

using stimuli::Mode;

Protocol Load(const std::string& text) {
  LoadResult r = ParseProtocol(text, "/tmp/p.toml");
  EXPECT_TRUE(r.ok());
  for (const Diagnostic& d : r.diagnostics) ADD_FAILURE() << d.ToString();
  return r.ok() ? *r.protocol : Protocol{};
}

Protocol Example(const std::string& name) {
  LoadResult r = LoadProtocol(testing::ExamplesDir() + "/" + name);
  EXPECT_TRUE(r.ok()) << name;
  return *r.protocol;
}

TEST(TrialListTest, SameSeedSameBytesOtherSeedOtherOrder) {
  const Protocol p = Example("roughness-2afc.toml");
  const std::string a = FormatTrialList(GenerateTrialList(p, 77), p);
  const std::string b = FormatTrialList(GenerateTrialList(p, 77), p);
  const std::string c = FormatTrialList(GenerateTrialList(p, 78), p);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(TrialListTest, GoldenListIsStableAcrossBuilds) {
  // The generator must not change: saved sessions are resumed on their
  // lists, and published seeds must give the published orders. If this
  // fails, the generator changed.
  const Protocol p = Load(testing::SmallConstantProtocol());
  const std::string text = FormatTrialList(GenerateTrialList(p, 2024), p);
  EXPECT_EQ(internal::Sha256Hex(text).substr(0, 16), GOLDEN_SMALL_LIST);
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "slot\tblock\tpractice\tcondition\tstaircase\ts\ttheta_deg\t"
            "phi_deg\tobject\ttexture\ttest_mode\treference_mode\ttest_side\t"
            "test_offset_x\ttest_offset_y\treference_offset_x\t"
            "reference_offset_y");
}

TEST(TrialListTest, ConditionsAreNumberedInTheDocumentedOrder) {
  const Protocol p = Example("roughness-2afc.toml");
  const std::vector<Condition> c = Conditions(p);
  ASSERT_EQ(c.size(), 24u);  // 4 theta x 6 s
  EXPECT_EQ(c[0].index, 1);
  EXPECT_EQ(c[0].theta_deg, 20);
  EXPECT_EQ(c[0].s, 0.0);
  EXPECT_EQ(c[1].theta_deg, 20);
  EXPECT_EQ(c[1].s, 0.01);  // s varies fastest
  EXPECT_EQ(c[6].theta_deg, 40);
  EXPECT_EQ(c[23].theta_deg, 75);
  EXPECT_EQ(c[23].s, 0.16);
  EXPECT_EQ(c[5].test_mode, Mode::k25D);
  EXPECT_EQ(c[5].reference_mode, Mode::kDiffuse);
}

TEST(TrialListTest, PairedConditionsPairEveryTwoModesOnce) {
  const Protocol p = Example("modes-paired.toml");
  const std::vector<Condition> c = Conditions(p);
  ASSERT_EQ(c.size(), 12u);  // 6 pairs x 2 theta
  EXPECT_EQ(c[0].test_mode, Mode::kWarp);
  EXPECT_EQ(c[0].reference_mode, Mode::kDiffuse);
  EXPECT_FALSE(c[0].s.has_value());  // no 2.5d item in this pair
  EXPECT_EQ(c[11].test_mode, Mode::kBlackshot);
  EXPECT_EQ(c[11].reference_mode, Mode::k25D);
  EXPECT_EQ(c[11].s, 0.09);
  std::set<std::pair<Mode, Mode>> pairs;
  for (const Condition& x : c) pairs.insert({x.test_mode, x.reference_mode});
  EXPECT_EQ(pairs.size(), 6u);
}

TEST(TrialListTest, PairsWithout25dAreNotCrossedWithS) {
  LoadResult r = ParseProtocol(R"(
[experiment]
task = "p"
seed = 1
[design]
type = "paired"
repetitions = 1
[paired]
modes = ["physical", "2.5d", "diffuse"]
[factors]
s = [0.05, 0.1]
theta_deg = 30
object = "plane"
texture = "builtin:gaussian"
)",
                               "/tmp/p.toml");
  ASSERT_TRUE(r.ok());
  const std::vector<Condition> c = Conditions(*r.protocol);
  // physical-2.5d x 2 s, physical-diffuse once, 2.5d-diffuse x 2 s.
  ASSERT_EQ(c.size(), 5u);
  EXPECT_EQ(c[2].test_mode, Mode::kPhysical);
  EXPECT_EQ(c[2].reference_mode, Mode::kDiffuse);
  EXPECT_FALSE(c[2].s.has_value());
  EXPECT_EQ(c[4].s, 0.1);
}

TEST(TrialListTest, EveryConditionGetsItsRepetitionsBalancedOverSides) {
  for (const char* name : {"roughness-2afc.toml", "modes-paired.toml"}) {
    SCOPED_TRACE(name);
    const Protocol p = Example(name);
    const TrialList list = GenerateTrialList(p, 5);
    std::map<int, int> count, left;
    std::map<std::pair<int, int>, int> per_block;
    int practice = 0;
    for (size_t i = 0; i < list.trials.size(); ++i) {
      const PlannedTrial& t = list.trials[i];
      EXPECT_EQ(t.slot, static_cast<int>(i) + 1);
      if (t.practice) {
        EXPECT_EQ(t.block, 0);
        EXPECT_EQ(static_cast<int>(i), practice) << "practice comes first";
        ++practice;
        continue;
      }
      ++count[t.condition];
      left[t.condition] += t.test_interval == 0;
      ++per_block[{t.block, t.condition}];
    }
    EXPECT_EQ(practice, p.practice.trials);
    EXPECT_EQ(count.size(), Conditions(p).size());
    for (const auto& [condition, n] : count) {
      EXPECT_EQ(n, p.repetitions);
      EXPECT_LE(std::abs(2 * left[condition] - n), n % 2) << condition;
    }
    for (const auto& [key, n] : per_block) {
      EXPECT_EQ(n, p.repetitions / p.blocks);
    }
  }
}

TEST(TrialListTest, OffsetsDifferBetweenIntervalsAndStayInRange) {
  const Protocol p = Example("roughness-2afc.toml");
  const TrialList list = GenerateTrialList(p, 9);
  std::set<std::pair<int, int>> distinct;
  for (const PlannedTrial& t : list.trials) {
    EXPECT_NE(t.test_offset, t.reference_offset);
    for (int v : {t.test_offset.x, t.test_offset.y, t.reference_offset.x,
                  t.reference_offset.y}) {
      EXPECT_GE(v, 0);
      EXPECT_LT(v, p.stimulus.offset_range);
    }
    distinct.insert({t.test_offset.x, t.test_offset.y});
  }
  EXPECT_GT(distinct.size(), list.trials.size() * 9 / 10);
}

TEST(TrialListTest, StaircaseSlotsAreInterleavedPerTrack) {
  const Protocol p = Example("staircase-theta.toml");
  const std::vector<Track> tracks = Tracks(p);
  ASSERT_EQ(tracks.size(), 8u);  // 4 theta x 2 starts
  EXPECT_EQ(tracks[0].id, "sc01");
  EXPECT_EQ(tracks[0].condition, 1);
  EXPECT_EQ(tracks[0].start, 0.15);
  EXPECT_EQ(tracks[1].condition, 1);
  EXPECT_EQ(tracks[1].start, 0.02);
  EXPECT_EQ(tracks[7].id, "sc08");
  EXPECT_EQ(tracks[7].condition, 4);
  const TrialList list = GenerateTrialList(p, 3);
  std::map<int, int> count, first;
  for (const PlannedTrial& t : list.trials) {
    if (t.practice) {
      EXPECT_EQ(t.track, -1);
      EXPECT_EQ(t.s, 0.2);
      continue;
    }
    EXPECT_FALSE(t.s.has_value());
    ++count[t.track];
    first[t.track] += t.test_interval == 0;
  }
  for (const auto& [track, n] : count) {
    EXPECT_EQ(n, p.staircase.max_trials);
    EXPECT_EQ(2 * first[track], n);
  }
  // Interleaved: the first block is not one staircase after another.
  int changes = 0;
  for (size_t i = 5; i < 40; ++i) {
    changes += list.trials[i].track != list.trials[i - 1].track;
  }
  EXPECT_GT(changes, 20);
}

TEST(TrialListTest, ParsesBackAndRejectsTampering) {
  const Protocol p = Example("staircase-theta.toml");
  const TrialList list = GenerateTrialList(p, 3);
  const std::string text = FormatTrialList(list, p);
  const TrialListParse back = ParseTrialList(text, p, 3);
  ASSERT_TRUE(back.list.has_value()) << back.error;
  EXPECT_EQ(back.list->trials, list.trials);
  // Change the theta of the first staircase row.
  std::string bad = text;
  const size_t row = bad.find("\tsc");
  const size_t tab = bad.find('\t', bad.find('\t', row + 1) + 1);
  bad.replace(tab + 1, 2, "21");
  const TrialListParse rejected = ParseTrialList(bad, p, 3);
  EXPECT_FALSE(rejected.list.has_value());
  EXPECT_NE(rejected.error.find("factors differ"), std::string::npos)
      << rejected.error;
}

TEST(TrialListTest, SessionSeedsDependOnObserverAndSession) {
  EXPECT_EQ(SessionSeed(1, "sim01", 1), SessionSeed(1, "sim01", 1));
  EXPECT_NE(SessionSeed(1, "sim01", 1), SessionSeed(1, "sim02", 1));
  EXPECT_NE(SessionSeed(1, "sim01", 1), SessionSeed(1, "sim01", 2));
  EXPECT_NE(SessionSeed(1, "sim01", 1), SessionSeed(2, "sim01", 1));
}

}  // namespace
}  // namespace relief::protocols
