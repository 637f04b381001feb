// The stimulus of one trial interval as plain data: what the renderer
// (relief::stimuli) must draw, and a stable content hash that names it.
//
// A StimulusSpec is display-independent and renderer-independent. The
// renderer maps it onto its own scene description; the data log records its
// hash, so two intervals with the same hash are the same image and need to
// be rendered only once.
#ifndef RELIEF_PROTOCOLS_STIMULUS_SPEC_H_
#define RELIEF_PROTOCOLS_STIMULUS_SPEC_H_

#include <cstdint>
#include <string>

#include "relief/stimuli/shading.h"

namespace relief::protocols {

/// How the stimulus size in pixels was obtained.
enum class SizeSource { kPixels, kDegrees };

/// One interval's stimulus.
struct StimulusSpec {
  /// Shading mode, or `physical`: the rough-surface reference rendered at
  /// the trial's θ (planes only). Names: stimuli::ModeName.
  stimuli::Mode mode = stimuli::Mode::kDiffuse;
  /// Texture as written in the protocol: "builtin:NAME" or a path relative
  /// to the protocol's folder. Unused by `physical`.
  std::string texture;
  /// The texture file resolved to an absolute path ("" for built-ins). Not
  /// part of the hash: moving a protocol folder does not rename stimuli.
  std::string texture_file;
  /// "plane", "cylinder", "sphere", "torus" or an OBJ mesh path as written
  /// in the protocol.
  std::string object;
  /// The mesh file resolved to an absolute path ("" for built-in objects).
  /// Not part of the hash.
  std::string object_file;
  /// 2½D magnitude in [0, 1]; 0 unless mode == k25D.
  double s = 0;
  /// Light angle from the view axis, degrees, [0, 90].
  double theta_deg = 0;
  /// Light azimuth in the image plane, degrees (0 = from +x, the right).
  double phi_deg = 0;
  /// Rendered size in pixels, each >= 1.
  int width_px = 512;
  int height_px = 512;
  /// Where the size came from; with kDegrees, the size in degrees of visual
  /// angle that gave the pixels (width, height).
  SizeSource size_source = SizeSource::kPixels;
  double width_deg = 0;
  double height_deg = 0;
  /// Offset of the texture patch in texels (x right, y down in file order);
  /// textures repeat, so the renderer takes them modulo the texture size.
  int offset_x = 0;
  int offset_y = 0;
  /// Texture-scale factor (> 0): texels per object unit relative to the
  /// renderer's default mapping.
  double texture_scale = 1;
  /// 2½D fiducial and profile (used by k25D only). A protocol file's
  /// fiducial value is in (0, 1]; one from renderer flags in [0, 1].
  stimuli::Fiducial fiducial;
  stimuli::Profile profile = stimuli::Profile::kPaper;
  /// Blackshot roughness α (docs/STIMULI.md "The four modes", > 0;
  /// used by kBlackshot only).
  double roughness = 0.3;
  /// Gray level in [0, 1] of pixels outside the object.
  double background = 0.5;
  /// The surface of a `physical` stimulus (docs/REFERENCE.md "Presets"): preset
  /// ("low" or "high") and the height field's seed. Unused by other modes.
  std::string surface_preset;
  uint64_t surface_seed = 0;

  /// The canonical text of the fields that change the image, one
  /// `key=value` line each in a fixed order, numbers in their shortest
  /// round-trip decimal form. Fields a mode ignores are left out (e.g. θ and
  /// φ for `warp`, s for everything but `2.5d`), so that identical images
  /// have identical text.
  std::string CanonicalText() const;
  /// The first 16 hex digits of the SHA-256 of CanonicalText().
  std::string ContentHash() const;
};

}  // namespace relief::protocols

#endif  // RELIEF_PROTOCOLS_STIMULUS_SPEC_H_
