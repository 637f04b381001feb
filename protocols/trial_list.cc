#include "relief/protocols/trial_list.h"

#include <cstdio>

#include "internal/random.h"
#include "relief/base/format.h"
#include "relief/base/text.h"

namespace relief::protocols {

using stimuli::Mode;

using ::relief::FormatNumber;

namespace {

// Independent random streams of one seed.
constexpr uint64_t kMainStream = 1;
constexpr uint64_t kPracticeStream = 2;

const char* const kListColumns[] = {"slot",
                                    "block",
                                    "practice",
                                    "condition",
                                    "staircase",
                                    "s",
                                    "theta_deg",
                                    "phi_deg",
                                    "object",
                                    "texture",
                                    "test_mode",
                                    "reference_mode",
                                    "test_side",
                                    "test_offset_x",
                                    "test_offset_y",
                                    "reference_offset_x",
                                    "reference_offset_y"};
constexpr size_t kListColumnCount =
    sizeof(kListColumns) / sizeof(kListColumns[0]);

std::string SideName(Layout layout, int interval) {
  if (layout == Layout::kSequential) return interval == 0 ? "first" : "second";
  return interval == 0 ? "left" : "right";
}

void DrawOffsets(internal::Rng& rng, int range, Offset* test,
                 Offset* reference) {
  const uint64_t n = static_cast<uint64_t>(range);
  test->x = static_cast<int>(rng.Below(n));
  test->y = static_cast<int>(rng.Below(n));
  do {
    reference->x = static_cast<int>(rng.Below(n));
    reference->y = static_cast<int>(rng.Below(n));
  } while (*reference == *test);
}

// R sides, half each, the odd one out drawn; shuffled.
std::vector<int> BalancedSides(int count, internal::Rng& rng) {
  std::vector<int> sides;
  sides.reserve(static_cast<size_t>(count));
  for (int i = 0; i < count / 2; ++i) {
    sides.push_back(0);
    sides.push_back(1);
  }
  if (count % 2 == 1) sides.push_back(static_cast<int>(rng.Below(2)));
  rng.Shuffle(sides);
  return sides;
}

bool PracticeUsesS(const Protocol& p) {
  if (p.design == DesignType::kStaircase) return true;
  return p.design == DesignType::kConstant && !p.factors.s.empty();
}

}  // namespace

std::vector<Condition> Conditions(const Protocol& p) {
  std::vector<std::pair<Mode, Mode>> pairs;
  if (p.design == DesignType::kPaired) {
    for (size_t i = 0; i < p.paired_modes.size(); ++i) {
      for (size_t j = i + 1; j < p.paired_modes.size(); ++j) {
        pairs.emplace_back(p.paired_modes[i], p.paired_modes[j]);
      }
    }
  } else {
    pairs.emplace_back(p.test_mode, p.reference_mode);
  }
  std::vector<std::optional<double>> s_levels;
  if (p.design == DesignType::kStaircase || p.factors.s.empty()) {
    s_levels.push_back(std::nullopt);
  } else {
    for (double s : p.factors.s) s_levels.emplace_back(s);
  }
  const std::vector<std::optional<double>> no_s = {std::nullopt};
  std::vector<Condition> out;
  for (const auto& [test, reference] : pairs) {
    // In paired designs s only matters to pairs with a 2.5d item.
    const bool has_2_5d = test == Mode::k25D || reference == Mode::k25D;
    const std::vector<std::optional<double>>& levels =
        (p.design == DesignType::kPaired && !has_2_5d) ? no_s : s_levels;
    for (const std::string& object : p.factors.object) {
      for (const std::string& texture : p.factors.texture) {
        for (double theta : p.factors.theta_deg) {
          for (double phi : p.factors.phi_deg) {
            for (const std::optional<double>& s : levels) {
              Condition c;
              c.index = static_cast<int>(out.size()) + 1;
              c.object = object;
              c.texture = texture;
              c.theta_deg = theta;
              c.phi_deg = phi;
              c.s = s;
              c.test_mode = test;
              c.reference_mode = reference;
              out.push_back(c);
            }
          }
        }
      }
    }
  }
  return out;
}

std::vector<Track> Tracks(const Protocol& p) {
  std::vector<Track> out;
  if (p.design != DesignType::kStaircase) return out;
  for (const Condition& c : Conditions(p)) {
    for (double start : p.staircase.start) {
      char id[32];
      std::snprintf(id, sizeof(id), "sc%02d", static_cast<int>(out.size()) + 1);
      out.push_back({id, c.index, start});
    }
  }
  return out;
}

uint64_t SessionSeed(uint64_t protocol_seed, std::string_view observer,
                     int session) {
  return internal::CombineKeys({protocol_seed, internal::Fnv1a64(observer),
                                static_cast<uint64_t>(session)});
}

TrialList GenerateTrialList(const Protocol& p, uint64_t seed) {
  const std::vector<Condition> conditions = Conditions(p);
  const std::vector<Track> tracks = Tracks(p);
  TrialList list;
  list.seed = seed;
  const int range = p.stimulus.offset_range;

  internal::Rng practice(internal::CombineKeys({seed, kPracticeStream}));
  for (int i = 0; i < p.practice.trials; ++i) {
    PlannedTrial t;
    t.block = 0;
    t.practice = true;
    const Condition& c = conditions[practice.Below(conditions.size())];
    t.condition = c.index;
    if (PracticeUsesS(p) && !p.practice.s.empty()) {
      t.s = p.practice.s[practice.Below(p.practice.s.size())];
    } else {
      t.s = c.s;
    }
    t.test_interval = static_cast<int>(practice.Below(2));
    DrawOffsets(practice, range, &t.test_offset, &t.reference_offset);
    list.trials.push_back(t);
  }

  internal::Rng rng(internal::CombineKeys({seed, kMainStream}));
  struct Unit {
    int condition;
    int track;
    std::optional<double> s;
    std::vector<int> sides;
  };
  std::vector<Unit> units;
  if (p.design == DesignType::kStaircase) {
    for (size_t i = 0; i < tracks.size(); ++i) {
      units.push_back({tracks[i].condition, static_cast<int>(i), std::nullopt,
                       BalancedSides(p.staircase.max_trials, rng)});
    }
  } else {
    for (const Condition& c : conditions) {
      units.push_back({c.index, -1, c.s, BalancedSides(p.repetitions, rng)});
    }
  }
  const int per_unit = p.design == DesignType::kStaircase
                           ? p.staircase.max_trials
                           : p.repetitions;
  const int per_block = per_unit / p.blocks;
  for (int block = 1; block <= p.blocks; ++block) {
    std::vector<PlannedTrial> items;
    for (const Unit& u : units) {
      for (int j = 0; j < per_block; ++j) {
        PlannedTrial t;
        t.block = block;
        t.condition = u.condition;
        t.track = u.track;
        t.s = u.s;
        t.test_interval =
            u.sides[static_cast<size_t>((block - 1) * per_block + j)];
        items.push_back(t);
      }
    }
    rng.Shuffle(items);
    for (PlannedTrial& t : items) {
      DrawOffsets(rng, range, &t.test_offset, &t.reference_offset);
      list.trials.push_back(t);
    }
  }
  for (size_t i = 0; i < list.trials.size(); ++i) {
    list.trials[i].slot = static_cast<int>(i) + 1;
  }
  return list;
}

std::string FormatTrialList(const TrialList& list, const Protocol& p) {
  const std::vector<Condition> conditions = Conditions(p);
  const std::vector<Track> tracks = Tracks(p);
  std::string out;
  for (size_t i = 0; i < kListColumnCount; ++i) {
    if (i > 0) out += '\t';
    out += kListColumns[i];
  }
  out += '\n';
  for (const PlannedTrial& t : list.trials) {
    const Condition& c = conditions[static_cast<size_t>(t.condition - 1)];
    const std::vector<std::string> fields = {
        std::to_string(t.slot),
        std::to_string(t.block),
        t.practice ? "1" : "0",
        std::to_string(t.condition),
        t.track >= 0 ? tracks[static_cast<size_t>(t.track)].id : "n/a",
        FormatNumber(t.s),
        FormatNumber(c.theta_deg),
        FormatNumber(c.phi_deg),
        ::relief::TsvField(c.object),
        ::relief::TsvField(c.texture),
        std::string(ModeName(c.test_mode)),
        std::string(ModeName(c.reference_mode)),
        SideName(p.layout, t.test_interval),
        std::to_string(t.test_offset.x),
        std::to_string(t.test_offset.y),
        std::to_string(t.reference_offset.x),
        std::to_string(t.reference_offset.y)};
    for (size_t i = 0; i < fields.size(); ++i) {
      if (i > 0) out += '\t';
      out += fields[i];
    }
    out += '\n';
  }
  return out;
}

TrialListParse ParseTrialList(std::string_view text, const Protocol& p,
                              uint64_t seed) {
  TrialListParse result;
  const std::vector<Condition> conditions = Conditions(p);
  const std::vector<Track> tracks = Tracks(p);
  std::vector<std::string> lines = ::relief::Split(text, '\n');
  if (!lines.empty() && lines.back().empty()) lines.pop_back();
  auto fail = [&result](size_t line, const std::string& what) {
    result.error = "line " + std::to_string(line) + ": " + what;
    return result;
  };
  if (lines.empty()) return fail(1, "empty trial list");
  {
    std::string header;
    for (size_t i = 0; i < kListColumnCount; ++i) {
      if (i > 0) header += '\t';
      header += kListColumns[i];
    }
    if (lines[0] != header) return fail(1, "unexpected header");
  }
  TrialList list;
  list.seed = seed;
  for (size_t n = 1; n < lines.size(); ++n) {
    const std::vector<std::string> f = ::relief::Split(lines[n], '\t');
    if (f.size() != kListColumnCount) {
      return fail(n + 1, "expected " + std::to_string(kListColumnCount) +
                             " fields, got " + std::to_string(f.size()));
    }
    PlannedTrial t;
    const auto slot = ::relief::ParseInteger(f[0]);
    const auto block = ::relief::ParseInteger(f[1]);
    const auto condition = ::relief::ParseInteger(f[3]);
    if (!slot || *slot != static_cast<long long>(n)) {
      return fail(n + 1, "slot should be " + std::to_string(n));
    }
    if (!block || *block < 0 || *block > p.blocks)
      return fail(n + 1, "bad block");
    if (f[2] != "0" && f[2] != "1") return fail(n + 1, "bad practice flag");
    if (!condition || *condition < 1 ||
        *condition > static_cast<long long>(conditions.size())) {
      return fail(n + 1, "bad condition");
    }
    t.slot = static_cast<int>(*slot);
    t.block = static_cast<int>(*block);
    t.practice = f[2] == "1";
    if (t.practice != (t.block == 0)) {
      return fail(n + 1, "practice trials are block 0 and only they");
    }
    t.condition = static_cast<int>(*condition);
    const Condition& c = conditions[static_cast<size_t>(t.condition - 1)];
    if (f[4] != "n/a") {
      for (size_t i = 0; i < tracks.size(); ++i) {
        if (tracks[i].id == f[4]) t.track = static_cast<int>(i);
      }
      if (t.track < 0 || t.practice ||
          tracks[static_cast<size_t>(t.track)].condition != t.condition) {
        return fail(n + 1,
                    "unknown staircase " + f[4] + " for condition " + f[3]);
      }
    } else if (p.design == DesignType::kStaircase && !t.practice) {
      return fail(n + 1, "staircase trial without a staircase");
    }
    if (f[5] != "n/a") {
      const auto s = ::relief::ParseDouble(f[5]);
      if (!s || *s < 0 || *s > 1) return fail(n + 1, "bad s");
      t.s = *s;
    }
    if (!t.practice && t.s != c.s)
      return fail(n + 1, "s differs from its condition");
    if (f[6] != FormatNumber(c.theta_deg) || f[7] != FormatNumber(c.phi_deg) ||
        f[8] != ::relief::TsvField(c.object) ||
        f[9] != ::relief::TsvField(c.texture) ||
        f[10] != ModeName(c.test_mode) || f[11] != ModeName(c.reference_mode)) {
      return fail(n + 1, "factors differ from condition " + f[3]);
    }
    if (f[12] == SideName(p.layout, 0)) {
      t.test_interval = 0;
    } else if (f[12] == SideName(p.layout, 1)) {
      t.test_interval = 1;
    } else {
      return fail(n + 1, "bad test_side " + f[12]);
    }
    int offsets[4];
    for (int i = 0; i < 4; ++i) {
      const auto v = ::relief::ParseInteger(f[13 + static_cast<size_t>(i)]);
      if (!v || *v < 0 || *v >= p.stimulus.offset_range) {
        return fail(n + 1, "bad offset");
      }
      offsets[i] = static_cast<int>(*v);
    }
    t.test_offset = {offsets[0], offsets[1]};
    t.reference_offset = {offsets[2], offsets[3]};
    list.trials.push_back(t);
  }
  result.list = std::move(list);
  return result;
}

}  // namespace relief::protocols
