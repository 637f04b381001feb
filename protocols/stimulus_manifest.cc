#include "relief/protocols/stimulus_manifest.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>

#include "internal/sha256.h"
#include "relief/base/file.h"
#include "relief/base/format.h"
#include "relief/base/text.h"

namespace relief::protocols {

using stimuli::Fiducial;
using stimuli::Mode;

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

const std::string kNa = "n/a";

std::string G17(double x) {
  return stimuli::FormatStatistic(std::optional<double>(x));
}

std::string JoinInts(const std::vector<int>& v) {
  if (v.empty()) return kNa;
  std::string out;
  for (size_t i = 0; i < v.size(); ++i) {
    if (i > 0) out += ',';
    out += std::to_string(v[i]);
  }
  return out;
}

std::string JoinStrings(const std::vector<std::string>& v) {
  if (v.empty()) return kNa;
  std::string out;
  for (size_t i = 0; i < v.size(); ++i) {
    if (i > 0) out += ',';
    out += v[i];
  }
  return out;
}

std::string FiducialText(const Fiducial& f) {
  return f.kind == Fiducial::Kind::kValue ? G17(f.value)
                                          : stimuli::FiducialName(f);
}

// The columns before the statistics.
ManifestRow Description(int index, const std::string& file,
                        const std::string& input_hash,
                        const StimulusItem& item) {
  const StimulusSpec& s = item.spec;
  const bool physical = s.mode == Mode::kPhysical;
  const bool two_half_d = s.mode == Mode::k25D;
  const bool lit = s.mode != Mode::kWarp;
  return {std::to_string(index),
          ::relief::TsvField(file),
          item.hash,
          input_hash,
          std::string(ModeName(s.mode)),
          physical ? kNa : ::relief::TsvField(s.texture),
          ::relief::TsvField(s.object),
          two_half_d ? G17(s.s) : kNa,
          lit ? G17(s.theta_deg) : kNa,
          lit ? G17(s.phi_deg) : kNa,
          std::to_string(s.width_px),
          std::to_string(s.height_px),
          std::to_string(s.offset_x),
          std::to_string(s.offset_y),
          physical ? kNa : G17(s.texture_scale),
          two_half_d ? FiducialText(s.fiducial) : kNa,
          two_half_d ? std::string(ProfileName(s.profile)) : kNa,
          s.mode == Mode::kBlackshot ? G17(s.roughness) : kNa,
          G17(s.background),
          physical ? ::relief::TsvField(s.surface_preset) : kNa,
          physical ? std::to_string(s.surface_seed) : kNa,
          JoinInts(item.conditions),
          JoinStrings(item.roles),
          JoinInts(item.slots)};
}

std::string JoinRow(const std::vector<std::string>& fields) {
  std::string out;
  for (size_t i = 0; i < fields.size(); ++i) {
    if (i > 0) out += '\t';
    out += fields[i];
  }
  out += '\n';
  return out;
}

// "manifest-shard-I-of-N.tsv" -> shard; nullopt for other names.
std::optional<Shard> ShardOfFileName(const std::string& name) {
  const std::string prefix = "manifest-shard-";
  const std::string suffix = ".tsv";
  if (name.size() <= prefix.size() + suffix.size() ||
      name.compare(0, prefix.size(), prefix) != 0 ||
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return std::nullopt;
  }
  const std::string middle =
      name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  const size_t of = middle.find("-of-");
  if (of == std::string::npos) return std::nullopt;
  const Result<Shard> shard =
      ParseShard(middle.substr(0, of) + "/" + middle.substr(of + 4));
  if (!shard.ok() || ManifestFileName(*shard) != name) return std::nullopt;
  return *shard;
}

}  // namespace

const std::vector<std::string>& ManifestColumns() {
  static const std::vector<std::string> kColumns = {"index",
                                                    "file",
                                                    "stimulus_hash",
                                                    "input_hash",
                                                    "mode",
                                                    "texture",
                                                    "object",
                                                    "s",
                                                    "theta_deg",
                                                    "phi_deg",
                                                    "width_px",
                                                    "height_px",
                                                    "offset_x",
                                                    "offset_y",
                                                    "texture_scale",
                                                    "fiducial",
                                                    "profile",
                                                    "roughness",
                                                    "background",
                                                    "surface_preset",
                                                    "surface_seed",
                                                    "conditions",
                                                    "roles",
                                                    "slots",
                                                    "pixels",
                                                    "mean",
                                                    "sd",
                                                    "p5",
                                                    "p50",
                                                    "p95",
                                                    "contrast",
                                                    "blackshot",
                                                    "file_bytes",
                                                    "file_sha256"};
  return kColumns;
}

size_t FirstStatisticsColumn() {
  static const size_t kFirst = static_cast<size_t>(
      std::find(ManifestColumns().begin(), ManifestColumns().end(), "pixels") -
      ManifestColumns().begin());
  return kFirst;
}

std::string StimulusFileName(const StimulusItem& item,
                             const std::string& extension) {
  const StimulusSpec& s = item.spec;
  std::string name(ModeName(s.mode));
  if (s.mode == Mode::k25D) name += "_s" + ::relief::FormatNumber(s.s);
  if (s.mode != Mode::kWarp) {
    name += "_th" + ::relief::FormatNumber(s.theta_deg);
    if (s.phi_deg != 0) name += "_ph" + ::relief::FormatNumber(s.phi_deg);
  }
  name += "_" + item.hash + "." + extension;
  return name;
}

Result<WrittenFile> DescribeWrittenFile(const std::string& path) {
  // Read a piece at a time into the digest: no copy of the file (a fresh
  // megabyte per stimulus was page faults and clearing, docs/PERFORMANCE.md
  // "Statistics of a render from levels").
  internal::Sha256 digest;
  WrittenFile file;
  RELIEF_ASSIGN_OR_RETURN(
      file.bytes,
      ReadFilePieces(path, int64_t{1} << 40, "", [&](std::string_view piece) {
        digest.Update(piece.data(), piece.size());
      }));
  file.sha256 = digest.Hex();
  return file;
}

bool FileMatchesRow(const std::string& path, const ManifestRow& row) {
  const Result<int64_t> size = RegularFileSize(path);
  const std::string& bytes = ManifestValue(row, "file_bytes");
  if (!size.ok() || bytes.empty() || std::to_string(*size) != bytes) {
    return false;
  }
  const Result<WrittenFile> file = DescribeWrittenFile(path);
  return file.ok() && std::to_string(file->bytes) == bytes &&
         file->sha256 == ManifestValue(row, "file_sha256");
}

ManifestRow MakeManifestRow(int index, const std::string& file,
                            const std::string& input_hash,
                            const StimulusItem& item,
                            const stimuli::ImageStatistics& st,
                            const WrittenFile& written) {
  ManifestRow row = Description(index, file, input_hash, item);
  const std::vector<std::string> stats = {
      std::to_string(st.pixels),
      stimuli::FormatStatistic(st.mean),
      stimuli::FormatStatistic(st.sd),
      stimuli::FormatStatistic(st.p5),
      stimuli::FormatStatistic(st.p50),
      stimuli::FormatStatistic(st.p95),
      stimuli::FormatStatistic(st.contrast),
      stimuli::FormatStatistic(st.blackshot),
      std::to_string(written.bytes),
      written.sha256};
  row.insert(row.end(), stats.begin(), stats.end());
  return row;
}

ManifestRow RedescribeRow(const ManifestRow& row, int index,
                          const std::string& file,
                          const std::string& input_hash,
                          const StimulusItem& item) {
  ManifestRow out = Description(index, file, input_hash, item);
  out.insert(out.end(),
             row.begin() + static_cast<std::ptrdiff_t>(FirstStatisticsColumn()),
             row.end());
  return out;
}

std::string FormatManifest(const std::vector<ManifestRow>& rows) {
  std::string out = JoinRow(ManifestColumns());
  for (const ManifestRow& row : rows) out += JoinRow(row);
  return out;
}

Result<std::vector<ManifestRow>> ParseManifest(std::string_view text) {
  std::vector<ManifestRow> rows;
  std::vector<std::string> lines = ::relief::Split(text, '\n');
  if (!lines.empty() && lines.back().empty()) lines.pop_back();
  if (lines.empty() || ::relief::Split(lines[0], '\t') != ManifestColumns()) {
    return Status::InvalidInput(
        "line 1: not the header of this version's manifest");
  }
  for (size_t i = 1; i < lines.size(); ++i) {
    ManifestRow row = ::relief::Split(lines[i], '\t');
    if (row.size() != ManifestColumns().size()) {
      return Status::InvalidInput("line " + std::to_string(i + 1) +
                                  ": expected " +
                                  std::to_string(ManifestColumns().size()) +
                                  " fields, got " + std::to_string(row.size()));
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

const std::string& ManifestValue(const ManifestRow& row,
                                 const std::string& column) {
  static const std::string kEmpty;
  const auto& columns = ManifestColumns();
  const auto it = std::find(columns.begin(), columns.end(), column);
  if (it == columns.end()) return kEmpty;
  const size_t i = static_cast<size_t>(it - columns.begin());
  return i < row.size() ? row[i] : kEmpty;
}

std::string FormatManifestInfo(const ManifestInfo& info) {
  Json j;
  Json generator = Json::object();
  for (const auto& [key, value] : info.generator) generator[key] = value;
  j["generator"] = generator;
  j["fingerprint"] = info.fingerprint;
  j["shard"] = {{"index", info.shard.index}, {"count", info.shard.count}};
  j["stimuli_total"] = info.stimuli_total;
  j["stimuli_in_shard"] = info.stimuli_in_shard;
  j["rows"] = info.rows;
  j["complete"] = info.complete;
  j["manifest_sha256"] = info.manifest_sha256;
  j["software_version"] = info.software_version;
  return j.dump(2) + "\n";
}

Result<ManifestInfo> ParseManifestInfo(std::string_view text) {
  const Json j = Json::parse(text, nullptr, false);
  if (!j.is_object()) return Status::InvalidInput("not a JSON object");
  ManifestInfo out;
  try {
    for (const auto& [key, value] : j.at("generator").items()) {
      out.generator.emplace_back(key, value.get<std::string>());
    }
    out.fingerprint = j.at("fingerprint").get<std::string>();
    out.shard.index = j.at("shard").at("index").get<int>();
    out.shard.count = j.at("shard").at("count").get<int>();
    std::string why;
    if (!out.shard.IsValid(&why)) return Status::InvalidInput(why);
    out.stimuli_total = j.at("stimuli_total").get<int>();
    out.stimuli_in_shard = j.at("stimuli_in_shard").get<int>();
    out.rows = j.at("rows").get<int>();
    out.complete = j.at("complete").get<bool>();
    out.manifest_sha256 = j.at("manifest_sha256").get<std::string>();
    out.software_version = j.at("software_version").get<std::string>();
  } catch (const Json::exception& e) {
    return Status::InvalidInput(std::string("missing or wrong key: ") +
                                e.what());
  }
  return out;
}

std::string ManifestFileName(const Shard& shard) {
  if (shard.whole()) return "manifest.tsv";
  return "manifest-shard-" + std::to_string(shard.index) + "-of-" +
         std::to_string(shard.count) + ".tsv";
}

std::string ManifestInfoFileName(const Shard& shard) {
  std::string name = ManifestFileName(shard);
  return name.substr(0, name.size() - 4) + ".json";
}

namespace {

// One shard's manifest as --merge reads it.
struct ShardTable {
  fs::path dir;
  fs::path tsv;
  std::string text;
  ManifestInfo info;
  std::vector<ManifestRow> rows;
};

// A row of the merged set, in the shard folder that holds its file.
struct Placed {
  long long index;
  const ManifestRow* row;
  const fs::path* dir;
};

// Reads the shard manifest `tsv` of `dir` and its sidecar, and checks that
// they agree and are complete. kInvalidInput naming the file otherwise.
Status ReadShardTable(const std::string& dir, const fs::path& tsv,
                      ShardTable* t) {
  const std::string name = tsv.string();
  const Shard shard = *ShardOfFileName(tsv.filename().string());
  const fs::path json = tsv.parent_path() / ManifestInfoFileName(shard);
  t->dir = dir;
  t->tsv = tsv;
  if (Result<std::string> r = ReadFile(name); r.ok()) {
    t->text = std::move(*r);
  } else {
    return Status::InvalidInput(r.status().message());
  }
  const Result<std::string> json_text = ReadFile(json.string());
  if (!json_text.ok()) {
    return Status::InvalidInput(json.string() +
                                ": missing sidecar (rerun that shard)");
  }
  if (Result<ManifestInfo> info = ParseManifestInfo(*json_text); info.ok()) {
    t->info = std::move(*info);
  } else {
    return info.status().WithContext(json.string());
  }
  if (t->info.shard.index != shard.index ||
      t->info.shard.count != shard.count) {
    return Status::InvalidInput(json.string() + ": says shard " +
                                std::to_string(t->info.shard.index) + "/" +
                                std::to_string(t->info.shard.count));
  }
  if (internal::Sha256Hex(t->text) != t->info.manifest_sha256) {
    return Status::InvalidInput(
        name +
        ": does not match its sidecar (an interrupted run? rerun that shard)");
  }
  if (Result<std::vector<ManifestRow>> rows = ParseManifest(t->text);
      rows.ok()) {
    t->rows = std::move(*rows);
  } else {
    return rows.status().WithContext(name);
  }
  if (!t->info.complete ||
      static_cast<int>(t->rows.size()) != t->info.stimuli_in_shard) {
    return Status::InvalidInput(name + ": incomplete (" +
                                std::to_string(t->rows.size()) + " of " +
                                std::to_string(t->info.stimuli_in_shard) +
                                " stimuli; rerun that shard)");
  }
  return Status::Ok();
}

// Shard `t` belongs to the same set, cut into as many shards, as `first`.
Status CheckSameSet(const ShardTable& t, const ShardTable& first) {
  const std::string name = t.tsv.string();
  if (t.info.fingerprint != first.info.fingerprint ||
      t.info.generator != first.info.generator ||
      t.info.stimuli_total != first.info.stimuli_total) {
    return Status::InvalidInput(name + ": another stimulus set than " +
                                first.tsv.string() +
                                " (generator fingerprint differs)");
  }
  if (t.info.shard.count != first.info.shard.count) {
    return Status::InvalidInput(name + ": shard of " +
                                std::to_string(t.info.shard.count) + ", but " +
                                first.tsv.string() + " is a shard of " +
                                std::to_string(first.info.shard.count));
  }
  return Status::Ok();
}

// Every shard manifest of `dirs`, by shard index; `first` is the first
// one read. A table found twice must be the same.
Status CollectShards(const std::vector<std::string>& dirs,
                     std::map<int, ShardTable>* shards,
                     std::optional<ShardTable>* first) {
  for (const std::string& dir : dirs) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) {
      return Status::InvalidInput(dir + ": not a folder");
    }
    std::vector<fs::path> tables;
    for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
      if (ShardOfFileName(e.path().filename().string())) {
        tables.push_back(e.path());
      }
    }
    if (ec) return Status::InvalidInput(dir + ": cannot list: " + ec.message());
    if (tables.empty()) {
      return Status::InvalidInput(
          dir + ": no shard manifest (manifest-shard-I-of-N.tsv)");
    }
    std::sort(tables.begin(), tables.end());
    for (const fs::path& tsv : tables) {
      const Shard shard = *ShardOfFileName(tsv.filename().string());
      ShardTable t;
      RELIEF_RETURN_IF_ERROR(ReadShardTable(dir, tsv, &t));
      if (!*first) {
        *first = t;
      } else {
        RELIEF_RETURN_IF_ERROR(CheckSameSet(t, **first));
      }
      const auto it = shards->find(shard.index);
      if (it != shards->end()) {
        if (it->second.text != t.text) {
          return Status::InvalidInput(
              tsv.string() + ": shard " + std::to_string(shard.index) +
              " also in " + it->second.tsv.string() + " with other rows");
        }
        continue;  // the same table twice (e.g. a folder given twice)
      }
      shards->emplace(shard.index, std::move(t));
    }
  }
  return Status::Ok();
}

// The rows of every shard in stimulus order, checked to cover the set
// (`count` shards, `total` stimuli) exactly once.
Result<std::vector<Placed>> PlaceRows(const std::map<int, ShardTable>& shards,
                                      int count, int total) {
  for (int i = 1; i <= count; ++i) {
    if (shards.find(i) == shards.end()) {
      return Status::InvalidInput("shard " + std::to_string(i) + "/" +
                                  std::to_string(count) + " is missing");
    }
  }
  std::vector<Placed> placed;
  for (const auto& [index, t] : shards) {
    for (const ManifestRow& row : t.rows) {
      const auto n = ::relief::ParseInteger(row[0]);
      if (!n)
        return Status::InvalidInput(t.tsv.string() + ": bad index " + row[0]);
      placed.push_back({*n, &row, &t.dir});
    }
  }
  std::sort(placed.begin(), placed.end(),
            [](const Placed& a, const Placed& b) { return a.index < b.index; });
  if (static_cast<int>(placed.size()) != total) {
    return Status::InvalidInput(
        "the shards hold " + std::to_string(placed.size()) +
        " stimuli, the set has " + std::to_string(total));
  }
  for (size_t i = 0; i < placed.size(); ++i) {
    if (placed[i].index != static_cast<long long>(i) + 1) {
      return Status::InvalidInput("the shards do not cover stimulus " +
                                  std::to_string(i + 1) + " exactly once");
    }
  }
  return placed;
}

// Copies each placed file that is not already in `out_dir` (checked
// against its row before and after); the rows in order into *rows.
Status CopyImages(const std::vector<Placed>& placed, const std::string& out_dir,
                  int* copied, std::vector<ManifestRow>* rows) {
  std::error_code ec;
  const fs::path staging = fs::path(out_dir) / ".relief-merge.partial";
  rows->reserve(placed.size());
  for (const Placed& p : placed) {
    const std::string& file = (*p.row)[1];
    const fs::path src = *p.dir / file;
    const fs::path dst = fs::path(out_dir) / file;
    if (!fs::exists(src, ec)) {
      return Status::InvalidInput(src.string() +
                                  ": listed in its manifest but missing");
    }
    if (!FileMatchesRow(src.string(), *p.row)) {
      return Status::InvalidInput(
          src.string() +
          ": does not match its manifest row (size or SHA-256; rerun that "
          "shard)");
    }
    const bool same_place = fs::equivalent(src, dst, ec);
    if (!same_place && !FileMatchesRow(dst.string(), *p.row)) {
      // Read whole, written to the staging folder with every write checked
      // and fsynced, then renamed into place.
      fs::create_directories(staging, ec);
      const fs::path temp = staging / file;
      const Result<std::string> bytes =
          ReadFile(src.string(), int64_t{1} << 40);
      Status status =
          bytes.ok() ? WriteFileAtomic(temp.string(), *bytes) : bytes.status();
      if (status.ok() && ::rename(temp.c_str(), dst.c_str()) != 0) {
        status = Status::IoError(dst.string() +
                                 ": cannot write: " + std::strerror(errno));
      }
      if (!status.ok()) {
        fs::remove_all(staging, ec);
        return status;
      }
      ++*copied;
    }
    rows->push_back(*p.row);
  }
  fs::remove_all(staging, ec);
  if (*copied > 0) {
    const Status synced = SyncDirectory(out_dir);
    if (!synced.ok()) return Status::IoError(synced.message());
  }
  return Status::Ok();
}

}  // namespace

MergeSummary MergeShardManifests(const std::vector<std::string>& dirs,
                                 const std::string& out_dir) {
  MergeSummary summary;
  // Bad input unless writing failed.
  auto fail = [&summary](const Status& status) {
    summary.error = status.message();
    summary.input_error = status.code() != StatusCode::kIoError;
    return summary;
  };
  if (dirs.empty()) {
    return fail(Status::InvalidInput("--merge needs at least one folder"));
  }
  std::map<int, ShardTable> shards;  // by shard index
  std::optional<ShardTable> first;
  if (Status s = CollectShards(dirs, &shards, &first); !s.ok()) return fail(s);
  const int count = first->info.shard.count;
  const int total = first->info.stimuli_total;
  Result<std::vector<Placed>> placed = PlaceRows(shards, count, total);
  if (!placed.ok()) return fail(placed.status());

  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (!fs::is_directory(out_dir, ec)) {
    return fail(Status::InvalidInput("--out " + out_dir +
                                     ": cannot create the folder"));
  }
  std::vector<ManifestRow> rows;
  if (Status s = CopyImages(*placed, out_dir, &summary.copied, &rows);
      !s.ok()) {
    return fail(s);
  }

  ManifestInfo info = first->info;
  info.shard = Shard{};
  info.stimuli_in_shard = total;
  info.rows = total;
  info.complete = true;
  const std::string text = FormatManifest(rows);
  info.manifest_sha256 = internal::Sha256Hex(text);
  const std::string tsv_path =
      (fs::path(out_dir) / ManifestFileName(Shard{})).string();
  std::string error = WriteFileAtomic(tsv_path, text).message();
  if (error.empty()) {
    error = WriteFileAtomic(
                (fs::path(out_dir) / ManifestInfoFileName(Shard{})).string(),
                FormatManifestInfo(info))
                .message();
  }
  if (!error.empty()) return fail(Status::IoError(error));
  summary.shards = count;
  summary.rows = total;
  summary.manifest_path = tsv_path;
  return summary;
}

}  // namespace relief::protocols
