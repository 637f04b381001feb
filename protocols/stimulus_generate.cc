#include "relief/protocols/stimulus_generate.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "internal/sha256.h"
#include "relief/base/file.h"
#include "relief/base/stage_timer.h"
#include "relief/protocols/stimulus_manifest.h"
#include "relief/stimuli/image_io.h"

namespace relief::protocols {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

std::string Errno(const std::string& what, const std::string& path) {
  return path + ": " + what + ": " + std::strerror(errno);
}

// The locked staging folder of one run.
class Staging {
 public:
  ~Staging() { Close(); }

  // Creates (or takes over) `path`, locks it and empties it.
  std::string Open(const fs::path& path) {
    path_ = path;
    for (int attempt = 0; attempt < 10; ++attempt) {
      if (::mkdir(path.c_str(), 0755) != 0 && errno != EEXIST) {
        return Errno("cannot create", path.string());
      }
      fd_ = ::open(path.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
      if (fd_ < 0) {
        if (errno == ENOENT) continue;  // removed by the run that held it
        return Errno("cannot open", path.string());
      }
      if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
        const bool busy = errno == EWOULDBLOCK;
        Close();
        if (busy) {
          return path.parent_path().string() +
                 ": another relief stimuli is writing this shard there";
        }
        return Errno("cannot lock", path.string());
      }
      struct stat held {
      }, now{};
      if (::fstat(fd_, &held) != 0 || ::stat(path.c_str(), &now) != 0 ||
          held.st_ino != now.st_ino || held.st_dev != now.st_dev) {
        Close();  // removed and made again under us: lock the new one
        continue;
      }
      std::error_code ec;
      for (const fs::directory_entry& e : fs::directory_iterator(path, ec)) {
        fs::remove_all(e.path(), ec);
      }
      return "";
    }
    return path.string() + ": cannot lock (it keeps changing)";
  }

  // Removes the folder (it should be empty) and lets go of the lock.
  void Remove() {
    if (fd_ < 0) return;
    std::error_code ec;
    fs::remove_all(path_, ec);
    Close();
  }

  const fs::path& path() const { return path_; }

 private:
  void Close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  fs::path path_;
  int fd_ = -1;
};

std::string ShardTag(const Shard& shard) {
  if (shard.whole()) return "all";
  return std::to_string(shard.index) + "-of-" + std::to_string(shard.count);
}

bool ValidExtension(const std::string& ext) {
  return !ext.empty() && ext.size() <= 8 &&
         std::all_of(ext.begin(), ext.end(), [](char c) {
           return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
         });
}

// Replaces `path` with `content` unless it holds exactly that already.
std::string WriteIfChanged(const std::string& path,
                           const std::string& content) {
  const Result<std::string> old = ReadFile(path);
  if (old.ok() && *old == content) return "";
  return WriteFileAtomic(path, content).message();
}

// What the encoding and bit depth add to every input hash: nothing for the
// defaults, so that their hashes (and manifests) stay as they were.
std::string EncodingContext(const GenerateOptions& options) {
  std::string context;
  if (!options.encoding.is_none()) {
    context += "\nencoding=" + options.encoding.Key();
  }
  if (options.bit_depth != 0) {
    context += "\nbit_depth=" + std::to_string(options.bit_depth);
  }
  return context;
}

// The files' sample format: the render's, or the one --bit-depth asks for.
stimuli::SampleFormat FileSampleFormat(stimuli::SampleFormat rendered,
                                       int bit_depth) {
  if (bit_depth == 8) return stimuli::SampleFormat::kUInt8;
  if (bit_depth == 16) return stimuli::SampleFormat::kUInt16;
  return rendered;
}

}  // namespace

bool GenerateOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string what) {
    if (why) *why = std::move(what);
    return false;
  };
  if (out_dir.empty()) return fail("--out: the output folder must be given");
  if (!ValidExtension(format)) {
    return fail("--format '" + format +
                "' is not an image file extension (png, tif, exr, ...)");
  }
  if (jobs < 0 || jobs > 4096) return fail("--jobs must be in [0, 4096]");
  if (bit_depth != 0 && bit_depth != 8 && bit_depth != 16) {
    return fail("--bit-depth " + std::to_string(bit_depth) + " is not 8 or 16");
  }
  if (!encoding.is_none() && format != "png") {
    return fail("--encode " + encoding.Name() +
                " needs --format png (the tags that declare the encoding are "
                "PNG's)");
  }
  if (!shard.IsValid(why)) return false;
  if (!(checkpoint_s > 0)) return fail("checkpoint_s must be > 0");
  return true;
}

namespace {

// One run of GenerateStimuli, step by step: the output folder, the input
// hashes, the plan (what is up to date), the renders, the manifest.
class Generation {
 public:
  Generation(const std::vector<StimulusItem>& items,
             const GenerateOptions& options)
      : items_(items), options_(options), out_(options.out_dir) {}

  GenerateSummary Run();

 private:
  struct Planned {
    size_t item;
    std::string file;
    std::optional<ManifestRow> row;
  };
  using PreviousRows =
      std::map<std::pair<std::string, std::string>, ManifestRow>;

  // Records the run's error; false, for "return Fail(...)" in the steps.
  bool Fail(const std::string& what, bool input) {
    summary_.error = what;
    summary_.input_error = input;
    return false;
  }
  bool CheckInputs();
  bool OpenOutput();
  bool HashInputs();
  PreviousRows ReadPreviousRows() const;
  void Plan(const PreviousRows& previous);
  void FillManifestInfo();
  std::string WriteManifest(bool final);
  bool ProbeFormat();
  void RenderAll();
  void RenderOne(StimulusRenderer& renderer, size_t k);
  // A worker's buffers (the render, the encoded file), reused from stimulus
  // to stimulus: fresh ones cost each a 1024^2 stimulus about as much CPU in
  // page faults as its render (docs/PERFORMANCE.md "Whole jobs").
  struct WorkBuffers {
    RenderedStimulus rendered;
    stimuli::ImageWriteBuffers write;
  };
  std::unique_ptr<WorkBuffers> AcquireBuffers();
  void ReleaseBuffers(std::unique_ptr<WorkBuffers> buffers);
  void WatchProgress(const bool& finished);
  // Keeps the first error of the renders and checkpoints; stops the others.
  void RecordError(const std::string& error, bool input);

  const std::vector<StimulusItem>& items_;
  const GenerateOptions& options_;
  const fs::path out_;
  GenerateSummary summary_;
  bool created_ = false;  // the run made `out_` (removed if still empty)
  Staging staging_;
  std::vector<std::string> input_hashes_;
  std::vector<Planned> plan_;
  std::vector<size_t> to_render_;  // indices into plan_
  std::string tsv_path_, json_path_;
  ManifestInfo info_;

  std::mutex mutex_;  // guards plan_[].row, counters, first_error_, warnings_
  std::condition_variable done_cv_;
  std::string first_error_;
  bool first_error_input_ = true;
  std::set<std::string> warnings_;
  int rendered_ = 0;
  std::atomic<bool> stop_{false};
  std::mutex buffers_mutex_;
  std::vector<std::unique_ptr<WorkBuffers>> idle_buffers_;
};

std::unique_ptr<Generation::WorkBuffers> Generation::AcquireBuffers() {
  std::lock_guard<std::mutex> lock(buffers_mutex_);
  if (idle_buffers_.empty()) return std::make_unique<WorkBuffers>();
  std::unique_ptr<WorkBuffers> buffers = std::move(idle_buffers_.back());
  idle_buffers_.pop_back();
  return buffers;
}

void Generation::ReleaseBuffers(std::unique_ptr<WorkBuffers> buffers) {
  buffers->rendered.image.coverage.reset();  // the geometry's, not ours
  std::lock_guard<std::mutex> lock(buffers_mutex_);
  idle_buffers_.push_back(std::move(buffers));
}

GenerateSummary Generation::Run() {
  const Clock::time_point start = Clock::now();
  if (!CheckInputs() || !OpenOutput() || !HashInputs()) return summary_;
  Plan(options_.force ? PreviousRows() : ReadPreviousRows());
  FillManifestInfo();
  if (!to_render_.empty()) {
    if (!ProbeFormat()) return summary_;
    RenderAll();
  } else if (options_.progress) {
    GenerateProgress progress;
    progress.up_to_date = summary_.up_to_date;
    options_.progress(progress);
  }
  summary_.rendered = rendered_;
  summary_.cancelled = first_error_.empty() && options_.cancel &&
                       options_.cancel->load() &&
                       rendered_ < static_cast<int>(to_render_.size());
  summary_.warnings.assign(warnings_.begin(), warnings_.end());
  const std::string write_error = WriteManifest(first_error_.empty());
  staging_.Remove();
  summary_.seconds =
      std::chrono::duration<double>(Clock::now() - start).count();
  if (!first_error_.empty()) {
    Fail(first_error_, first_error_input_);
  } else if (!write_error.empty()) {
    Fail(write_error, false);
  }
  return summary_;
}

// The options and every stimulus, before anything is written.
bool Generation::CheckInputs() {
  std::string why;
  if (!options_.IsValid(&why)) return Fail(why, true);
  for (const StimulusItem& item : items_) {
    if (const Status s = CheckRenderable(item.spec); !s.ok()) {
      return Fail(s.message(), true);
    }
  }
  return true;
}

// The output folder and the locked staging folder.
bool Generation::OpenOutput() {
  std::error_code ec;
  created_ = !fs::exists(out_, ec);
  fs::create_directories(out_, ec);
  if (!fs::is_directory(out_, ec)) {
    return Fail("--out " + options_.out_dir + ": cannot create the folder" +
                    (ec ? ": " + ec.message() : std::string()),
                true);
  }
  if (::access(out_.c_str(), W_OK | X_OK) != 0) {
    return Fail("--out " + options_.out_dir + ": not writable", true);
  }
  // Temporaries of writes that a kill interrupted (never under a final
  // name, but not to be left lying around).
  RemoveStaleTemporariesIn(out_.string());
  const std::string why = staging_.Open(
      out_ / (".relief-stimuli-" + ShardTag(options_.shard) + ".partial"));
  if (!why.empty()) return Fail(why, true);
  return true;
}

// Input hashes of the whole set (the fingerprint covers every stimulus, so
// that shards of different sets never merge).
bool Generation::HashInputs() {
  StimulusInputHasher hasher(
      "backend=" + options_.backend_name + "\nformat=" + options_.format +
      "\nmanifest_version=" + std::to_string(kManifestVersion) +
      EncodingContext(options_));
  input_hashes_.assign(items_.size(), std::string());
  std::string fingerprint_text;
  for (const auto& [key, value] : options_.generator) {
    fingerprint_text += key + "=" + value + "\n";
  }
  fingerprint_text +=
      "backend=" + options_.backend_name + "\nformat=" + options_.format +
      "\nrenderer_version=" + std::to_string(stimuli::kRendererVersion) +
      "\nmapping_version=" + std::to_string(kStimulusMappingVersion) +
      "\nmanifest_version=" + std::to_string(kManifestVersion) + "\n";
  for (size_t i = 0; i < items_.size(); ++i) {
    Result<std::string> hash = hasher.Hash(items_[i].spec);
    if (!hash.ok()) {
      staging_.Remove();
      std::error_code ec;
      if (created_) fs::remove(out_, ec);
      return Fail(hash.status().message(), true);
    }
    input_hashes_[i] = std::move(*hash);
    fingerprint_text += items_[i].hash + " " + input_hashes_[i] + "\n";
  }
  summary_.fingerprint = internal::Sha256Hex(fingerprint_text);
  summary_.total = static_cast<int>(items_.size());
  return true;
}

// Rows that earlier runs left, by input hash and file.
Generation::PreviousRows Generation::ReadPreviousRows() const {
  PreviousRows previous;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(out_, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("manifest", 0) != 0 || e.path().extension() != ".tsv") {
      continue;
    }
    const Result<std::string> text = ReadFile(e.path().string());
    if (!text.ok()) continue;
    Result<std::vector<ManifestRow>> rows = ParseManifest(*text);
    if (!rows.ok()) {
      continue;  // another version's table: its stimuli are rendered again
    }
    for (ManifestRow& row : *rows) {
      std::pair<std::string, std::string> key(ManifestValue(row, "input_hash"),
                                              ManifestValue(row, "file"));
      previous.emplace(std::move(key), std::move(row));
    }
  }
  return previous;
}

// Which stimuli of the shard are up to date, which to render.
void Generation::Plan(const PreviousRows& previous) {
  std::vector<const ManifestRow*> earlier;  // per plan entry, or nullptr
  for (size_t i = 0; i < items_.size(); ++i) {
    if (!options_.shard.Contains(items_[i].hash)) continue;
    Planned p{i, StimulusFileName(items_[i], options_.format), std::nullopt};
    const auto it = previous.find({input_hashes_[i], p.file});
    earlier.push_back(it != previous.end() ? &it->second : nullptr);
    plan_.push_back(std::move(p));
  }
  // Up to date only if the file is the one its row describes, whole (its
  // size and SHA-256): a file that a full disk truncated, or that was
  // changed since, is rendered again.
  std::vector<uint8_t> verified(plan_.size(), 0);
  tbb::parallel_for(size_t{0}, plan_.size(), [&](size_t k) {
    verified[k] = earlier[k] != nullptr &&
                  FileMatchesRow((out_ / plan_[k].file).string(), *earlier[k]);
  });
  for (size_t k = 0; k < plan_.size(); ++k) {
    Planned& p = plan_[k];
    if (verified[k]) {
      p.row = RedescribeRow(*earlier[k], static_cast<int>(p.item) + 1, p.file,
                            input_hashes_[p.item], items_[p.item]);
      ++summary_.up_to_date;
    } else {
      to_render_.push_back(k);
    }
  }
  summary_.in_shard = static_cast<int>(plan_.size());
}

void Generation::FillManifestInfo() {
  tsv_path_ = (out_ / ManifestFileName(options_.shard)).string();
  json_path_ = (out_ / ManifestInfoFileName(options_.shard)).string();
  summary_.manifest_path = tsv_path_;
  info_.generator = options_.generator;
  info_.fingerprint = summary_.fingerprint;
  info_.shard = options_.shard;
  info_.stimuli_total = summary_.total;
  info_.stimuli_in_shard = summary_.in_shard;
  info_.software_version = options_.software_version;
}

std::string Generation::WriteManifest(bool final) {
  std::vector<ManifestRow> rows;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const Planned& p : plan_) {
      if (p.row) rows.push_back(*p.row);
    }
  }
  // Every image was fsynced before its rename; the renames reach the disk
  // before the rows that list them.
  if (const Status synced = SyncDirectory(out_.string()); !synced.ok()) {
    return synced.message();
  }
  const std::string text = FormatManifest(rows);
  info_.rows = static_cast<int>(rows.size());
  info_.complete = final && info_.rows == info_.stimuli_in_shard;
  info_.manifest_sha256 = internal::Sha256Hex(text);
  std::string error = WriteIfChanged(tsv_path_, text);
  if (error.empty())
    error = WriteIfChanged(json_path_, FormatManifestInfo(info_));
  return error;
}

// A format the image writer cannot write is bad input, found before
// anything is rendered.
bool Generation::ProbeFormat() {
  const float probe = 0.5f;
  stimuli::ImageWriteOptions probe_options;
  probe_options.durability = Durability::kNoSync;
  const Status probed = stimuli::WriteImageFile(
      (staging_.path() / ("probe." + options_.format)).string(), 1, 1, 1,
      &probe, stimuli::SampleFormat::kUInt8, probe_options);
  std::error_code ec;
  if (!probed.ok()) {
    staging_.Remove();
    if (created_) fs::remove(out_, ec);  // only if still empty
    return Fail("--format " + options_.format + ": " + probed.message(),
                probed.code() != StatusCode::kIoError);
  }
  fs::remove(staging_.path() / ("probe." + options_.format), ec);
  return true;
}

void Generation::RecordError(const std::string& error, bool input) {
  if (first_error_.empty()) {
    first_error_ = error;
    first_error_input_ = input;
  }
  stop_ = true;
}

// Renders every stimulus of to_render_ on a worker thread (a TBB arena of
// options_.jobs threads) while this thread reports progress and writes
// checkpoints.
void Generation::RenderAll() {
  StimulusRendererOptions renderer_options;
  renderer_options.backend = options_.backend;
  renderer_options.caches = options_.caches;
  renderer_options.threads_per_render = 0;  // within the arena below
  StimulusRenderer renderer(renderer_options);
  const int jobs = options_.jobs > 0
                       ? options_.jobs
                       : std::max(1, tbb::info::default_concurrency());
  bool finished = false;
  std::thread worker([&] {
    tbb::task_arena arena(jobs);
    arena.execute([&] {
      tbb::parallel_for(
          tbb::blocked_range<size_t>(0, to_render_.size(), 1),
          [&](const tbb::blocked_range<size_t>& r) {
            for (size_t k = r.begin(); k != r.end(); ++k) {
              if (stop_ || (options_.cancel && options_.cancel->load())) {
                continue;
              }
              // Isolated, so that a thread waiting inside one render never
              // starts another stimulus on its stack.
              tbb::this_task_arena::isolate([&] { RenderOne(renderer, k); });
            }
          },
          tbb::simple_partitioner());
    });
    std::lock_guard<std::mutex> lock(mutex_);
    finished = true;
    done_cv_.notify_all();
  });
  WatchProgress(finished);
  worker.join();
}

void Generation::RenderOne(StimulusRenderer& renderer, size_t k) {
  Planned& p = plan_[to_render_[k]];
  const StimulusItem& item = items_[p.item];
  std::unique_ptr<WorkBuffers> buffers = AcquireBuffers();
  const RenderedStimulus* rendered = &buffers->rendered;
  const Status render_status =
      renderer.RenderInto(item.spec, &buffers->rendered);
  bool ok = render_status.ok();
  std::string error = ok ? std::string() : render_status.message();
  // A render failure, whatever its code, counts as the input's.
  bool input = true;
  WrittenFile written;
  if (ok) {
    // Written to the staging folder, checked, renamed into place, then read
    // back: its size and SHA-256 go into its row.
    const stimuli::RenderResult& image = rendered->image;
    const std::string target = (out_ / p.file).string();
    stimuli::ImageWriteOptions write;
    write.png_level = options_.png_level;
    write.object_mask = image.StoredMask();
    write.temporary_path = (staging_.path() / p.file).string();
    write.sync_folder = false;  // once, before the manifest lists it
    write.encoding = &options_.encoding;
    write.buffers = &buffers->write;
    stimuli::ImageWriteResult result;
    Status status;
    {
      ::relief::ScopedStage stage("encode+write");
      status = stimuli::WriteImageFile(
          target, image.width, image.height, image.channels,
          image.pixels.data(),
          FileSampleFormat(image.format, options_.bit_depth), write, &result);
    }
    ok = status.ok();
    if (!ok) {
      error = status.message();
      input = status.code() == StatusCode::kInvalidInput;
    } else if (Result<WrittenFile> described = DescribeWrittenFile(target);
               !described.ok() || described->bytes != result.bytes) {
      ok = false;
      input = false;
      if (described.ok()) {
        written = *described;
      } else {
        error = described.status().message();
      }
      if (error.empty()) {
        error = target + ": cannot write: the file on disk has " +
                std::to_string(written.bytes) + " bytes, not " +
                std::to_string(result.bytes);
      }
    } else {
      written = *described;
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (!ok) {
    RecordError(error, input);
  } else {
    p.row = MakeManifestRow(static_cast<int>(p.item) + 1, p.file,
                            input_hashes_[p.item], item, rendered->statistics,
                            written);
    for (const std::string& w : rendered->image.warnings) {
      warnings_.insert(w);
    }
    ++rendered_;
  }
  done_cv_.notify_all();
  ReleaseBuffers(std::move(buffers));
}

// Until the worker has `finished`: progress every 100 ms, a checkpoint of
// the manifest every options_.checkpoint_s while stimuli are being done.
void Generation::WatchProgress(const bool& finished) {
  const Clock::time_point render_start = Clock::now();
  Clock::time_point last_checkpoint = render_start;
  int checkpointed = 0;
  while (true) {
    GenerateProgress progress;
    bool all_done = false;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      done_cv_.wait_for(lock, std::chrono::milliseconds(100),
                        [&] { return finished; });
      all_done = finished;
      progress.done = rendered_;
    }
    progress.to_render = static_cast<int>(to_render_.size());
    progress.up_to_date = summary_.up_to_date;
    progress.elapsed_s =
        std::chrono::duration<double>(Clock::now() - render_start).count();
    if (options_.progress) options_.progress(progress);
    if (all_done) break;
    const Clock::time_point now = Clock::now();
    if (progress.done > checkpointed &&
        std::chrono::duration<double>(now - last_checkpoint).count() >=
            options_.checkpoint_s) {
      const std::string error = WriteManifest(false);
      if (!error.empty()) {
        std::lock_guard<std::mutex> lock(mutex_);
        RecordError(error, false);
      }
      checkpointed = progress.done;
      last_checkpoint = now;
    }
  }
}

}  // namespace

GenerateSummary GenerateStimuli(const std::vector<StimulusItem>& items,
                                const GenerateOptions& options) {
  Generation generation(items, options);
  return generation.Run();
}

}  // namespace relief::protocols
