#include "relief/protocols/stimulus_spec.h"

#include "internal/sha256.h"
#include "relief/base/format.h"
#include "relief/base/text.h"

namespace relief::protocols {

using ::relief::FormatNumber;

using stimuli::Mode;

std::string StimulusSpec::CanonicalText() const {
  std::string text;
  auto line = [&text](std::string_view key, const std::string& value) {
    text.append(key);
    text.push_back('=');
    text.append(value);
    text.push_back('\n');
  };
  line("mode", std::string(stimuli::ModeName(mode)));
  if (mode == Mode::kPhysical) {
    line("surface_preset", surface_preset);
    line("surface_seed", std::to_string(surface_seed));
  } else {
    line("texture", texture);
    line("texture_scale", FormatNumber(texture_scale));
  }
  line("object", object);
  if (mode == Mode::k25D) {
    line("s", FormatNumber(s));
    line("fiducial", stimuli::FiducialName(fiducial));
    line("profile", std::string(stimuli::ProfileName(profile)));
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
