#include "relief/protocols/stimulus_set.h"

#include <algorithm>
#include <charconv>
#include <filesystem>

#include "relief/base/bids.h"
#include "relief/protocols/procedures.h"

namespace relief::protocols {

using stimuli::Mode;

namespace fs = std::filesystem;

namespace {

std::string ResolveAsset(const Protocol& p, const std::string& name,
                         bool is_mesh) {
  if (!is_mesh && name.rfind("builtin:", 0) == 0) return "";
  if (is_mesh) {
    const auto& builtin = BuiltinObjects();
    if (std::find(builtin.begin(), builtin.end(), name) != builtin.end()) {
      return "";
    }
  }
  fs::path path(name);
  if (path.is_relative()) path = fs::path(p.directory) / path;
  return path.lexically_normal().string();
}

template <typename T>
void AddUnique(std::vector<T>* v, const T& x) {
  if (std::find(v->begin(), v->end(), x) == v->end()) v->push_back(x);
}

// The s levels practice trials of condition `c` can take (as
// GenerateTrialList draws them).
std::vector<std::optional<double>> PracticeLevels(const Protocol& p,
                                                  const Condition& c) {
  const bool uses_s =
      p.design == DesignType::kStaircase ||
      (p.design == DesignType::kConstant && !p.factors.s.empty());
  std::vector<std::optional<double>> out;
  if (uses_s && !p.practice.s.empty()) {
    for (double s : p.practice.s) out.emplace_back(s);
  } else {
    out.push_back(c.s);
  }
  return out;
}

// Adds the test or the reference of condition `c` on a trial of level `s`.
void AddInterval(const Protocol& p, const Condition& c, std::optional<double> s,
                 bool test, bool practice, const Offset& offset, int slot,
                 StimulusCollector* out) {
  const IntervalLevels levels = LevelsOfTrial(p, c, s);
  const std::string role =
      std::string(practice ? "practice_" : "") + (test ? "test" : "reference");
  if (test) {
    out->Add(
        MakeStimulusSpec(p, c, c.test_mode, levels.test_s.value_or(0), offset),
        c.index, role, slot);
  } else {
    out->Add(MakeStimulusSpec(p, c, c.reference_mode,
                              levels.reference_s.value_or(0), offset),
             c.index, role, slot);
  }
}

int RoleRank(const std::string& role) {
  static const char* const kOrder[] = {"test", "reference", "practice_test",
                                       "practice_reference"};
  for (int i = 0; i < 4; ++i) {
    if (role == kOrder[i]) return i;
  }
  return 4;
}

}  // namespace

StimulusSpec MakeStimulusSpec(const Protocol& p, const Condition& c, Mode mode,
                              double s, const Offset& offset) {
  StimulusSpec spec;
  spec.mode = mode;
  spec.texture = c.texture;
  spec.texture_file = ResolveAsset(p, c.texture, false);
  spec.object = c.object;
  spec.object_file = ResolveAsset(p, c.object, true);
  spec.s = mode == Mode::k25D ? s : 0.0;
  spec.theta_deg = c.theta_deg;
  spec.phi_deg = c.phi_deg;
  spec.width_px = p.stimulus.width_px;
  spec.height_px = p.stimulus.height_px;
  spec.size_source = p.stimulus.size_source;
  spec.width_deg = p.stimulus.width_deg;
  spec.height_deg = p.stimulus.height_deg;
  spec.offset_x = offset.x;
  spec.offset_y = offset.y;
  spec.texture_scale = p.stimulus.texture_scale;
  spec.fiducial = p.stimulus.fiducial;
  spec.profile = p.stimulus.profile;
  spec.roughness = p.stimulus.roughness;
  spec.background = p.display.background;
  if (mode == Mode::kPhysical) {
    spec.surface_preset = p.reference_preset;
    spec.surface_seed = p.reference_surface_seed;
  }
  return spec;
}

IntervalLevels LevelsOfTrial(const Protocol& p, const Condition& c,
                             std::optional<double> s) {
  IntervalLevels out;
  const bool test_2_5d = c.test_mode == Mode::k25D;
  const bool reference_2_5d = c.reference_mode == Mode::k25D;
  if (p.design == DesignType::kPaired) {
    out.test_s = (test_2_5d || reference_2_5d) ? s : std::nullopt;
    if (reference_2_5d) out.reference_s = s;
  } else {
    out.test_s = test_2_5d ? s : std::nullopt;
    if (reference_2_5d) out.reference_s = p.reference_s;
  }
  return out;
}

std::vector<double> StaircaseCandidateLevels(const Protocol& p,
                                             const std::vector<double>& extra) {
  std::vector<double> levels;
  if (p.design != DesignType::kStaircase) return levels;
  for (double start : p.staircase.start) {
    const std::unique_ptr<AdaptiveProcedure> procedure =
        MakeProcedure(p, start);
    if (const std::optional<double> first = procedure->Next()) {
      levels.push_back(*first);
    }
    if (p.staircase.method == StaircaseMethod::kQuest &&
        p.staircase.placement == QuestPlacement::kMode) {
      const auto* quest = dynamic_cast<const QuestProcedure*>(procedure.get());
      if (quest != nullptr) {
        levels.insert(levels.end(), quest->grid().begin(), quest->grid().end());
      }
    }
  }
  for (double s : extra) {
    levels.push_back(std::clamp(s, p.staircase.min, p.staircase.max));
  }
  std::sort(levels.begin(), levels.end());
  levels.erase(std::unique(levels.begin(), levels.end()), levels.end());
  return levels;
}

bool StimulusSetOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string what) {
    if (why) *why = std::move(what);
    return false;
  };
  if (!observer.empty() && !IsBidsLabel(observer)) {
    return fail("--observer '" + observer +
                "' is not 1 to 64 letters or digits (a BIDS label)");
  }
  if (session < 1 || session > 1000000) {
    return fail("--session must be a number from 1 to 1000000");
  }
  for (double s : staircase_levels) {
    if (!(s >= 0 && s <= 1)) return fail("--levels: each s must be in [0, 1]");
  }
  return true;
}

void StimulusCollector::Add(const StimulusSpec& spec, int condition,
                            const std::string& role, int slot) {
  std::string hash = spec.ContentHash();
  auto [it, inserted] = index_.emplace(hash, items_.size());
  if (inserted) {
    StimulusItem item;
    item.spec = spec;
    item.hash = std::move(hash);
    items_.push_back(std::move(item));
  }
  StimulusItem& item = items_[it->second];
  if (condition > 0) AddUnique(&item.conditions, condition);
  if (!role.empty()) AddUnique(&item.roles, role);
  if (slot > 0) AddUnique(&item.slots, slot);
}

std::vector<StimulusItem> StimulusCollector::Take() {
  std::vector<StimulusItem> out = std::move(items_);
  items_.clear();
  index_.clear();
  for (StimulusItem& item : out) {
    std::sort(item.conditions.begin(), item.conditions.end());
    std::sort(item.slots.begin(), item.slots.end());
    std::stable_sort(item.roles.begin(), item.roles.end(),
                     [](const std::string& a, const std::string& b) {
                       return RoleRank(a) < RoleRank(b);
                     });
  }
  return out;
}

Result<std::vector<StimulusItem>> ProtocolStimuli(
    const Protocol& p, const StimulusSetOptions& options) {
  if (std::string why; !options.IsValid(&why)) {
    return Status::InvalidInput(why);
  }
  const std::vector<Condition> conditions = Conditions(p);
  const std::vector<double> candidates =
      StaircaseCandidateLevels(p, options.staircase_levels);
  std::vector<std::optional<double>> candidate_levels;
  for (double v : candidates) candidate_levels.emplace_back(v);
  StimulusCollector out;
  if (options.observer.empty()) {
    // Every condition at offset (0, 0): the test at its level (or at each
    // of a staircase's candidate levels), then the reference; then the
    // tests of practice trials at the practice levels.
    const Offset zero;
    for (const Condition& c : conditions) {
      const std::vector<std::optional<double>> levels =
          p.design == DesignType::kStaircase
              ? candidate_levels
              : std::vector<std::optional<double>>{c.s};
      for (const auto& s : levels) {
        AddInterval(p, c, s, true, false, zero, 0, &out);
      }
      AddInterval(p, c, levels.empty() ? std::nullopt : levels.front(), false,
                  false, zero, 0, &out);
    }
    if (p.practice.trials > 0) {
      for (const Condition& c : conditions) {
        for (const auto& s : PracticeLevels(p, c)) {
          AddInterval(p, c, s, true, true, zero, 0, &out);
          AddInterval(p, c, s, false, true, zero, 0, &out);
        }
      }
    }
  } else {
    // The intervals of one session's trial list, slot by slot.
    const TrialList list = GenerateTrialList(
        p, SessionSeed(p.experiment.seed, options.observer, options.session));
    for (const PlannedTrial& t : list.trials) {
      const Condition& c = conditions[static_cast<size_t>(t.condition - 1)];
      if (!t.practice && t.track >= 0) {
        for (const auto& s : candidate_levels) {
          AddInterval(p, c, s, true, false, t.test_offset, t.slot, &out);
        }
      } else {
        AddInterval(p, c, t.s, true, t.practice, t.test_offset, t.slot, &out);
      }
      AddInterval(p, c, t.s, false, t.practice, t.reference_offset, t.slot,
                  &out);
    }
  }
  return out.Take();
}

bool Shard::IsValid(std::string* why) const {
  if (count < 1 || count > 100000 || index < 1 || index > count) {
    if (why) {
      *why = "shard " + std::to_string(index) + "/" + std::to_string(count) +
             " is not I/N with 1 <= I <= N <= 100000";
    }
    return false;
  }
  return true;
}

bool Shard::Contains(const std::string& hash) const {
  if (count <= 1) return true;
  uint64_t value = 0;
  const std::string_view digits(hash.data(), std::min<size_t>(hash.size(), 16));
  std::from_chars(digits.data(), digits.data() + digits.size(), value, 16);
  return value % static_cast<uint64_t>(count) ==
         static_cast<uint64_t>(index - 1);
}

Result<Shard> ParseShard(const std::string& text) {
  const size_t slash = text.find('/');
  Shard shard;
  bool ok = slash != std::string::npos;
  if (ok) {
    const char* b = text.data();
    const auto r1 = std::from_chars(b, b + slash, shard.index);
    const auto r2 =
        std::from_chars(b + slash + 1, b + text.size(), shard.count);
    ok = slash > 0 && r1.ec == std::errc() && r1.ptr == b + slash &&
         r2.ec == std::errc() && r2.ptr == b + text.size();
  }
  if (!ok || !shard.IsValid(nullptr)) {
    return Status::InvalidInput("--shard '" + text +
                                "' is not I/N with 1 <= I <= N <= 100000");
  }
  return shard;
}

}  // namespace relief::protocols
