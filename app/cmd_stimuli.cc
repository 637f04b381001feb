// relief stimuli: every distinct stimulus of a protocol, or of a parameter
// grid, rendered once into a folder with a manifest; reruns render only what
// changed; shards split a set across machines and merge back
// (protocols/README.md "Generating stimuli").
#include <signal.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "app/version.h"
#include "backend.h"
#include "command.h"
#include "progress.h"
#include "relief/base/format.h"
#include "relief/protocols/protocol.h"
#include "relief/protocols/stimulus_export.h"
#include "relief/protocols/stimulus_generate.h"
#include "relief/protocols/stimulus_manifest.h"
#include "relief/protocols/stimulus_render.h"
#include "relief/protocols/stimulus_set.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/texture.h"
#include "render_flags.h"
#include "util.h"

namespace relief::app {
namespace {

namespace fs = std::filesystem;

struct StimuliFlags {
  std::string protocol;
  std::string grid;
  RenderFlags render;  // the values of every grid cell unless the grid varies
  std::string out;
  std::string observer;
  int session = 1;
  std::string levels;
  std::string format = "png";
  ImageFlags image;    // --png-level, --max-memory
  EncodeFlags encode;  // --encode, --bit-depth
  bool force = false;
  int jobs = 0;
  std::string backend = "cpu";
  std::string shard = "1/1";
  std::vector<std::string> merge;
  bool quiet = false;
  std::vector<std::string> exports;  // psychopy, jspsych
  std::string export_prefix;
};

// The grid's keys, in the order they are documented.
const std::vector<std::string> kGridKeys = {
    "mode",          "s",        "theta",    "phi",       "texture",
    "object",        "size",     "fiducial", "profile",   "roughness",
    "texture_scale", "offset_x", "offset_y", "background"};
const std::vector<std::string> kNumericKeys = {
    "s",        "theta",    "phi",       "roughness", "texture_scale",
    "offset_x", "offset_y", "background"};
// The flags of the grid's base values (only with --grid).
const std::vector<std::string> kGridFlags = {
    "--texture",       "--object", "--mode",      "--s",       "--theta",
    "--phi",           "--size",   "--fiducial",  "--profile", "--roughness",
    "--texture-scale", "--offset", "--background"};

bool Contains(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

std::string Join(const std::vector<std::string>& v, const std::string& sep) {
  std::string out;
  for (size_t i = 0; i < v.size(); ++i) {
    if (i > 0) out += sep;
    out += v[i];
  }
  return out;
}

// The shortest text that reads back as `x`.
std::string Shortest(double x) { return FormatShortest(x); }

std::vector<std::string> SplitOn(const std::string& text, char sep) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const size_t end = text.find(sep, start);
    parts.push_back(text.substr(start, end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return parts;
}

// --- Signals: the first SIGINT or SIGTERM asks the run to stop cleanly (the
// manifest is written, no new render starts); a second one kills as usual.

std::atomic<bool> g_cancel{false};

extern "C" void OnStopSignal(int) { g_cancel.store(true); }

class StopSignals {
 public:
  StopSignals() {
    struct sigaction action {};
    action.sa_handler = OnStopSignal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESETHAND;
    sigaction(SIGINT, &action, &old_int_);
    sigaction(SIGTERM, &action, &old_term_);
  }
  ~StopSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

// --- The grid.

struct GridAxis {
  std::string key;
  std::vector<std::string> values;  // canonical text of each value
};

// Sets grid key `key` of `f` to `value` (canonical text).
void ApplyGridValue(const std::string& key, const std::string& value,
                    RenderFlags* f) {
  auto number = [&value] {
    double v = 0;  // canonical text: always a number for numeric keys
    std::from_chars(value.data(), value.data() + value.size(), v);
    return v;
  };
  if (key == "mode") f->mode = value;
  if (key == "s") f->s = number();
  if (key == "theta") f->theta = number();
  if (key == "phi") f->phi = number();
  if (key == "texture") f->texture = value;
  if (key == "object") f->object = value;
  if (key == "size") f->size = value;
  if (key == "fiducial") f->fiducial = value;
  if (key == "profile") f->profile = value;
  if (key == "roughness") f->roughness = number();
  if (key == "texture_scale") f->texture_scale = number();
  if (key == "background") f->background = number();
  if (key == "offset_x" || key == "offset_y") {
    double x = 0, y = 0;
    if (!f->offset.empty()) ParsePair(f->offset, "--offset", &x, &y);
    (key == "offset_x" ? x : y) = number();
    f->offset = Shortest(x) + "," + Shortest(y);
  }
}

// A whole number of texels for an offset; throws naming `name`.
int WholeTexels(double v, const std::string& name) {
  if (!(std::fabs(v) <= 1e9) || v != std::floor(v)) {
    throw UsageError(name + " " + Shortest(v) +
                     " is not a whole number of texels in [-1e9, 1e9]");
  }
  return static_cast<int>(v);
}

// The spec of a grid cell (or of the flags alone). `prefix` starts the names
// in messages ("--" for flags, "" inside the grid). The size is 0 x 0 when
// not given (resolved later). Throws UsageError.
protocols::StimulusSpec SpecOfFlags(const RenderFlags& f,
                                    const std::string& prefix) {
  protocols::StimulusSpec spec;
  const std::optional<stimuli::Mode> mode = stimuli::ParseMode(f.mode);
  if (!mode || !stimuli::IsShadingModel(*mode)) {
    throw UsageError(prefix + "mode '" + f.mode +
                     "' is not warp, diffuse, blackshot or 2.5d");
  }
  spec.mode = *mode;
  if (f.texture.empty()) throw UsageError(prefix + "texture is empty");
  spec.texture = f.texture;
  if (f.texture.rfind("builtin:", 0) == 0) {
    const std::vector<std::string> names = stimuli::BuiltinTextureNames();
    if (!Contains(names, f.texture.substr(8))) {
      throw UsageError(prefix + "texture '" + f.texture +
                       "' is not a built-in texture of this build (" +
                       stimuli::BuiltinTextureList() + ")");
    }
  } else {
    std::error_code ec;
    if (!fs::exists(f.texture, ec)) {
      throw UsageError(prefix + "texture " + f.texture +
                       ": no such file; built-in textures: " +
                       stimuli::BuiltinTextureList());
    }
    spec.texture_file = fs::absolute(f.texture).lexically_normal().string();
  }
  const std::optional<stimuli::ObjectKind> object =
      stimuli::ParseObject(f.object);
  if (!object) {
    throw UsageError(prefix + "object '" + f.object +
                     "' is not plane, cylinder, sphere, torus or an .obj file");
  }
  spec.object = f.object;
  if (*object == stimuli::ObjectKind::kMesh) {
    spec.object_file = fs::absolute(f.object).lexically_normal().string();
  }
  spec.s = spec.mode == stimuli::Mode::k25D ? f.s : 0.0;
  if (!(f.s >= 0 && f.s <= 1)) {
    throw UsageError(prefix + "s = " + Shortest(f.s) + " is outside [0, 1]");
  }
  spec.theta_deg = f.theta;
  spec.phi_deg = f.phi;
  spec.width_px = 0;
  spec.height_px = 0;
  if (!f.size.empty()) {
    ParseSize(f.size, prefix + "size", &spec.width_px, &spec.height_px);
  }
  if (!f.offset.empty()) {
    double x = 0, y = 0;
    ParsePair(f.offset, prefix + "offset", &x, &y);
    spec.offset_x = WholeTexels(x, prefix + "offset");
    spec.offset_y = WholeTexels(y, prefix + "offset");
  }
  spec.texture_scale = f.texture_scale;
  std::string why;
  const std::optional<stimuli::Fiducial> fiducial =
      stimuli::ParseFiducial(f.fiducial, &why);
  if (!fiducial) {
    throw UsageError(prefix.empty() ? why : prefix + "fiducial: " + why);
  }
  spec.fiducial = *fiducial;
  const std::optional<stimuli::Profile> profile =
      stimuli::ParseProfile(f.profile);
  if (!profile) {
    throw UsageError(prefix + "profile '" + f.profile +
                     "' is not paper or smooth");
  }
  spec.profile = *profile;
  spec.roughness = f.roughness;
  spec.background = f.background;
  // Everything else the renderer checks (naming the value).
  protocols::StimulusSpec sized = spec;
  if (sized.width_px == 0) sized.width_px = sized.height_px = 1;
  if (const Status s = protocols::MapStimulus(sized).status(); !s.ok()) {
    throw UsageError(s.message());
  }
  return spec;
}

// Parses --grid: KEY=VALUES;KEY=VALUES..., VALUES comma-separated, numbers
// also as lo:hi:step. Every value is checked on the base flags, so that an
// error names the part it is in.
std::vector<GridAxis> ParseGrid(const std::string& text,
                                const RenderFlags& base) {
  std::vector<GridAxis> axes;
  std::vector<std::string> parts = SplitOn(text, ';');
  if (parts.size() > 1 && parts.back().empty()) parts.pop_back();
  for (const std::string& part : parts) {
    const std::string where = "--grid '" + part + "'";
    const size_t eq = part.find('=');
    if (part.empty()) throw UsageError("--grid: an empty part (';;')");
    if (eq == std::string::npos) {
      throw UsageError(
          where + ": not KEY=VALUES (keys: " + Join(kGridKeys, ", ") + ")");
    }
    GridAxis axis;
    axis.key = part.substr(0, eq);
    const std::string values = part.substr(eq + 1);
    if (!Contains(kGridKeys, axis.key)) {
      throw UsageError(where + ": unknown key '" + axis.key +
                       "' (keys: " + Join(kGridKeys, ", ") + ")");
    }
    for (const GridAxis& a : axes) {
      if (a.key == axis.key) {
        throw UsageError(where + ": key '" + axis.key + "' given twice");
      }
    }
    if (values.empty()) throw UsageError(where + ": no values");
    if (Contains(kNumericKeys, axis.key)) {
      for (double v : ParseNumberList(values, "--grid " + axis.key)) {
        axis.values.push_back(Shortest(v));
      }
    } else {
      axis.values = SplitOn(values, ',');
    }
    for (const std::string& v : axis.values) {
      if (v.empty()) throw UsageError(where + ": an empty value");
      if (std::count(axis.values.begin(), axis.values.end(), v) > 1) {
        throw UsageError(where + ": value '" + v + "' given twice");
      }
      RenderFlags f = base;
      ApplyGridValue(axis.key, v, &f);
      try {
        SpecOfFlags(f, "");
      } catch (const UsageError& e) {
        throw UsageError(where + ": " + e.what());
      }
    }
    axes.push_back(std::move(axis));
  }
  return axes;
}

// The canonical text of the grid: KEY=V,V;... with numbers in shortest form.
std::string GridText(const std::vector<GridAxis>& axes) {
  std::vector<std::string> parts;
  for (const GridAxis& a : axes)
    parts.push_back(a.key + "=" + Join(a.values, ","));
  return Join(parts, ";");
}

// The size a spec without one gets: the texture's for the plane (the plane
// contract), 512 x 512 otherwise.
void ResolveSize(protocols::StimulusSpec* spec) {
  if (spec->width_px > 0) return;
  protocols::StimulusSpec sized = *spec;
  sized.width_px = sized.height_px = 1;
  Result<protocols::MappedStimulus> result = protocols::MapStimulus(sized);
  if (!result.ok()) throw UsageError(result.status().message());
  protocols::MappedStimulus& mapped = *result;
  mapped.options.scene.width = mapped.options.scene.height = 0;
  if (mapped.options.scene.object == stimuli::ObjectKind::kPlane) {
    std::string why;
    const stimuli::TexturePtr texture =
        stimuli::LoadTexture(mapped.texture_source, {}, &why);
    if (!texture) throw UsageError(why);
    stimuli::Renderer::ResolveSize(mapped.options.scene, *texture,
                                   &spec->width_px, &spec->height_px);
  } else {
    spec->width_px = spec->height_px = 512;
  }
}

// The stimuli of --grid: the cells of the product of its axes (the first
// key outermost), each on the base flags; cells that draw the same image
// share it.
std::vector<protocols::StimulusItem> GridStimuli(
    const std::vector<GridAxis>& axes, const RenderFlags& base) {
  size_t cells = 1;
  for (const GridAxis& a : axes) {
    cells *= a.values.size();
    if (cells > 1000000) {
      throw UsageError("--grid: more than 1000000 cells");
    }
  }
  protocols::StimulusCollector collector;
  std::vector<size_t> at(axes.size(), 0);
  for (size_t cell = 1; cell <= cells; ++cell) {
    RenderFlags f = base;
    for (size_t k = 0; k < axes.size(); ++k) {
      ApplyGridValue(axes[k].key, axes[k].values[at[k]], &f);
    }
    protocols::StimulusSpec spec = SpecOfFlags(f, "--grid cell: ");
    ResolveSize(&spec);
    collector.Add(spec, static_cast<int>(cell), "", 0);
    // The odometer: the last axis turns fastest.
    for (size_t k = axes.size(); k-- > 0;) {
      if (++at[k] < axes[k].values.size()) break;
      at[k] = 0;
    }
  }
  return collector.Take();
}

// --- The protocol.

std::vector<protocols::StimulusItem> ProtocolItems(
    const StimuliFlags& flags, const protocols::Protocol& protocol) {
  protocols::StimulusSetOptions options;
  options.observer = flags.observer;
  options.session = flags.session;
  if (!flags.levels.empty()) {
    if (protocol.design != protocols::DesignType::kStaircase) {
      throw UsageError(
          "--levels is for staircase designs; " + flags.protocol + " is a " +
          std::string(protocols::DesignName(protocol.design)) + " design");
    }
    options.staircase_levels = ParseNumberList(flags.levels, "--levels");
  }
  Result<std::vector<protocols::StimulusItem>> items =
      protocols::ProtocolStimuli(protocol, options);
  if (!items.ok()) throw UsageError(items.status().message());
  for (const protocols::StimulusItem& item : *items) {
    if (const Status s = protocols::CheckRenderable(item.spec); !s.ok()) {
      throw UsageError(flags.protocol + ": " + s.message());
    }
  }
  return std::move(items).value();
}

int RunMerge(const StimuliFlags& flags) {
  const std::string out = flags.out.empty() ? flags.merge.front() : flags.out;
  const protocols::MergeSummary summary =
      protocols::MergeShardManifests(flags.merge, out);
  if (!summary.error.empty()) {
    if (summary.input_error) throw UsageError("--merge: " + summary.error);
    std::fprintf(stderr, "relief stimuli: --merge: %s\n",
                 summary.error.c_str());
    return 1;
  }
  if (!flags.quiet) {
    std::printf("%d shards, %d stimuli (%d images copied) -> %s\n",
                summary.shards, summary.rows, summary.copied,
                summary.manifest_path.c_str());
  }
  return 0;
}

// --- Exports for other presenters.

// --encode display: the transfer relief run applies for `protocol`
// (DisplayTransfer::FromDisplay): its calibration table, else its gamma,
// else the identity (linear).
stimuli::ImageEncoding DisplayEncoding(const protocols::Protocol& protocol,
                                       const std::string& path) {
  const protocols::DisplaySettings& d = protocol.display;
  if (!d.calibration.empty()) {
    return stimuli::ImageEncoding::Calibration(d.calibration,
                                               path + " [display]");
  }
  if (d.gamma) return stimuli::ImageEncoding::Gamma(*d.gamma);
  return stimuli::ImageEncoding::Linear();
}

// The --export formats, checked against the other flags.
std::vector<protocols::ExportFormat> ExportFormats(CLI::App* app,
                                                   const StimuliFlags& flags) {
  std::vector<protocols::ExportFormat> formats;
  for (const std::string& name : flags.exports) {
    const std::optional<protocols::ExportFormat> format =
        protocols::ParseExportFormat(name);
    if (!format) {
      throw UsageError("--export '" + name + "' is not psychopy or jspsych");
    }
    if (std::find(formats.begin(), formats.end(), *format) == formats.end()) {
      formats.push_back(*format);
    }
  }
  if (formats.empty()) {
    if (app->get_option("--export-prefix")->count() > 0) {
      throw UsageError("--export-prefix is only used with --export");
    }
    return formats;
  }
  if (flags.protocol.empty()) {
    throw UsageError("--export needs a PROTOCOL (its conditions and trials)");
  }
  if (flags.shard != "1/1") {
    throw UsageError(
        "--export needs the whole set: run it without --shard (after "
        "--merge, into the merged folder)");
  }
  return formats;
}

int WriteExports(const StimuliFlags& flags, const protocols::Protocol& protocol,
                 const std::vector<protocols::StimulusItem>& items,
                 const std::vector<protocols::ExportFormat>& formats,
                 const stimuli::ImageEncoding& encoding) {
  protocols::ExportOptions options;
  options.encoding = encoding;
  options.out_dir = flags.out;
  options.image_extension = flags.format;
  options.path_prefix = flags.export_prefix;
  options.observer = flags.observer;
  options.session = flags.session;
  if (!flags.levels.empty()) {
    options.staircase_levels = ParseNumberList(flags.levels, "--levels");
  }
  options.software_version = std::string(kVersion);
  for (const protocols::ExportFormat format : formats) {
    const Result<std::vector<std::string>> written =
        protocols::ExportStimulusSet(protocol, items, format, options);
    if (!written.ok()) {
      if (written.status().code() == StatusCode::kInvalidInput) {
        throw UsageError(written.status().message());
      }
      std::fprintf(stderr, "relief stimuli: --export %s: %s\n",
                   std::string(protocols::ExportFormatName(format)).c_str(),
                   written.status().message().c_str());
      return 1;
    }
    if (!flags.quiet) {
      for (const std::string& path : *written) {
        std::printf("--export %s -> %s\n",
                    std::string(protocols::ExportFormatName(format)).c_str(),
                    path.c_str());
      }
    }
  }
  return 0;
}

// The flags that belong to another kind of run than the one asked for.
void CheckFlagsOfRun(CLI::App* app, const StimuliFlags& flags) {
  const bool merging = !flags.merge.empty();
  const bool gridding = !flags.grid.empty();
  const bool protocol_given = !flags.protocol.empty();
  if (merging + gridding + protocol_given != 1) {
    throw UsageError(
        "give a PROTOCOL, --grid SPEC or --merge DIR... (exactly one)");
  }
  if (!gridding) {
    for (const std::string& name : kGridFlags) {
      if (app->get_option(name)->count() > 0) {
        throw UsageError(name + " is only used with --grid");
      }
    }
  }
  if (!protocol_given) {
    for (const char* name : {"--observer", "--session", "--levels"}) {
      if (app->get_option(name)->count() > 0) {
        throw UsageError(std::string(name) + " is only used with a PROTOCOL");
      }
    }
  } else if (app->get_option("--session")->count() > 0 &&
             flags.observer.empty()) {
    throw UsageError("--session needs --observer");
  }
  if (merging) {
    for (const char* name : {"--force", "--jobs", "--backend", "--shard",
                             "--format", "--encode", "--bit-depth"}) {
      if (app->get_option(name)->count() > 0) {
        throw UsageError(std::string(name) + " is not used with --merge");
      }
    }
  }
}

// The generation options of the flags (checked).
protocols::GenerateOptions GenerateOptionsOf(const StimuliFlags& flags) {
  ApplyImageFlags(flags.image);
  protocols::GenerateOptions options;
  options.png_level = flags.image.png_level;
  const Result<protocols::Shard> shard = protocols::ParseShard(flags.shard);
  if (!shard.ok()) throw UsageError(shard.status().message());
  options.shard = *shard;
  options.backend = BackendFor(flags.backend);
  options.backend_name = flags.backend;
  options.out_dir = flags.out;
  options.format = flags.format;
  options.force = flags.force;
  // A GL context serves one thread at a time: one job.
  options.jobs = BackendIsSerial(flags.backend) ? 1 : flags.jobs;
  options.software_version = std::string(kVersion);
  // --encode display: the protocol's own transfer, set once it is loaded.
  const bool display_encoding = flags.encode.encode == "display";
  if (display_encoding && flags.protocol.empty()) {
    throw UsageError(
        "--encode display needs a PROTOCOL (its [display] gamma or "
        "calibration table)");
  }
  EncodeFlags encode = flags.encode;
  if (display_encoding) encode.encode.clear();
  options.encoding = ParseEncodeFlags(encode, flags.format);
  options.bit_depth = flags.encode.bit_depth;
  std::string why;
  if (!options.IsValid(&why)) throw UsageError(why);
  return options;
}

// The stimuli of --grid, and its generator description.
std::vector<protocols::StimulusItem> GridItems(
    const StimuliFlags& flags, protocols::GenerateOptions* options) {
  SpecOfFlags(flags.render, "--");  // the base values, named as flags
  const std::vector<GridAxis> axes = ParseGrid(flags.grid, flags.render);
  const RenderFlags& b = flags.render;
  options->generator = {{"source", "grid"},
                        {"grid", GridText(axes)},
                        {"texture", b.texture},
                        {"object", b.object},
                        {"mode", b.mode},
                        {"s", Shortest(b.s)},
                        {"theta", Shortest(b.theta)},
                        {"phi", Shortest(b.phi)},
                        {"size", b.size.empty() ? "default" : b.size},
                        {"fiducial", b.fiducial},
                        {"profile", b.profile},
                        {"roughness", Shortest(b.roughness)},
                        {"texture_scale", Shortest(b.texture_scale)},
                        {"offset", b.offset.empty() ? "0,0" : b.offset},
                        {"background", Shortest(b.background)}};
  return GridStimuli(axes, flags.render);
}

// The stimuli of the protocol, and its generator description; the
// protocol into *exported when `exports` are asked for. False (with the
// diagnostics on stderr) when the protocol does not load.
bool ProtocolStimuli(const StimuliFlags& flags,
                     const std::vector<protocols::ExportFormat>& exports,
                     protocols::GenerateOptions* options,
                     std::vector<protocols::StimulusItem>* items,
                     std::optional<protocols::Protocol>* exported) {
  const protocols::LoadResult loaded = protocols::LoadProtocol(flags.protocol);
  if (!loaded.ok()) {
    for (const protocols::Diagnostic& d : loaded.diagnostics) {
      std::fprintf(stderr, "%s\n", d.ToString().c_str());
    }
    return false;
  }
  const protocols::Protocol& protocol = *loaded.protocol;
  if (!exports.empty()) {
    protocols::ExportOptions check;
    check.observer = flags.observer;
    const Status exportable = protocols::CheckExportable(protocol, check);
    if (!exportable.ok()) throw UsageError(exportable.message());
    *exported = protocol;
  }
  *items = ProtocolItems(flags, protocol);
  // --encode display: the protocol's own transfer.
  if (flags.encode.encode == "display") {
    options->encoding = DisplayEncoding(protocol, flags.protocol);
    std::string why;
    if (!options->IsValid(&why)) throw UsageError(why);
  }
  std::vector<std::string> levels;
  for (double v : protocols::StaircaseCandidateLevels(
           protocol, flags.levels.empty()
                         ? std::vector<double>{}
                         : ParseNumberList(flags.levels, "--levels"))) {
    levels.push_back(Shortest(v));
  }
  options->generator = {
      {"source", "protocol"},
      {"protocol_sha256", protocol.sha256},
      {"task", protocol.experiment.task},
      {"policy", flags.observer.empty() ? "conditions" : "session"},
      {"observer", flags.observer.empty() ? "n/a" : flags.observer},
      {"session",
       flags.observer.empty() ? "n/a" : std::to_string(flags.session)},
      {"staircase_levels", levels.empty() ? "n/a" : Join(levels, ",")}};
  return true;
}

// Renders the stimuli with a progress bar (interruptible); the exit status
// with its line: 0 done, 130 interrupted, 1 internal failure (bad input
// throws UsageError).
int Generate(const StimuliFlags& flags,
             const std::vector<protocols::StimulusItem>& items,
             protocols::GenerateOptions options) {
  ProgressBar bar("relief stimuli");
  options.progress = [&bar](const protocols::GenerateProgress& p) {
    bar.Update(p.done, p.to_render, p.elapsed_s);
  };
  g_cancel.store(false);
  options.cancel = &g_cancel;
  protocols::GenerateSummary summary;
  {
    StopSignals signals;
    summary = protocols::GenerateStimuli(items, options);
  }
  bar.Finish();
  for (const std::string& w : summary.warnings) WarnOnce(w);
  if (!summary.error.empty()) {
    if (summary.input_error) throw UsageError(summary.error);
    std::fprintf(stderr, "relief stimuli: %s\n", summary.error.c_str());
    return 1;
  }
  std::string scope = std::to_string(summary.total) + " stimuli";
  if (!options.shard.whole()) {
    scope += ", shard " + flags.shard + ": " + std::to_string(summary.in_shard);
  }
  if (summary.cancelled) {
    std::fprintf(stderr,
                 "relief stimuli: interrupted: %d rendered, %d of %d done; %s "
                 "lists them; run again to complete\n",
                 summary.rendered, summary.rendered + summary.up_to_date,
                 summary.in_shard, summary.manifest_path.c_str());
    return 130;
  }
  if (!flags.quiet) {
    std::printf("%s (%s): %d rendered, %d up to date, in %.3f s -> %s\n",
                flags.out.c_str(), scope.c_str(), summary.rendered,
                summary.up_to_date, summary.seconds,
                summary.manifest_path.c_str());
  }
  return 0;
}

int Run(CLI::App* app, const StimuliFlags& flags) {
  CheckFlagsOfRun(app, flags);
  if (!flags.merge.empty()) return RunMerge(flags);
  if (flags.out.empty()) throw UsageError("--out DIR is required");
  const std::vector<protocols::ExportFormat> exports =
      ExportFormats(app, flags);
  protocols::GenerateOptions options = GenerateOptionsOf(flags);
  std::vector<protocols::StimulusItem> items;
  std::optional<protocols::Protocol> exported_protocol;
  if (!flags.grid.empty()) {
    items = GridItems(flags, &options);
  } else if (!ProtocolStimuli(flags, exports, &options, &items,
                              &exported_protocol)) {
    return 2;
  }
  // The encoding and bit depth in the sidecar (only when given, so that the
  // default's sidecar is as it always was).
  if (!options.encoding.is_none()) {
    options.generator.emplace_back("image_encoding", options.encoding.Name());
    if (options.encoding.kind() == stimuli::ImageEncoding::Kind::kCalibration) {
      options.generator.emplace_back("calibration",
                                     options.encoding.TableText());
    }
  }
  if (options.bit_depth != 0) {
    options.generator.emplace_back("bit_depth",
                                   std::to_string(options.bit_depth));
  }
  if (const int status = Generate(flags, items, options); status != 0) {
    return status;
  }
  if (exported_protocol) {
    return WriteExports(flags, *exported_protocol, items, exports,
                        options.encoding);
  }
  return 0;
}

// How the images are written and rendered: format, PNG level, encoding,
// memory, --force, jobs and backend.
void AddRenderingOptions(CLI::App* app, StimuliFlags* flags) {
  app->add_option("--format", flags->format,
                  "image file extension: png, tif, exr, ... (the texture's "
                  "bit depth is kept where the format allows)")
      ->capture_default_str();
  AddPngLevelFlag(app, &flags->image);
  AddEncodeFlags(app, &flags->encode);
  AddMemoryFlag(app, &flags->image);
  app->add_flag("--force", flags->force,
                "render every stimulus, also those that are up to date");
  app->add_option("--jobs", flags->jobs,
                  "concurrent renders, and the most threads they use (0 = "
                  "all cores)")
      ->capture_default_str();
  app->add_option("--backend", flags->backend,
                  "cpu or gl (offscreen OpenGL 3.3; renders with one job)")
      ->capture_default_str();
}

// Shards, their merge, and the files for other presenters.
void AddShardAndExportOptions(CLI::App* app, StimuliFlags* flags) {
  app->add_option("--shard", flags->shard,
                  "render only shard I of N of the set (I/N, e.g. 2/3: the "
                  "stimuli whose content hash is I-1 modulo N); it writes "
                  "manifest-shard-I-of-N.tsv; merge the shards with --merge")
      ->capture_default_str();
  app->add_option("--merge", flags->merge,
                  "merge the shard manifests in these folders into one "
                  "manifest.tsv (refused unless they are all the shards of one "
                  "set)")
      ->expected(1, -1);
  app->add_option(
         "--export", flags->exports,
         "also write files for another presenter (PROTOCOL only, "
         "the whole set): psychopy (a Builder conditions file, "
         "psychopy-conditions.csv, and psychopy-practice.csv), "
         "jspsych (a jsPsych 7 timeline with its preload list, "
         "jspsych-timeline.json and .js); one row per condition and "
         "test placement (staircases: per level too), or with "
         "--observer per trial of that session (psychopy-sub-ID_ses-"
         "N.csv, jspsych-sub-ID_ses-N.json). The images are as --encode "
         "writes them; the jsPsych file says how in image_encoding "
         "(docs/INTEROP.md)")
      ->delimiter(',');
  app->add_option("--export-prefix", flags->export_prefix,
                  "put this in front of every image path of --export (e.g. "
                  "stimuli/ when the experiment file is in the folder above "
                  "DIR); default: the file names, relative to DIR");
}

// The end of `relief stimuli --help`.
constexpr char kStimuliFooter[] =
    "What a protocol generates. Without --observer: every condition's test "
    "and reference at texture offset 0,0, then the practice trials' tests "
    "and references at the practice levels. With --observer ID [--session "
    "N]: every interval of that session's trial list, with its offsets "
    "(generated from the protocol's seed, the observer and the session, as "
    "relief run and relief simulate do); the stimulus hashes then equal the "
    "test_hash and reference_hash of that session's log. Staircases choose "
    "s at run time: their tests are generated at the levels known before "
    "any response (each staircase's first level and, for QUEST placed at "
    "the mode, every grid point), plus --levels. Stimuli that draw the same "
    "image (the same content hash) are rendered once.\n"
    "Skip what is done: a stimulus whose file exists with the same input "
    "hash (spec, texture and mesh file bytes, renderer version, backend, "
    "format, --encode, --bit-depth) in a manifest in DIR is not rendered "
    "again. An image under its "
    "final name is always whole; after an interruption (Ctrl-C: clean "
    "stop; kill) run again to complete the set.\n"
    "The images' values: by default the renderer's linear values "
    "(proportional to the intended luminance, 0 and 1 the display's lowest "
    "and highest), untagged, which relief run shows through the protocol's "
    "gamma or calibration table. For a presenter that sends values to the "
    "screen unchanged (a browser, PsychoPy without a calibrated monitor), "
    "--encode writes what the display must be sent instead, and tags it "
    "(gAMA, sRGB, iCCP). The manifest's statistics are those of the "
    "linear values either way.\n"
    "Exit status: 0 success, 2 bad input, 1 internal error, 130 "
    "interrupted. See protocols/README.md, \"Generating stimuli\".";

}  // namespace

Command AddStimuliCommand(CLI::App& parent) {
  auto flags = std::make_shared<StimuliFlags>();
  CLI::App* app = parent.add_subcommand(
      "stimuli",
      "Render every distinct stimulus of a protocol (or of a parameter grid) "
      "once into a folder, with manifest.tsv; reruns render only what "
      "changed.");
  app->add_option("PROTOCOL", flags->protocol, "protocol TOML file");
  app->add_option("--out", flags->out,
                  "output folder (created if missing); with --merge, where "
                  "the merged manifest goes (default: the first folder)");
  app->add_option("--grid", flags->grid,
                  "a parameter grid instead of a protocol: KEY=V,V,...;"
                  "KEY=...; numbers also as lo:hi:step, e.g. "
                  "'mode=diffuse,2.5d;s=0,0.05,0.09;theta=10:80:10'. Keys: " +
                      Join(kGridKeys, ", ") +
                      "; the other values come from the flags below");
  AddStimulusFlags(app, &flags->render);
  app->add_option("--observer", flags->observer,
                  "generate the exact stimuli (texture offsets included) of "
                  "this observer's session instead of each condition at "
                  "offset 0,0");
  app->add_option("--session", flags->session,
                  "with --observer: the session number")
      ->capture_default_str();
  app->add_option("--levels", flags->levels,
                  "staircase designs: more s levels of the test, e.g. "
                  "0:0.3:0.01 (besides the levels known before any response)");
  AddRenderingOptions(app, flags.get());
  AddShardAndExportOptions(app, flags.get());
  app->add_flag("--quiet", flags->quiet, "print nothing on success");
  app->footer(kStimuliFooter);
  return {app, [app, flags] { return Run(app, *flags); }};
}

}  // namespace relief::app
