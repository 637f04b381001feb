// The flags of the physical reference (docs/REFERENCE.md), shared by `relief
// reference`, `relief calibrate` and `relief figures`: the surface (a
// preset or its parameters) and how it is rendered.
#ifndef RELIEF_APP_REFERENCE_FLAGS_H_
#define RELIEF_APP_REFERENCE_FLAGS_H_

#include <nlohmann/json.hpp>

#include <memory>
#include <string>

#include "relief/stimuli/reference.h"
#include "relief/stimuli/rough_surface.h"
#include "relief/stimuli/texture.h"

namespace CLI {
class App;
}

namespace relief::app {

struct ReferenceFlags {
  std::string preset = "low";
  int size = 0;                   // 0: the preset's
  std::string seed;               // empty: the preset's
  double correlation_length = 0;  // 0: the preset's
  double alpha = 0;               // 0: the preset's (unless --rms-height)
  double rms_height = 0;          // texels
  double phi = 0;
  std::string shadows = "fast";
  int supersample = 2;
  double albedo = 0.8;
  double exposure = 1.0;
  double ambient = 0.0;
  bool interreflection = false;
  int rays = 16;
  int threads = 0;
};

/// Declares the flags on `app`, bound to `flags`. With `with_preset` false
/// the preset flag is left out (relief figures renders both presets).
void AddReferenceFlags(CLI::App* app, ReferenceFlags* flags,
                       bool with_preset = true);

/// A surface, its renderer and the rendering options, resolved from flags.
struct ReferenceSetup {
  std::string name;  // the preset: "low" or "high"
  /// Surface parameters given that differ from the preset's.
  bool customized = false;
  stimuli::SurfaceParams surface;
  stimuli::ReferenceOptions options;  // theta_deg set per render
  std::shared_ptr<const stimuli::HeightField> field;
  std::unique_ptr<stimuli::ReferenceRenderer> renderer;
  /// Surface and options are exactly those of builtin:gaussian-<name>.
  bool builtin = false;
};

/// Resolves `flags` for `preset` (overriding --preset when given); throws
/// UsageError with a one-line reason naming the flag for bad values.
ReferenceSetup MakeReferenceSetup(const ReferenceFlags& flags,
                                  const std::string& preset = "");

/// Renders one angle; throws UsageError on failure.
stimuli::ReferenceResult RenderReference(ReferenceSetup& setup,
                                         double theta_deg);

/// The 40-degree reference as an 8-bit texture: the built-in texture when
/// the setup is the built-in's, else rendered now. `*source` names it.
stimuli::TexturePtr FortyDegreeTexture(ReferenceSetup& setup,
                                       std::string* source);

/// The surface's parameters and measured statistics and the options.
nlohmann::json ReferenceJson(const ReferenceSetup& setup);

/// Validates a list of reference angles (degrees in [0, 89.5]).
void CheckReferenceAngles(const std::vector<double>& theta,
                          const std::string& flag);

}  // namespace relief::app

#endif  // RELIEF_APP_REFERENCE_FLAGS_H_
