#include "relief/protocols/stimulus_spec.h"

#include <array>

#include "internal/sha256.h"
#include "relief/base/format.h"
#include "relief/base/text.h"

namespace relief::protocols {

using ::relief::FormatNumber;

namespace {
constexpr std::array<Mode, 5> kModes = {Mode::kWarp, Mode::kDiffuse,
                                        Mode::kBlackshot, Mode::kTwoHalfD,
                                        Mode::kPhysical};
}  // namespace

std::string_view ModeName(Mode mode) {
  switch (mode) {
    case Mode::kWarp:
      return "warp";
    case Mode::kDiffuse:
      return "diffuse";
    case Mode::kBlackshot:
      return "blackshot";
    case Mode::kTwoHalfD:
      return "2.5d";
    case Mode::kPhysical:
      return "physical";
  }
  return "diffuse";
}

std::optional<Mode> ParseMode(std::string_view name) {
  for (Mode m : kModes) {
    if (ModeName(m) == name) return m;
  }
  return std::nullopt;
}

std::string_view ProfileName(Profile profile) {
  return profile == Profile::kSmooth ? "smooth" : "paper";
}

std::string Fiducial::ToString() const {
  switch (kind) {
    case Kind::kMedian:
      return "median";
    case Kind::kMean:
      return "mean";
    case Kind::kValue:
      return FormatNumber(value);
  }
  return "median";
}

std::string StimulusSpec::CanonicalText() const {
  std::string text;
  auto line = [&text](std::string_view key, const std::string& value) {
    text.append(key);
    text.push_back('=');
    text.append(value);
    text.push_back('\n');
  };
  line("mode", std::string(ModeName(mode)));
  if (mode == Mode::kPhysical) {
    line("surface_preset", surface_preset);
    line("surface_seed", std::to_string(surface_seed));
  } else {
    line("texture", texture);
    line("texture_scale", FormatNumber(texture_scale));
  }
  line("object", object);
  if (mode == Mode::kTwoHalfD) {
    line("s", FormatNumber(s));
    line("fiducial", fiducial.ToString());
    line("profile", std::string(ProfileName(profile)));
  }
  if (mode == Mode::kBlackshot) line("roughness", FormatNumber(roughness));
  if (mode != Mode::kWarp) {
    line("theta_deg", FormatNumber(theta_deg));
    line("phi_deg", FormatNumber(phi_deg));
  }
  line("width_px", std::to_string(width_px));
  line("height_px", std::to_string(height_px));
  line("offset_x", std::to_string(offset_x));
  line("offset_y", std::to_string(offset_y));
  line("background", FormatNumber(background));
  return text;
}

std::string StimulusSpec::ContentHash() const {
  return internal::Sha256Hex(CanonicalText()).substr(0, 16);
}

}  // namespace relief::protocols
