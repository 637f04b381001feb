// The scene and shading flags of `relief render`, shared with the other
// subcommands that render (stimuli, figures, view).
#ifndef RELIEF_APP_RENDER_FLAGS_H_
#define RELIEF_APP_RENDER_FLAGS_H_

#include <string>

#include "relief/base/status.h"

#include "relief/stimuli/image_encoding.h"
#include "relief/stimuli/image_io.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/texture.h"

namespace CLI {
class App;
}

namespace relief::app {

struct RenderFlags {
  std::string texture = "builtin:plaster";
  std::string object = "plane";
  std::string mode = "2.5d";
  double s = 0.09;
  double theta = 40.0;
  double phi = 0.0;
  std::string size;  // WxH; empty = default
  std::string fiducial = "median";
  std::string profile = "paper";
  double roughness = stimuli::kDefaultRoughness;
  std::string camera = "orthographic";
  double fov = 30.0;
  std::string mapping = "orthographic";
  double texture_scale = 1.0;
  std::string offset;  // X,Y texels
  std::string rotate;  // X,Y degrees
  double background = 0.5;
  int supersample = 1;
  int threads = 0;
  bool linear = false;
  std::string backend = "cpu";
};

/// Declares the flags on `app`, bound to `flags`.
void AddRenderFlags(CLI::App* app, RenderFlags* flags);

/// Declares the subset that a protocol's stimulus can express (and that
/// `relief stimuli --grid` takes): --texture, --object, --mode, --s,
/// --theta, --phi, --size, --fiducial, --profile, --roughness,
/// --texture-scale, --offset, --background.
void AddStimulusFlags(CLI::App* app, RenderFlags* flags);

/// How images are read and written: `--png-level` (PNG compression) and
/// `--max-memory` (the memory budget of image decoding).
struct ImageFlags {
  int png_level = stimuli::kDefaultPngLevel;
  std::string max_memory;  // empty: RELIEF_MAX_MEMORY or the default
};

/// Declares --max-memory on `app`.
void AddMemoryFlag(CLI::App* app, ImageFlags* flags);
/// Declares --png-level on `app`.
void AddPngLevelFlag(CLI::App* app, ImageFlags* flags);
/// Applies --max-memory (stimuli::SetMemoryBudget) and checks --png-level;
/// throws UsageError naming the flag.
void ApplyImageFlags(const ImageFlags& flags);

/// How rendered values are written for a display: `--encode` and
/// `--bit-depth` (relief/stimuli/image_encoding.h, docs/INTEROP.md).
struct EncodeFlags {
  std::string encode;  // empty: linear values, untagged (the default)
  int bit_depth = 0;   // 8 or 16; 0: the render's (the texture's)
};
/// Declares --encode and --bit-depth on `app`.
void AddEncodeFlags(CLI::App* app, EncodeFlags* flags);
/// The encoding --encode asks for (kNone without it), checked with the
/// output's file extension `extension` (lower case, no dot): encodings are
/// written as PNG only. Throws UsageError naming the flag and the value
/// (or the calibration file and its line).
stimuli::ImageEncoding ParseEncodeFlags(const EncodeFlags& flags,
                                        const std::string& extension);

/// Refuses (UsageError, exit status 2) an output path whose folder does not
/// exist, naming `flag`; checked before anything is rendered.
void RequireOutputFolder(const std::string& path, const std::string& flag);

/// The exit status of a failed write: InvalidInput (a format that cannot
/// be written) is thrown as UsageError (exit status 2); anything else (a
/// full disk, a read-only folder) is printed as "relief COMMAND: message"
/// and returns 1.
int WriteFailure(const std::string& command, const Status& status);

/// Resolves the flags to renderer options; throws UsageError with a
/// one-line reason naming the flag and value when anything is invalid.
stimuli::RenderOptions ToRenderOptions(const RenderFlags& flags);

/// Loads the texture named by the flags (sRGB-decoded with --linear);
/// throws UsageError on failure.
stimuli::TexturePtr LoadFlagTexture(const RenderFlags& flags);

}  // namespace relief::app

#endif  // RELIEF_APP_RENDER_FLAGS_H_
