// A protocol's generated stimulus set for other presenters (`relief stimuli
// --export`): a PsychoPy Builder conditions file (CSV) and a jsPsych 7
// timeline (JSON, and the same as a script), written beside the images.
//
// Rows. Without an observer: one row per condition and test placement (the
// test as image 1, left or first, then as image 2), for staircase designs
// one per condition, candidate level and placement; the practice trials'
// rows (each condition at each practice level) go to a file of their own.
// With an observer: one row per trial of that observer's session, in the
// order of its trial list (practice first, `practice` = 1), with its sides
// and texture offsets as `relief run` would show them; staircase designs
// have no such rows (their levels are decided at run time).
//
// Columns (PsychoPy header names are valid Python identifiers, as Builder
// requires): trial, block, practice (per trial only), condition, test_mode,
// reference_mode, s, reference_s, theta_deg, phi_deg, object_name,
// texture, test_side, image_1, image_2, test_image, reference_image,
// key_1, key_2, test_key, test_hash, reference_hash, test_offset_x,
// test_offset_y, reference_offset_x, reference_offset_y. Image paths are
// the files' names with an optional prefix; keys are named as the
// presenter names them (PsychoPy: "left", "return", "num_1"; jsPsych: the
// lower-case KeyboardEvent.key, "arrowleft", " ", "enter"). docs/INTEROP.md
// shows experiments that use them.
#ifndef RELIEF_PROTOCOLS_STIMULUS_EXPORT_H_
#define RELIEF_PROTOCOLS_STIMULUS_EXPORT_H_

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "relief/base/status.h"
#include "relief/protocols/protocol.h"
#include "relief/protocols/stimulus_set.h"
#include "relief/stimuli/image_encoding.h"

namespace relief::protocols {

enum class ExportFormat { kPsychoPy, kJsPsych };

/// "psychopy", "jspsych".
std::string_view ExportFormatName(ExportFormat format);
/// Parses an ExportFormatName; nullopt otherwise.
std::optional<ExportFormat> ParseExportFormat(std::string_view name);

struct ExportOptions {
  /// The folder that holds the images; the export files are written there.
  std::string out_dir;
  /// The images' file extension (as generated), without the dot.
  std::string image_extension = "png";
  /// Put in front of every image path (e.g. "stimuli/" when the experiment
  /// file sits in the folder above); "" for the names alone.
  std::string path_prefix;
  /// As the set was generated (StimulusSetOptions): "" for rows per
  /// condition, else the rows of this observer's session `session`.
  std::string observer;
  int session = 1;
  std::vector<double> staircase_levels;
  /// Written to the jsPsych file's "generator".
  std::string software_version = "unknown";
  /// How the images were encoded (GenerateOptions::encoding), for the
  /// jsPsych file's "image_encoding".
  stimuli::ImageEncoding encoding;
};

/// The conditions-file columns, in order, for rows per trial or not.
std::vector<std::string> ExportColumns(bool per_trial);

/// A key name of the protocol schema as PsychoPy or jsPsych names it.
std::string PresenterKeyName(ExportFormat format, const std::string& key);

/// Ok when `protocol` can be exported with `options` (checked before a set
/// is generated): kInvalidInput for rows per trial of a staircase design.
Status CheckExportable(const Protocol& protocol, const ExportOptions& options);

/// Writes the export files of `protocol`'s stimulus set `items` (as
/// ProtocolStimuli made them with the same observer, session and levels,
/// and as GenerateStimuli named them) into options.out_dir, each atomically:
///   psychopy: psychopy-conditions.csv and, with practice trials,
///             psychopy-practice.csv; per trial psychopy-sub-<ID>_ses-<N>.csv
///   jspsych:  jspsych-timeline.json and jspsych-timeline.js (the same
///             object as `const reliefTimeline = ...;`, for pages opened
///             from disk); per trial jspsych-sub-<ID>_ses-<N>.{json,js}
/// Returns the paths written. Errors: kInvalidInput for rows per trial of
/// a staircase design, kIoError for write failures, kInternal when an
/// interval's stimulus is not in `items`.
Result<std::vector<std::string>> ExportStimulusSet(
    const Protocol& protocol, const std::vector<StimulusItem>& items,
    ExportFormat format, const ExportOptions& options);

}  // namespace relief::protocols

#endif  // RELIEF_PROTOCOLS_STIMULUS_EXPORT_H_
