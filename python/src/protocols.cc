// Protocols, trial lists, simulated observers and stimulus sets for Python:
// relief.load_protocol, relief.Protocol, relief.simulate,
// relief.generate_stimuli. Each does what its command does (`relief protocol
// check`, `relief simulate`, `relief stimuli`) through the same library
// calls, and returns plain Python data instead of printing.
#include <pybind11/stl.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "app/command.h"
#include "app/render_flags.h"
#include "app/util.h"
#include "app/version.h"
#include "common.h"
#include "relief/base/bids.h"
#include "relief/base/format.h"
#include "relief/protocols/observers.h"
#include "relief/protocols/protocol.h"
#include "relief/protocols/session.h"
#include "relief/protocols/simulate.h"
#include "relief/protocols/stimulus_generate.h"
#include "relief/protocols/stimulus_render.h"
#include "relief/protocols/stimulus_set.h"
#include "relief/protocols/trial_list.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/texture.h"

namespace relief::python {

namespace {

namespace fs = std::filesystem;
namespace pr = relief::protocols;
using ProtocolPtr = std::shared_ptr<pr::Protocol>;

std::string Shortest(double x) { return FormatShortest(x); }

py::object Duration(const std::optional<pr::Duration>& d) {
  if (!d) return py::none();
  py::dict out;
  out["unit"] =
      d->unit == pr::Duration::Unit::kFrames ? "frames" : "milliseconds";
  out["value"] = d->value;
  return out;
}

py::dict Settings(const pr::Protocol& p) {
  py::dict experiment;
  experiment["task"] = p.experiment.task;
  experiment["description"] = p.experiment.description;
  experiment["seed"] = p.experiment.seed;
  experiment["question"] = p.experiment.question;

  py::dict design;
  design["type"] = std::string(pr::DesignName(p.design));
  design["repetitions"] = p.repetitions;
  design["blocks"] = p.blocks;
  design["guess_rate"] = p.guess_rate;
  design["test_mode"] = std::string(stimuli::ModeName(p.test_mode));
  design["reference_mode"] = std::string(stimuli::ModeName(p.reference_mode));
  design["reference_s"] = p.reference_s;
  design["break_every"] = p.break_every;
  py::list paired;
  for (stimuli::Mode mode : p.paired_modes) {
    paired.append(std::string(stimuli::ModeName(mode)));
  }
  design["paired_modes"] = paired;
  if (p.design == pr::DesignType::kStaircase) {
    const pr::StaircaseSettings& s = p.staircase;
    py::dict sc;
    sc["method"] = std::string(pr::StaircaseMethodName(s.method));
    sc["start"] = s.start;
    sc["min"] = s.min;
    sc["max"] = s.max;
    sc["max_trials"] = s.max_trials;
    sc["min_trials"] = s.min_trials;
    sc["up"] = s.up;
    sc["down"] = s.down;
    sc["step_sizes"] = s.step_sizes;
    sc["step_type"] = std::string(pr::StepTypeName(s.step_type));
    sc["max_reversals"] = s.max_reversals;
    sc["quest_family"] = s.quest_family;
    sc["quest_beta"] = s.quest_beta;
    sc["quest_lapse"] = s.quest_lapse;
    sc["prior_sd"] = s.prior_sd;
    sc["grid_points"] = s.grid_points;
    sc["stop_sd"] = s.stop_sd;
    design["staircase"] = sc;
  }

  py::dict factors;
  factors["s"] = p.factors.s;
  factors["theta_deg"] = p.factors.theta_deg;
  factors["phi_deg"] = p.factors.phi_deg;
  factors["object"] = p.factors.object;
  factors["texture"] = p.factors.texture;

  py::dict stimulus;
  stimulus["width_px"] = p.stimulus.width_px;
  stimulus["height_px"] = p.stimulus.height_px;
  stimulus["gap_px"] = p.stimulus.gap_px;
  stimulus["texture_scale"] = p.stimulus.texture_scale;
  stimulus["fiducial"] = stimuli::FiducialName(p.stimulus.fiducial);
  stimulus["profile"] = std::string(stimuli::ProfileName(p.stimulus.profile));
  stimulus["roughness"] = p.stimulus.roughness;
  stimulus["offset_range"] = p.stimulus.offset_range;
  stimulus["layout"] = std::string(pr::LayoutName(p.layout));

  py::dict timing;
  timing["fixation"] = Duration(p.timing.fixation);
  timing["stimulus"] = Duration(p.timing.stimulus);
  timing["isi"] = Duration(p.timing.isi);
  timing["iti"] = Duration(p.timing.iti);
  timing["response_timeout"] = Duration(p.timing.response_timeout);

  py::dict response;
  response["keys"] = p.response.keys;
  response["pause_key"] = p.response.pause_key;

  py::dict practice;
  practice["trials"] = p.practice.trials;
  practice["s"] = p.practice.s;

  py::dict display;
  display["background"] = p.display.background;
  display["gamma"] = OptionalNumber(p.display.gamma);
  display["calibration"] = p.display.calibration;
  display["refresh_hz"] = p.display.refresh_hz;
  display["dither_bits"] = p.display.dither_bits;

  py::dict out;
  out["schema"] = p.schema;
  out["experiment"] = experiment;
  out["design"] = design;
  out["factors"] = factors;
  out["stimulus"] = stimulus;
  out["timing"] = timing;
  out["response"] = response;
  out["practice"] = practice;
  out["display"] = display;
  return out;
}

py::list ConditionList(const pr::Protocol& p) {
  py::list list;
  for (const pr::Condition& c : pr::Conditions(p)) {
    py::dict d;
    d["condition"] = c.index;
    d["object"] = c.object;
    d["texture"] = c.texture;
    d["theta_deg"] = c.theta_deg;
    d["phi_deg"] = c.phi_deg;
    d["s"] = OptionalNumber(c.s);
    d["test_mode"] = std::string(stimuli::ModeName(c.test_mode));
    d["reference_mode"] = std::string(stimuli::ModeName(c.reference_mode));
    list.append(d);
  }
  return list;
}

py::list TrackList(const pr::Protocol& p) {
  py::list list;
  for (const pr::Track& t : pr::Tracks(p)) {
    py::dict d;
    d["staircase"] = t.id;
    d["condition"] = t.condition;
    d["start"] = t.start;
    list.append(d);
  }
  return list;
}

uint64_t CheckedSessionSeed(const pr::Protocol& p, const std::string& observer,
                            int session) {
  if (!IsBidsLabel(observer)) {
    throw InputError("observer '" + observer +
                     "' is not a BIDS label (1 to 64 letters and digits)");
  }
  if (session < 1) {
    throw InputError("session " + std::to_string(session) + " is not >= 1");
  }
  return pr::SessionSeed(p.experiment.seed, observer, session);
}

py::list TrialListOf(const pr::Protocol& p, const std::string& observer,
                     int session) {
  const pr::TrialList trials =
      pr::GenerateTrialList(p, CheckedSessionSeed(p, observer, session));
  const std::vector<pr::Track> tracks = pr::Tracks(p);
  const bool sequential = p.layout == pr::Layout::kSequential;
  py::list list;
  for (const pr::PlannedTrial& t : trials.trials) {
    py::dict d;
    d["slot"] = t.slot;
    d["block"] = t.block;
    d["practice"] = t.practice;
    d["condition"] = t.condition;
    d["staircase"] = t.track >= 0 && size_t(t.track) < tracks.size()
                         ? py::object(py::str(tracks[size_t(t.track)].id))
                         : py::object(py::none());
    d["s"] = OptionalNumber(t.s);
    d["test_side"] = t.test_interval == 0 ? (sequential ? "first" : "left")
                                          : (sequential ? "second" : "right");
    d["test_offset_x"] = t.test_offset.x;
    d["test_offset_y"] = t.test_offset.y;
    d["reference_offset_x"] = t.reference_offset.x;
    d["reference_offset_y"] = t.reference_offset.y;
    list.append(d);
  }
  return list;
}

ProtocolPtr LoadProtocolFile(const std::string& path) {
  pr::LoadResult loaded;
  {
    py::gil_scoped_release release;
    loaded = pr::LoadProtocol(path);
  }
  if (!loaded.ok()) {
    std::vector<std::string> lines;
    for (const pr::Diagnostic& d : loaded.diagnostics) {
      lines.push_back(d.ToString());
    }
    throw ProtocolError(std::move(lines));
  }
  return std::make_shared<pr::Protocol>(std::move(*loaded.protocol));
}

// --- relief simulate

std::string ObserverLabel(int index) {
  char label[32];
  std::snprintf(label, sizeof(label), "sim%02d", index);
  return label;
}

py::list Simulate(const pr::Protocol& protocol, const std::string& model_spec,
                  int observers, const std::string& data,
                  std::optional<int> session, bool resume) {
  const pr::ModelParse model = pr::ParseObserverModel(model_spec);
  if (!model.model) throw InputError("--model: " + model.error);
  if (observers < 1 || observers > 999) {
    throw InputError("--observers: " + std::to_string(observers) +
                     " not in [1 - 999]");
  }
  if (session && (*session < 1 || *session > 1000000)) {
    throw InputError("--session: " + std::to_string(*session) +
                     " not in [1 - 1000000]");
  }
  std::unique_ptr<pr::StimulusRenderer> renderer;
  std::unique_ptr<pr::RenderedContrast> measure;
  if (model.model->kind == pr::ObserverModel::Kind::kContrast) {
    py::gil_scoped_release release;
    app::RequireRenderable(protocol,
                           "--model contrast: " + protocol.file + ": ");
    renderer = std::make_unique<pr::StimulusRenderer>();
    measure = std::make_unique<pr::RenderedContrast>(renderer.get());
  }
  py::list results;
  for (int i = 1; i <= observers; ++i) {
    pr::SimulateOptions options;
    options.measure = measure.get();
    if (measure) {
      options.session.renderer = "relief::stimuli cpu renderer, version " +
                                 std::to_string(stimuli::kRendererVersion) +
                                 ", mapping version " +
                                 std::to_string(pr::kStimulusMappingVersion);
    }
    options.observer_index = i;
    options.session.observer = ObserverLabel(i);
    options.session.data_dir = data;
    options.session.software_version = app::kVersion;
    if (session) options.session.session = *session;
    py::dict row;
    row["observer"] = options.session.observer;
    if (resume) {
      const std::vector<int> existing = pr::ExistingSessions(
          data, options.session.observer, protocol.experiment.task);
      const int target =
          session ? *session : (existing.empty() ? 0 : existing.back());
      const bool exists =
          target > 0 &&
          std::find(existing.begin(), existing.end(), target) != existing.end();
      if (exists && pr::SessionCompleted(data, options.session.observer, target,
                                         protocol.experiment.task)) {
        row["session"] = target;
        row["skipped"] = true;
        row["completed"] = true;
        results.append(row);
        continue;
      }
      options.session.resume = exists;
    }
    pr::SimulateSummary summary;
    {
      py::gil_scoped_release release;
      summary = pr::SimulateSession(protocol, *model.model, options);
    }
    if (measure && !measure->first_error().empty()) {
      throw InternalError("cannot render a stimulus: " +
                          measure->first_error());
    }
    if (!summary.error.empty()) {
      if (summary.input_error) throw InputError(summary.error);
      throw InternalError(summary.error);
    }
    row["session"] = summary.session;
    row["skipped"] = false;
    row["run"] = summary.run;
    row["trials"] = summary.trials_total;
    row["trials_this_run"] = summary.trials_this_run;
    row["completed"] = summary.completed;
    row["log"] = summary.paths.log_tsv;
    row["sidecar"] = summary.paths.sidecar_json;
    row["session_json"] = summary.paths.session_json;
    row["trial_list"] = summary.paths.trial_list_tsv;
    results.append(row);
  }
  return results;
}

// --- relief stimuli

// The renderer's flags of a stimulus given as keyword values (the keys of
// `relief stimuli --grid`), and its offsets.
app::RenderFlags StimulusFlags(const py::dict& values, double* offset_x,
                               double* offset_y) {
  // The renderer's flags a stimulus takes (offset_x and offset_y aside).
  static const std::set<std::string> kSpecKeys = {
      "mode",    "s",         "theta",         "phi",
      "texture", "object",    "size",          "fiducial",
      "profile", "roughness", "texture_scale", "background"};
  app::RenderFlags f;
  for (const auto& [key_handle, value] : values) {
    const std::string key = py::str(key_handle);
    if (key == "offset_x") {
      *offset_x = value.cast<double>();
    } else if (key == "offset_y") {
      *offset_y = value.cast<double>();
    } else if (!kSpecKeys.count(key) || !SetRenderFlag(key, value, &f)) {
      throw InputError(
          "unknown stimulus key '" + key +
          "' (keys: mode, s, theta, phi, texture, object, size, fiducial, "
          "profile, roughness, texture_scale, offset_x, offset_y, "
          "background)");
    }
  }
  return f;
}

// The texture and the object of `f` into `spec`, checked.
void SetTextureAndObject(const app::RenderFlags& f, pr::StimulusSpec* spec) {
  if (f.texture.empty()) throw InputError("texture is empty");
  spec->texture = f.texture;
  if (f.texture.rfind("builtin:", 0) == 0) {
    const std::vector<std::string> names = stimuli::BuiltinTextureNames();
    if (std::find(names.begin(), names.end(), f.texture.substr(8)) ==
        names.end()) {
      throw InputError("texture '" + f.texture +
                       "' is not a built-in texture of this build (" +
                       stimuli::BuiltinTextureList() + ")");
    }
  } else {
    spec->texture_file = fs::absolute(f.texture).lexically_normal().string();
  }
  const std::optional<stimuli::ObjectKind> object =
      stimuli::ParseObject(f.object);
  if (!object) {
    throw InputError("object '" + f.object +
                     "' is not plane, cylinder, sphere, torus or an .obj file");
  }
  spec->object = f.object;
  if (*object == stimuli::ObjectKind::kMesh) {
    spec->object_file = fs::absolute(f.object).lexically_normal().string();
  }
}

// Checks `spec` as the renderer maps it and gives it its size when it has
// none: the texture's for the plane (the plane contract), else 512².
void MapAndSize(pr::StimulusSpec* spec) {
  pr::StimulusSpec sized = *spec;
  if (sized.width_px == 0) sized.width_px = sized.height_px = 1;
  Result<pr::MappedStimulus> result = pr::MapStimulus(sized);
  if (!result.ok()) throw InputError(result.status().message());
  pr::MappedStimulus& mapped = *result;
  if (spec->width_px == 0) {
    if (mapped.options.scene.object == stimuli::ObjectKind::kPlane) {
      std::string why;
      const stimuli::TexturePtr texture =
          stimuli::LoadTexture(mapped.texture_source, {}, &why);
      if (!texture) throw InputError(why);
      mapped.options.scene.width = mapped.options.scene.height = 0;
      stimuli::Renderer::ResolveSize(mapped.options.scene, *texture,
                                     &spec->width_px, &spec->height_px);
    } else {
      spec->width_px = spec->height_px = 512;
    }
  }
}

// The spec of one stimulus given as keyword values (the keys of `relief
// stimuli --grid`), checked as `relief stimuli` checks a grid cell.
pr::StimulusSpec SpecOf(const py::dict& values) {
  double offset_x = 0, offset_y = 0;
  const app::RenderFlags f = StimulusFlags(values, &offset_x, &offset_y);
  pr::StimulusSpec spec;
  const std::optional<stimuli::Mode> mode = stimuli::ParseMode(f.mode);
  if (!mode || !stimuli::IsShadingModel(*mode)) {
    throw InputError("mode '" + f.mode +
                     "' is not warp, diffuse, blackshot or 2.5d");
  }
  spec.mode = *mode;
  SetTextureAndObject(f, &spec);
  if (!(f.s >= 0 && f.s <= 1)) {
    throw InputError("s = " + Shortest(f.s) + " is outside [0, 1]");
  }
  spec.s = spec.mode == stimuli::Mode::k25D ? f.s : 0.0;
  spec.theta_deg = f.theta;
  spec.phi_deg = f.phi;
  spec.width_px = spec.height_px = 0;
  if (!f.size.empty()) {
    app::ParseSize(f.size, "size", &spec.width_px, &spec.height_px);
  }
  for (double v : {offset_x, offset_y}) {
    if (!(std::fabs(v) <= 1e9) || v != std::floor(v)) {
      throw InputError("offset " + Shortest(v) +
                       " is not a whole number of texels in [-1e9, 1e9]");
    }
  }
  spec.offset_x = int(offset_x);
  spec.offset_y = int(offset_y);
  spec.texture_scale = f.texture_scale;
  std::string why;
  const std::optional<stimuli::Fiducial> fiducial =
      stimuli::ParseFiducial(f.fiducial, &why);
  if (!fiducial) throw InputError(why);
  spec.fiducial = *fiducial;
  const std::optional<stimuli::Profile> profile =
      stimuli::ParseProfile(f.profile);
  if (!profile) {
    throw InputError("profile '" + f.profile + "' is not paper or smooth");
  }
  spec.profile = *profile;
  spec.roughness = f.roughness;
  spec.background = f.background;
  MapAndSize(&spec);
  return spec;
}

py::dict Generate(const py::object& specs, const ProtocolPtr& protocol,
                  const std::string& out, const std::string& format, bool force,
                  int jobs, const std::string& observer, int session,
                  const std::vector<double>& levels) {
  pr::GenerateOptions options;
  options.out_dir = out;
  options.format = format;
  options.force = force;
  options.jobs = jobs;
  options.backend = pr::MakeCpuBackend;
  options.backend_name = "cpu";
  options.software_version = app::kVersion;
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  std::vector<pr::StimulusItem> items;
  if (protocol) {
    pr::StimulusSetOptions set_options;
    set_options.observer = observer;
    set_options.session = session;
    if (!levels.empty() && protocol->design != pr::DesignType::kStaircase) {
      throw InputError(
          "levels are for staircase designs; " + protocol->file + " is a " +
          std::string(pr::DesignName(protocol->design)) + " design");
    }
    set_options.staircase_levels = levels;
    Result<std::vector<pr::StimulusItem>> set =
        pr::ProtocolStimuli(*protocol, set_options);
    if (!set.ok()) throw InputError(set.status().message());
    items = std::move(set).value();
    for (const pr::StimulusItem& item : items) {
      if (const Status s = pr::CheckRenderable(item.spec); !s.ok()) {
        throw InputError(protocol->file + ": " + s.message());
      }
    }
    std::string level_text;
    for (double v : pr::StaircaseCandidateLevels(*protocol, levels)) {
      level_text += (level_text.empty() ? "" : ",") + Shortest(v);
    }
    options.generator = {
        {"source", "protocol"},
        {"protocol_sha256", protocol->sha256},
        {"task", protocol->experiment.task},
        {"policy", observer.empty() ? "conditions" : "session"},
        {"observer", observer.empty() ? "n/a" : observer},
        {"session", observer.empty() ? "n/a" : std::to_string(session)},
        {"staircase_levels", level_text.empty() ? "n/a" : level_text}};
  } else {
    pr::StimulusCollector collector;
    int cell = 0;
    for (const py::handle& entry : specs) {
      ++cell;
      try {
        collector.Add(SpecOf(entry.cast<py::dict>()), cell, "", 0);
      } catch (const InputError& e) {
        throw InputError("stimulus " + std::to_string(cell) + ": " + e.what());
      } catch (const app::UsageError& e) {
        throw InputError("stimulus " + std::to_string(cell) + ": " + e.what());
      }
    }
    if (cell == 0) throw InputError("no stimuli to generate");
    items = collector.Take();
    options.generator = {{"source", "python"},
                         {"stimuli", std::to_string(cell)}};
  }
  // Ctrl-C stops the set cleanly, as it does `relief stimuli`: no new render
  // starts, the manifest lists what was done, and KeyboardInterrupt follows.
  std::atomic<bool> cancel{false};
  bool interrupted = false;
  options.cancel = &cancel;
  options.progress = [&cancel, &interrupted](const pr::GenerateProgress&) {
    py::gil_scoped_acquire gil;
    if (!interrupted && PyErr_CheckSignals() != 0) {
      interrupted = true;
      cancel.store(true);
    }
  };
  pr::GenerateSummary summary;
  {
    py::gil_scoped_release release;
    summary = pr::GenerateStimuli(items, options);
  }
  if (interrupted) throw py::error_already_set();
  if (!summary.error.empty()) {
    if (summary.input_error) throw InputError(summary.error);
    throw InternalError(summary.error);
  }
  py::dict d;
  d["out"] = out;
  d["total"] = summary.total;
  d["rendered"] = summary.rendered;
  d["up_to_date"] = summary.up_to_date;
  d["manifest_path"] = summary.manifest_path;
  d["fingerprint"] = summary.fingerprint;
  d["warnings"] = StringList(summary.warnings);
  d["seconds"] = summary.seconds;
  return d;
}

}  // namespace

void RegisterProtocols(py::module_& m) {
  py::class_<pr::Protocol, ProtocolPtr>(
      m, "Protocol", "A validated protocol (relief.load_protocol).")
      .def_property_readonly("file",
                             [](const pr::Protocol& p) { return p.file; })
      .def_property_readonly("directory",
                             [](const pr::Protocol& p) { return p.directory; })
      .def_property_readonly("text",
                             [](const pr::Protocol& p) { return p.text; })
      .def_property_readonly("sha256",
                             [](const pr::Protocol& p) { return p.sha256; })
      .def_property_readonly(
          "task", [](const pr::Protocol& p) { return p.experiment.task; })
      .def_property_readonly("design",
                             [](const pr::Protocol& p) {
                               return std::string(pr::DesignName(p.design));
                             })
      .def_property_readonly("settings", &Settings)
      .def_property_readonly("conditions", &ConditionList)
      .def_property_readonly("staircases", &TrackList)
      .def("trial_list", &TrialListOf, py::arg("observer"),
           py::arg("session") = 1)
      .def(
          "trial_list_tsv",
          [](const pr::Protocol& p, const std::string& observer, int session) {
            return pr::FormatTrialList(
                pr::GenerateTrialList(p,
                                      CheckedSessionSeed(p, observer, session)),
                p);
          },
          py::arg("observer"), py::arg("session") = 1)
      .def("__repr__", [](const pr::Protocol& p) {
        return "<relief.Protocol " + p.file + ": task " + p.experiment.task +
               ", " + std::string(pr::DesignName(p.design)) + " design>";
      });
  m.def("_load_protocol", &LoadProtocolFile, py::arg("path"));
  m.def("_simulate", &Simulate, py::arg("protocol"), py::arg("model"),
        py::arg("observers"), py::arg("data"), py::arg("session"),
        py::arg("resume"));
  m.def("_generate_stimuli", &Generate, py::arg("stimuli"), py::arg("protocol"),
        py::arg("out"), py::arg("format"), py::arg("force"), py::arg("jobs"),
        py::arg("observer"), py::arg("session"), py::arg("levels"));
}

}  // namespace relief::python
