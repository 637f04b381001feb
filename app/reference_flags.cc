#include "reference_flags.h"

#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>

#include "command.h"
#include "relief/base/format.h"

namespace relief::app {

namespace {

// Six significant digits (printf's %g), for names and messages.
std::string Num(double v) { return FormatSignificant(v, 6); }

bool SameOptions(const stimuli::ReferenceOptions& a,
                 const stimuli::ReferenceOptions& b) {
  return a.phi_deg == b.phi_deg && a.supersample == b.supersample &&
         a.albedo == b.albedo && a.exposure == b.exposure &&
         a.ambient == b.ambient && a.interreflection == b.interreflection &&
         (a.hemisphere_rays == b.hemisphere_rays ||
          (a.ambient == 0 && !a.interreflection));
}

}  // namespace

void AddReferenceFlags(CLI::App* app, ReferenceFlags* f, bool with_preset) {
  if (with_preset) {
    app->add_option("--preset", f->preset,
                    "surface preset: low (alpha 0.15) or high (alpha 0.40); "
                    "the flags below override its parameters")
        ->capture_default_str();
  }
  app->add_option("--size", f->size,
                  "surface size N (N x N texels = pixels; default: the "
                  "preset's, 512)");
  app->add_option("--seed", f->seed, "surface seed (default: the preset's)");
  app->add_option("--correlation-length", f->correlation_length,
                  "correlation length l of C(r) = sigma^2 exp(-r^2/l^2), "
                  "texels (default: the preset's, 12)");
  app->add_option("--alpha", f->alpha,
                  "RMS slope alpha = RMS |grad h| (default: the preset's)");
  app->add_option("--rms-height", f->rms_height,
                  "RMS height in texels, instead of --alpha");
  app->add_option("--phi", f->phi,
                  "light azimuth, degrees (0 = from +x, 90 = from the top)")
      ->capture_default_str();
  app->add_option("--shadows", f->shadows,
                  "shadow test: fast (horizon bound, then the exact march) or "
                  "brute (the march alone); identical results")
      ->capture_default_str();
  app->add_option("--supersample", f->supersample,
                  "N x N surface samples per pixel, N in [1, 8]")
      ->capture_default_str();
  app->add_option("--albedo", f->albedo, "Lambertian albedo in (0, 1]")
      ->capture_default_str();
  app->add_option("--exposure", f->exposure,
                  "image value per unit reflected irradiance (fixed at every "
                  "angle), in (0, 100]")
      ->capture_default_str();
  app->add_option("--ambient", f->ambient,
                  "uniform sky irradiance on a flat unoccluded surface, "
                  "relative to the light at normal incidence, in [0, 10]")
      ->capture_default_str();
  app->add_flag("--interreflection", f->interreflection,
                "add one bounce of the direct light between surface points");
  app->add_option("--rays", f->rays,
                  "hemisphere rays per sample for --ambient and "
                  "--interreflection, in [1, 1024]")
      ->capture_default_str();
  app->add_option("--threads", f->threads, "worker threads (0 = all cores)")
      ->capture_default_str();
}

ReferenceSetup MakeReferenceSetup(const ReferenceFlags& f,
                                  const std::string& preset_override) {
  ReferenceSetup setup;
  const std::string preset_name =
      preset_override.empty() ? f.preset : preset_override;
  const auto preset = stimuli::ParsePreset(preset_name);
  if (!preset) {
    throw UsageError("--preset '" + preset_name + "' is not low or high");
  }
  stimuli::SurfaceParams p = stimuli::PresetSurface(*preset);
  bool custom = false;
  if (f.size != 0) {
    custom |= f.size != p.size;
    p.size = f.size;
  }
  if (!f.seed.empty()) {
    uint64_t seed = 0;
    const char* b = f.seed.data();
    const auto r = std::from_chars(b, b + f.seed.size(), seed);
    if (r.ec != std::errc() || r.ptr != b + f.seed.size()) {
      throw UsageError("--seed '" + f.seed +
                       "' is not an unsigned 64-bit integer");
    }
    custom |= seed != p.seed;
    p.seed = seed;
  }
  if (f.correlation_length != 0) {
    custom |= f.correlation_length != p.correlation_length;
    p.correlation_length = f.correlation_length;
  }
  if (f.rms_height != 0) {
    custom = true;
    p.rms_height = f.rms_height;
    p.alpha = 0;
    if (f.alpha != 0) {
      throw UsageError("give --alpha or --rms-height, not both");
    }
  } else if (f.alpha != 0) {
    custom |= f.alpha != p.alpha;
    p.alpha = f.alpha;
  }
  std::string why;
  if (!p.IsValid(&why)) throw UsageError(why);
  setup.surface = p;
  setup.name = preset_name;
  setup.customized = custom;

  stimuli::ReferenceOptions& o = setup.options;
  o.phi_deg = f.phi;
  const auto shadows = stimuli::ParseShadowMethod(f.shadows);
  if (!shadows) {
    throw UsageError("--shadows '" + f.shadows + "' is not fast or brute");
  }
  o.shadows = *shadows;
  o.supersample = f.supersample;
  o.albedo = f.albedo;
  o.exposure = f.exposure;
  o.ambient = f.ambient;
  o.interreflection = f.interreflection;
  o.hemisphere_rays = f.rays;
  o.threads = f.threads;
  if (f.rays < 1 || f.rays > 1024) {
    throw UsageError("--rays " + std::to_string(f.rays) +
                     " is outside [1, 1024]");
  }
  if (!o.IsValid(&why)) throw UsageError("--" + why);
  setup.builtin = !custom && SameOptions(o, stimuli::BuiltinReferenceOptions());
  setup.field = stimuli::HeightField::Generate(p, &why);
  if (!setup.field) throw UsageError(why);
  setup.renderer = std::make_unique<stimuli::ReferenceRenderer>(setup.field);
  return setup;
}

stimuli::ReferenceResult RenderReference(ReferenceSetup& setup,
                                         double theta_deg) {
  stimuli::ReferenceOptions o = setup.options;
  o.theta_deg = theta_deg;
  stimuli::ReferenceResult result;
  std::string error;
  if (!setup.renderer->Render(o, &result, &error)) throw UsageError(error);
  return result;
}

stimuli::TexturePtr FortyDegreeTexture(ReferenceSetup& setup,
                                       std::string* source) {
  std::string error;
  if (setup.builtin) {
    *source = "builtin:gaussian-" + setup.name;
    stimuli::TexturePtr t = stimuli::LoadTexture(*source, {}, &error);
    if (!t) throw UsageError(error);
    return t;
  }
  *source = "the " + std::string(setup.customized ? "customized " : "") +
            setup.name + " surface rendered at 40 deg";
  const stimuli::ReferenceResult r = RenderReference(setup, 40.0);
  stimuli::TexturePtr t = stimuli::ReferenceTexture(r, *source, &error);
  if (!t) throw UsageError(error);
  return t;
}

nlohmann::json ReferenceJson(const ReferenceSetup& setup) {
  const stimuli::SurfaceParams& p = setup.surface;
  const stimuli::SurfaceStatistics& st = setup.field->statistics();
  const stimuli::ReferenceOptions& o = setup.options;
  nlohmann::json j;
  j["surface"] = {
      {"preset", setup.name},
      {"customized", setup.customized},
      {"size_texels", p.size},
      {"correlation_length_texels", p.correlation_length},
      {"requested_alpha", p.alpha > 0 ? nlohmann::json(p.alpha) : nullptr},
      {"requested_rms_height_texels",
       p.rms_height > 0 ? nlohmann::json(p.rms_height) : nullptr},
      {"seed", p.seed},
      {"measured",
       {{"alpha", st.alpha},
        {"rms_height_texels", st.rms_height},
        {"rms_slope_x", st.rms_slope_x},
        {"rms_slope_y", st.rms_slope_y},
        {"rms_slope_along_light", setup.field->RmsSlopeAlong(o.phi_deg)},
        {"min_height_texels", st.min_height},
        {"max_height_texels", st.max_height}}}};
  j["render"] = {{"phi_deg", o.phi_deg},
                 {"supersample", o.supersample},
                 {"shadows", std::string(stimuli::ShadowMethodName(o.shadows))},
                 {"albedo", o.albedo},
                 {"exposure", o.exposure},
                 {"ambient", o.ambient},
                 {"interreflection", o.interreflection},
                 {"hemisphere_rays", o.hemisphere_rays}};
  j["builtin"] = setup.builtin;
  return j;
}

void CheckReferenceAngles(const std::vector<double>& theta,
                          const std::string& flag) {
  if (theta.empty()) throw UsageError(flag + " lists no angle");
  for (double t : theta) {
    if (!(t >= 0 && t <= 89.5)) {
      throw UsageError(flag + " " + Num(t) +
                       " is outside [0, 89.5] degrees for the reference");
    }
  }
}

}  // namespace relief::app
