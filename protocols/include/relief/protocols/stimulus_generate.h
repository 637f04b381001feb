// Generating a stimulus set into a folder (`relief stimuli`): each distinct
// stimulus rendered once, only what changed re-rendered, crash-safe, in
// parallel, one shard of the set at a time if asked.
//
//   DIR/<file>                   one image per stimulus (StimulusFileName)
//   DIR/manifest.tsv, .json      the table and its sidecar (a shard writes
//                                manifest-shard-I-of-N.tsv and .json)
//
// Skip what is done: a stimulus whose input hash (the StimulusInputHasher of
// its spec, texture and mesh bytes, versions, backend, format and, when
// given, encoding and bit depth) equals
// that of a row of any manifest*.tsv in DIR, and whose file is the one that
// row describes (its size and SHA-256), is not rendered again; its
// statistics are taken from that row. A missing, truncated or changed file
// is rendered again.
//
// Crash and full-disk safety: an image is written under a hidden staging
// folder (DIR/.relief-stimuli-TAG.partial, TAG "all" or "I-of-N"), every
// write checked, and renamed into DIR when complete, so a file under its
// final name is always whole; it is then read back, and its row (with the
// file's size and SHA-256) is added only if it reads back as written. A
// write that fails (a full disk) stops the run with an internal error
// naming the file; the manifest then lists only the images written. The
// staging folder is emptied when a run starts and removed when it ends. The
// images are flushed to the disk (syncfs) before every manifest write; the
// manifest and its sidecar are replaced atomically and fsynced, at least
// every `checkpoint_s` while rendering and at the end, so a rerun after an
// interruption renders only what the last manifest does not list. The
// staging folder is locked (flock): a second run of the same shard into the
// same folder is refused.
#ifndef RELIEF_PROTOCOLS_STIMULUS_GENERATE_H_
#define RELIEF_PROTOCOLS_STIMULUS_GENERATE_H_

#include <atomic>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "relief/protocols/stimulus_render.h"
#include "relief/protocols/stimulus_set.h"
#include "relief/stimuli/image_encoding.h"
#include "relief/stimuli/image_io.h"

namespace relief::protocols {

struct GenerateProgress {
  int done = 0;       // stimuli rendered so far in this run
  int to_render = 0;  // stimuli this run renders
  int up_to_date = 0;
  double elapsed_s = 0;  // since rendering began
};

struct GenerateOptions {
  std::string out_dir;
  /// Image file extension without the dot (png, tif, exr, ...); the format
  /// of the files. The texture's bit depth is kept where it allows.
  std::string format = "png";
  /// PNG compression level (stimuli::ImageWriteOptions::png_level).
  int png_level = stimuli::kDefaultPngLevel;
  /// The files' encoding for a display (relief/stimuli/image_encoding.h):
  /// the default (kNone) writes the linear values untagged, as always;
  /// another encoding needs format png and is part of every input hash.
  /// Statistics stay those of the linear values.
  stimuli::ImageEncoding encoding;
  /// The files' bit depth: 8 or 16, or 0 for the render's (the texture's);
  /// part of every input hash when not 0.
  int bit_depth = 0;
  /// Render every stimulus, even those that are up to date.
  bool force = false;
  /// Concurrent renders (and the cap on the threads they use); 0: every
  /// core.
  int jobs = 0;
  Shard shard;
  /// Name of the backend (part of each input hash) and its factory (empty:
  /// the CPU renderer).
  std::string backend_name = "cpu";
  BackendFactory backend;
  /// The caches the renders use (StimulusRendererOptions::caches; not
  /// owned). nullptr: stimuli::Caches::Default().
  stimuli::Caches* caches = nullptr;
  /// What generated the set (source, protocol SHA-256 or grid, policy...),
  /// written to the sidecar and fingerprinted with the set.
  std::vector<std::pair<std::string, std::string>> generator;
  std::string software_version = "unknown";
  /// Called on the calling thread while rendering (at most 10 times a
  /// second) and once at the end.
  std::function<void(const GenerateProgress&)> progress;
  /// When set and true, no new render starts; the run writes its manifest
  /// and returns with `cancelled`.
  const std::atomic<bool>* cancel = nullptr;
  /// Longest time between manifest checkpoints while rendering, seconds.
  double checkpoint_s = 0.5;
  bool IsValid(std::string* why) const;
};

struct GenerateSummary {
  /// One line; empty on success. `input_error` tells bad input (a folder
  /// that cannot be written, a texture that cannot be read, `physical`) from
  /// an internal failure.
  std::string error;
  bool input_error = false;
  bool cancelled = false;
  int total = 0;       // stimuli in the whole set
  int in_shard = 0;    // stimuli of this shard
  int rendered = 0;    // rendered by this run
  int up_to_date = 0;  // skipped: already there with the same inputs
  std::string manifest_path;
  std::string fingerprint;
  /// One-line renderer warnings (e.g. a texture without a usable fiducial),
  /// each once.
  std::vector<std::string> warnings;
  double seconds = 0;  // wall time of the whole call
};

/// Generates `items` (the whole set, in its order; only the shard's part is
/// rendered) into options.out_dir.
GenerateSummary GenerateStimuli(const std::vector<StimulusItem>& items,
                                const GenerateOptions& options);

}  // namespace relief::protocols

#endif  // RELIEF_PROTOCOLS_STIMULUS_GENERATE_H_
