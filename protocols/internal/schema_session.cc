// [timing], [response], [practice] and [instructions]
// (schema_parser.h).
#include "schema_parser.h"

#include <algorithm>
#include <optional>
#include <string>
#include <utility>

namespace relief::protocols::internal {

std::optional<Duration> SchemaParser::ReadDuration(TableReader& t,
                                                   const std::string& name,
                                                   bool positive) {
  const std::string ms = name + "_ms";
  const std::string frames = name + "_frames";
  if (t.Has(ms) && t.Has(frames)) {
    t.Error(frames,
            "give timing." + ms + " or timing." + frames + ", not both");
  }
  std::optional<Duration> out;
  if (auto v = t.Number(ms, Range{0, 600000, positive, false})) {
    out = Duration{Duration::Unit::kMilliseconds, *v};
  }
  if (auto v = t.Integer(frames, positive ? 1 : 0, 100000)) {
    out = Duration{Duration::Unit::kFrames, static_cast<double>(*v)};
  }
  return out;
}

void SchemaParser::ReadTiming(TableReader& t) {
  TimingSettings& tm = p_->timing;
  if (auto v = ReadDuration(t, "fixation", false)) tm.fixation = *v;
  tm.stimulus = ReadDuration(t, "stimulus", true);
  if (p_->layout == Layout::kSequential) {
    if (auto v = ReadDuration(t, "isi", false)) tm.isi = *v;
    if (!tm.stimulus && !t.Has("stimulus_ms") && !t.Has("stimulus_frames")) {
      sink_->Add(t.line(), "timing.stimulus_ms",
                 "sequential presentation needs a stimulus duration "
                 "(timing.stimulus_ms or timing.stimulus_frames): the first "
                 "interval cannot last until the response");
    }
  } else {
    t.Forbid("isi_ms", "only used by sequential presentation");
    t.Forbid("isi_frames", "only used by sequential presentation");
  }
  if (auto v = ReadDuration(t, "iti", false)) tm.iti = *v;
  tm.response_timeout = ReadDuration(t, "response_timeout", true);
  t.Finish();
}

std::optional<std::string> SchemaParser::ReadKeyName(TableReader& t,
                                                     const std::string& key,
                                                     const std::string& name,
                                                     int line) {
  const auto& known = KeyNames();
  if (std::find(known.begin(), known.end(), name) == known.end()) {
    sink_->Add(line, t.KeyPath(key),
               "unknown key name " + Quote(name) +
                   " (letters a-z, digits 0-9, kp_0-kp_9, left, right, up, "
                   "down, space, enter, ...; see protocols/README.md)");
    return std::nullopt;
  }
  return name;
}

void SchemaParser::ReadResponse(TableReader& t) {
  ResponseSettings& r = p_->response;
  if (p_->layout == Layout::kSequential) r.keys = {"1", "2"};
  if (auto v = t.StringList("keys", false, 2, 2, true)) {
    const toml::node* node = t.Node("keys");
    bool ok = true;
    for (size_t i = 0; i < 2; ++i) {
      const std::string element = "keys[" + std::to_string(i) + "]";
      if (!ReadKeyName(t, element, (*v)[i],
                       internal::LineOf(*node->as_array()->get(i)))) {
        ok = false;
      }
    }
    if (ok) r.keys = *v;
  }
  if (auto v = t.String("pause_key")) {
    if (ReadKeyName(t, "pause_key", *v, t.LineOf("pause_key"))) {
      r.pause_key = *v;
    }
  }
  if (std::find(r.keys.begin(), r.keys.end(), r.pause_key) != r.keys.end()) {
    t.Error(t.Has("pause_key") ? "pause_key" : "keys",
            "the pause key " + Quote(r.pause_key) + " is also a response key");
  }
  t.Finish();
}

void SchemaParser::ReadPractice(TableReader& t) {
  PracticeSettings& pr = p_->practice;
  if (auto v = t.Integer("trials", 0, 1000)) pr.trials = static_cast<int>(*v);
  if (type_ == DesignType::kPaired ||
      (type_ == DesignType::kConstant && !UsesFactorS())) {
    t.Forbid("s", "practice trials of this design use its own conditions");
  } else if (type_) {
    if (auto v = t.NumberList("s", Range{0, 1}, true, 1, 100, true)) {
      pr.s = *v;
    }
  } else {
    t.Accept("s");
  }
  if (pr.s.empty()) {
    pr.s =
        type_ == DesignType::kStaircase ? p_->staircase.start : p_->factors.s;
  }
  t.Finish();
}

void SchemaParser::ReadInstructions(TableReader& t) {
  InstructionSettings& in = p_->instructions;
  const bool sequential = p_->layout == Layout::kSequential;
  in.text = p_->experiment.question + " Press '" + p_->response.keys[0] +
            "' for the " + (sequential ? "first" : "left") + " one and '" +
            p_->response.keys[1] + "' for the " +
            (sequential ? "second" : "right") + " one. Press space to begin.";
  for (auto [key, field] :
       {std::pair<const char*, std::string*>{"text", &in.text},
        {"break_text", &in.break_text},
        {"practice_end_text", &in.practice_end_text},
        {"end_text", &in.end_text}}) {
    if (auto v = t.String(key)) {
      if (v->size() > 20000) {
        t.Error(key, "longer than 20000 characters");
      } else {
        *field = *v;
      }
    }
  }
  t.Finish();
}

}  // namespace relief::protocols::internal
