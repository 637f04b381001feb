// The manifest of a generated stimulus set (`relief stimuli`): manifest.tsv,
// one row per stimulus, and its sidecar manifest.json, which says what
// generated the set (its fingerprint), which shard the table covers and
// whether it is complete.
//
// The table has one header row and the columns of ManifestColumns(), in that
// order; numbers as %.17g, `n/a` where a value is undefined or the stimulus's
// mode ignores it. Rows are in the set's order (column `index`, 1-based over
// the whole set, so that shards' rows merge back into the unsharded table).
#ifndef RELIEF_PROTOCOLS_STIMULUS_MANIFEST_H_
#define RELIEF_PROTOCOLS_STIMULUS_MANIFEST_H_

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "relief/protocols/stimulus_set.h"
#include "relief/stimuli/statistics.h"

namespace relief::protocols {

/// Bumped when the manifest's columns or the meaning of a value change (it
/// is part of every stimulus's input hash, so rows are then recomputed).
inline constexpr int kManifestVersion = 2;

/// The columns, in order: index, file, stimulus_hash, input_hash, mode,
/// texture, object, s, theta_deg, phi_deg, width_px, height_px, offset_x,
/// offset_y, texture_scale, fiducial, profile, roughness, background,
/// surface_preset, surface_seed, conditions, roles, slots, then the image
/// statistics (docs/STIMULI.md "Statistics") pixels, mean, sd, p5, p50, p95,
/// contrast, blackshot, then file_bytes and file_sha256 (the image file's size
/// and the SHA-256 of its bytes, read back after it was written).
const std::vector<std::string>& ManifestColumns();
/// The index of the first statistics column (`pixels`).
size_t FirstStatisticsColumn();

/// One row: a value per column.
using ManifestRow = std::vector<std::string>;

/// The stimulus's file name: `<mode>[_s<s>][_th<theta>][_ph<phi>]_<hash>.<ext>`
/// (s for 2.5d only, theta and phi for every mode but warp, phi only when
/// not 0; numbers in shortest round-trip form), e.g.
/// `2.5d_s0.09_th40_3f2a9c0d1e2b4a5c.png`.
std::string StimulusFileName(const StimulusItem& item,
                             const std::string& extension);

/// What was verified of a written image file.
struct WrittenFile {
  int64_t bytes = 0;
  std::string sha256;  // 64 hex digits of its bytes
};

/// Reads `path` back and describes it (a regular file only; any size).
/// The reading error, a one-line message naming the file, when it cannot be
/// read.
Result<WrittenFile> DescribeWrittenFile(const std::string& path);

/// True when `path` is a regular file of the row's file_bytes whose bytes
/// hash to its file_sha256: the image the row describes, whole.
bool FileMatchesRow(const std::string& path, const ManifestRow& row);

/// The row of `item` (index 1-based in the set) with the statistics columns
/// from `statistics` and the file columns from `file`.
ManifestRow MakeManifestRow(int index, const std::string& file,
                            const std::string& input_hash,
                            const StimulusItem& item,
                            const stimuli::ImageStatistics& statistics,
                            const WrittenFile& written);

/// `row` with its descriptive columns (everything before `pixels`) replaced
/// by those of `item`, keeping its statistics and file columns.
ManifestRow RedescribeRow(const ManifestRow& row, int index,
                          const std::string& file,
                          const std::string& input_hash,
                          const StimulusItem& item);

/// Header + rows, tab-separated, '\n' line ends.
std::string FormatManifest(const std::vector<ManifestRow>& rows);

/// Reads FormatManifest's text: its rows. kInvalidInput with a one-line
/// message ("line N: what") for another header or a row of the wrong width.
Result<std::vector<ManifestRow>> ParseManifest(std::string_view text);

/// The value of `column` in `row` ("" if there is no such column).
const std::string& ManifestValue(const ManifestRow& row,
                                 const std::string& column);

/// The sidecar: what generated the table.
struct ManifestInfo {
  /// What generated the set, as ordered key/value pairs (source, protocol
  /// SHA-256 or grid, policy, format, backend, ...).
  std::vector<std::pair<std::string, std::string>> generator;
  /// SHA-256 of the generator, the versions and every stimulus's content
  /// and input hash: equal fingerprints mean the same set.
  std::string fingerprint;
  Shard shard;
  int stimuli_total = 0;        // in the whole set
  int stimuli_in_shard = 0;     // the rows a complete table of this shard has
  int rows = 0;                 // rows in the table
  bool complete = false;        // rows == stimuli_in_shard and all written
  std::string manifest_sha256;  // of the table's bytes
  std::string software_version;
};

/// The sidecar as JSON text (2-space indent, trailing newline).
std::string FormatManifestInfo(const ManifestInfo& info);
/// Reads it back; kInvalidInput with a one-line message.
Result<ManifestInfo> ParseManifestInfo(std::string_view text);

/// "manifest.tsv" for the whole set, "manifest-shard-I-of-N.tsv" for a shard.
std::string ManifestFileName(const Shard& shard);
/// The sidecar's name: the table's with ".json" for ".tsv".
std::string ManifestInfoFileName(const Shard& shard);

struct MergeSummary {
  std::string error;  // one line; empty on success
  bool input_error = false;
  int shards = 0;
  int rows = 0;
  int copied = 0;  // images copied into the output folder
  std::string manifest_path;
};

/// Merges the shard manifests found in `dirs` (every
/// manifest-shard-I-of-N.tsv with its sidecar) into `out_dir`/manifest.tsv
/// and its sidecar, copying images that are not already there (atomically;
/// each copy checked against its row's size and SHA-256 before it is
/// renamed into place).
/// Refuses (input_error) shards of different sets (fingerprint or header),
/// missing, duplicate-but-different or incomplete shards, and tables that do
/// not match their sidecar, and images that do not match their rows. The
/// result equals the unsharded manifest.
MergeSummary MergeShardManifests(const std::vector<std::string>& dirs,
                                 const std::string& out_dir);

}  // namespace relief::protocols

#endif  // RELIEF_PROTOCOLS_STIMULUS_MANIFEST_H_
