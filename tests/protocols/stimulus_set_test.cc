#include "relief/protocols/stimulus_set.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "relief/protocols/procedures.h"
#include "relief/protocols/session.h"
#include "tests/protocols/test_util.h"

namespace relief::protocols {
namespace {

using stimuli::Mode;

using testing::TempDir;

Protocol Load(const std::string& text,
              const std::string& path = "/tmp/p.toml") {
  LoadResult r = ParseProtocol(text, path);
  for (const Diagnostic& d : r.diagnostics) ADD_FAILURE() << d.ToString();
  return r.ok() ? *r.protocol : Protocol{};
}

std::vector<StimulusItem> Items(const Protocol& p,
                                const StimulusSetOptions& o = {}) {
  Result<std::vector<StimulusItem>> items = ProtocolStimuli(p, o);
  EXPECT_TRUE(items.ok()) << items.status().message();
  return items.ok() ? std::move(items).value() : std::vector<StimulusItem>{};
}

TEST(StimulusSetTest, ConstantDesignConditionsAtOffsetZero) {
  // 3 s x 2 theta; 2.5d against diffuse; practice draws from factors.s.
  const Protocol p = Load(testing::SmallConstantProtocol());
  const std::vector<StimulusItem> items = Items(p);
  // Each theta: three 2.5d tests and one diffuse reference.
  ASSERT_EQ(items.size(), 8u);
  std::set<std::string> hashes;
  for (size_t i = 0; i < items.size(); ++i) {
    const StimulusItem& it = items[i];
    hashes.insert(it.hash);
    EXPECT_EQ(it.hash, it.spec.ContentHash());
    EXPECT_EQ(it.spec.offset_x, 0);
    EXPECT_EQ(it.spec.offset_y, 0);
    EXPECT_TRUE(it.slots.empty());
    EXPECT_EQ(it.spec.width_px, 512);
  }
  EXPECT_EQ(hashes.size(), items.size());
  // Order: condition 1 (s 0, theta 30) test, its reference, then condition
  // 2's test (the reference is shared)...
  EXPECT_EQ(items[0].spec.mode, Mode::k25D);
  EXPECT_EQ(items[0].spec.s, 0.0);
  EXPECT_EQ(items[0].spec.theta_deg, 30);
  EXPECT_EQ(items[1].spec.mode, Mode::kDiffuse);
  EXPECT_EQ(items[1].conditions, (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(items[1].roles,
            (std::vector<std::string>{"reference", "practice_reference"}));
  EXPECT_EQ(items[2].spec.s, 0.05);
  EXPECT_EQ(items[2].roles,
            (std::vector<std::string>{"test", "practice_test"}));
  EXPECT_EQ(items[2].conditions, (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(items[5].spec.mode, Mode::kDiffuse);
  EXPECT_EQ(items[5].spec.theta_deg, 60);
  // Diffuse ignores s: it is 0 in its spec.
  EXPECT_EQ(items[1].spec.s, 0.0);
}

TEST(StimulusSetTest, SessionPolicyIsExactlyTheSessionsIntervals) {
  TempDir dir;
  const Protocol p = Load(testing::SmallConstantProtocol());
  StimulusSetOptions o;
  o.observer = "p07";
  o.session = 3;
  const std::vector<StimulusItem> items = Items(p, o);
  std::map<std::string, const StimulusItem*> by_hash;
  for (const StimulusItem& it : items) by_hash[it.hash] = &it;
  // Run the session engine on the same observer and session.
  SessionOptions so;
  so.data_dir = dir.path();
  so.observer = "p07";
  so.session = 3;
  SessionOpen open = Session::Open(p, so);
  ASSERT_TRUE(open.session) << open.error;
  std::set<std::string> shown;
  for (Event e = open.session->Next(); e.kind != EventKind::kFinished;
       e = open.session->Next()) {
    if (e.kind != EventKind::kTrial) continue;
    for (int i = 0; i < 2; ++i) {
      const StimulusSpec& spec = e.trial->Interval(i);
      const std::string hash = spec.ContentHash();
      shown.insert(hash);
      ASSERT_TRUE(by_hash.count(hash)) << "slot " << e.trial->slot;
      const StimulusItem& item = *by_hash[hash];
      EXPECT_NE(std::find(item.slots.begin(), item.slots.end(), e.trial->slot),
                item.slots.end());
      EXPECT_EQ(item.spec.texture_file, spec.texture_file);
    }
    Response r;
    r.key = e.trial->keys[0];
    ASSERT_EQ(open.session->Record(r), "");
  }
  EXPECT_EQ(shown.size(), items.size());
  // Another session, other offsets.
  o.session = 4;
  const std::vector<StimulusItem> other = Items(p, o);
  int common = 0;
  for (const StimulusItem& it : other) common += by_hash.count(it.hash);
  EXPECT_LT(common, 3);
}

TEST(StimulusSetTest, StaircaseTestsAtTheLevelsKnownBeforeAnyResponse) {
  const Protocol p = Load(testing::SmallStaircaseProtocol());
  // Up/down: the starts; practice: practice.s (the starts by default).
  EXPECT_EQ(StaircaseCandidateLevels(p, {}), (std::vector<double>{0.05, 0.2}));
  EXPECT_EQ(StaircaseCandidateLevels(p, {0.1, 0.05, 2.0}),
            (std::vector<double>{0.05, 0.1, 0.2, 1.0}));
  const std::vector<StimulusItem> items = Items(p);
  // Two theta: tests at 0.05 and 0.2, one reference each.
  ASSERT_EQ(items.size(), 6u);
  StimulusSetOptions o;
  o.staircase_levels = {0.1};
  EXPECT_EQ(Items(p, o).size(), 8u);

  // QUEST placed at the mean: its first level; at the mode: every grid point.
  std::string quest = testing::SmallStaircaseProtocol();
  const size_t a = quest.find("method = \"updown\"");
  quest.replace(a, 17, "method = \"quest\"");
  const size_t b = quest.find("[staircase.updown]");
  const size_t c = quest.find("[factors]");
  quest.replace(b, c - b,
                "[staircase.quest]\nplacement = \"mean\"\ngrid_points = 11\n");
  quest.replace(quest.find("min_trials = 4\n"), 15, "");
  Protocol q = Load(quest);
  const std::vector<double> mean_levels = StaircaseCandidateLevels(q, {});
  ASSERT_EQ(mean_levels.size(), 2u);
  for (double start : q.staircase.start) {
    const double first = *MakeProcedure(q, start)->Next();
    EXPECT_NE(std::find(mean_levels.begin(), mean_levels.end(), first),
              mean_levels.end());
  }
  q.staircase.placement = QuestPlacement::kMode;
  const std::vector<double> mode_levels = StaircaseCandidateLevels(q, {});
  EXPECT_EQ(mode_levels.size(), 11u);
  // Paired and constant designs have none.
  EXPECT_TRUE(
      StaircaseCandidateLevels(Load(testing::SmallConstantProtocol()), {})
          .empty());
}

TEST(StimulusSetTest, CollectorSharesIdenticalImages) {
  StimulusCollector c;
  StimulusSpec s;
  s.mode = Mode::kWarp;
  s.texture = "builtin:plaster";
  s.object = "plane";
  s.theta_deg = 10;
  c.Add(s, 2, "test", 0);
  s.theta_deg = 80;  // warp ignores the light
  c.Add(s, 1, "reference", 7);
  s.mode = Mode::kDiffuse;
  c.Add(s, 3, "", 0);
  const std::vector<StimulusItem> items = c.Take();
  ASSERT_EQ(items.size(), 2u);
  EXPECT_EQ(items[0].conditions, (std::vector<int>{1, 2}));
  EXPECT_EQ(items[0].roles, (std::vector<std::string>{"test", "reference"}));
  EXPECT_EQ(items[0].slots, (std::vector<int>{7}));
  EXPECT_EQ(items[0].spec.theta_deg, 10);  // the first use places it
  EXPECT_TRUE(items[1].roles.empty());
  EXPECT_EQ(c.size(), 0u);
}

TEST(StimulusSetTest, ShardsPartitionTheSet) {
  const Protocol p = Load(testing::SmallConstantProtocol());
  StimulusSetOptions o;
  o.observer = "sim01";
  const std::vector<StimulusItem> items = Items(p, o);
  ASSERT_GT(items.size(), 20u);
  for (int n : {1, 2, 3, 7}) {
    std::vector<int> count(static_cast<size_t>(n), 0);
    for (const StimulusItem& it : items) {
      int in = 0;
      for (int i = 1; i <= n; ++i) {
        if (Shard{i, n}.Contains(it.hash)) {
          ++in;
          ++count[static_cast<size_t>(i - 1)];
        }
      }
      EXPECT_EQ(in, 1);
    }
    if (n <= 3) {
      for (int k : count) EXPECT_GT(k, 0);
    }
  }
}

TEST(StimulusSetTest, ParsesShardsAndRejectsTheRest) {
  const Result<Shard> s = ParseShard("2/3");
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->index, 2);
  EXPECT_EQ(s->count, 3);
  EXPECT_TRUE(ParseShard("1/1")->whole());
  for (const char* bad : {"0/3", "4/3", "1/0", "-1/3", "a/b", "1/", "/3", "3",
                          "1/3/4", " 1/3", "1/100001"}) {
    const Result<Shard> r = ParseShard(bad);
    EXPECT_FALSE(r.ok()) << bad;
    const std::string why = r.status().message();
    EXPECT_NE(why.find(std::string("'") + bad + "'"), std::string::npos) << why;
  }
}

TEST(StimulusSetTest, OptionsAreChecked) {
  const Protocol p = Load(testing::SmallConstantProtocol());
  StimulusSetOptions o;
  o.observer = "no-dashes";
  Result<std::vector<StimulusItem>> items = ProtocolStimuli(p, o);
  ASSERT_FALSE(items.ok());
  EXPECT_EQ(items.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(items.status().message().find("--observer"), std::string::npos);
  o.observer = "sim01";
  o.session = 0;
  items = ProtocolStimuli(p, o);
  ASSERT_FALSE(items.ok());
  EXPECT_EQ(items.status().code(), StatusCode::kInvalidInput);
  o.session = 1;
  o.staircase_levels = {1.5};
  items = ProtocolStimuli(p, o);
  ASSERT_FALSE(items.ok());
  EXPECT_EQ(items.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(items.status().message().find("--levels"), std::string::npos);
}

}  // namespace
}  // namespace relief::protocols
