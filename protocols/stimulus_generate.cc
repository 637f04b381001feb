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
  if (!shard.IsValid(why)) return false;
  if (!(checkpoint_s > 0)) return fail("checkpoint_s must be > 0");
  return true;
}

GenerateSummary GenerateStimuli(const std::vector<StimulusItem>& items,
                                const GenerateOptions& options) {
  const Clock::time_point start = Clock::now();
  GenerateSummary summary;
  auto fail = [&summary](const std::string& what, bool input) {
    summary.error = what;
    summary.input_error = input;
    return summary;
  };
  std::string why;
  if (!options.IsValid(&why)) return fail(why, true);
  for (const StimulusItem& item : items) {
    if (!CheckRenderable(item.spec, &why)) return fail(why, true);
  }

  // The output folder and the locked staging folder.
  const fs::path out(options.out_dir);
  std::error_code ec;
  const bool created = !fs::exists(out, ec);
  fs::create_directories(out, ec);
  if (!fs::is_directory(out, ec)) {
    return fail("--out " + options.out_dir + ": cannot create the folder" +
                    (ec ? ": " + ec.message() : std::string()),
                true);
  }
  if (::access(out.c_str(), W_OK | X_OK) != 0) {
    return fail("--out " + options.out_dir + ": not writable", true);
  }
  // Temporaries of writes that a kill interrupted (never under a final
  // name, but not to be left lying around).
  RemoveStaleTemporariesIn(out.string());
  Staging staging;
  why = staging.Open(
      out / (".relief-stimuli-" + ShardTag(options.shard) + ".partial"));
  if (!why.empty()) return fail(why, true);

  // Input hashes of the whole set (the fingerprint covers every stimulus,
  // so that shards of different sets never merge).
  StimulusInputHasher hasher(
      "backend=" + options.backend_name + "\nformat=" + options.format +
      "\nmanifest_version=" + std::to_string(kManifestVersion));
  std::vector<std::string> input_hashes(items.size());
  std::string fingerprint_text;
  for (const auto& [key, value] : options.generator) {
    fingerprint_text += key + "=" + value + "\n";
  }
  fingerprint_text +=
      "backend=" + options.backend_name + "\nformat=" + options.format +
      "\nrenderer_version=" + std::to_string(stimuli::kRendererVersion) +
      "\nmapping_version=" + std::to_string(kStimulusMappingVersion) +
      "\nmanifest_version=" + std::to_string(kManifestVersion) + "\n";
  for (size_t i = 0; i < items.size(); ++i) {
    if (!hasher.Hash(items[i].spec, &input_hashes[i], &why)) {
      staging.Remove();
      if (created) fs::remove(out, ec);
      return fail(why, true);
    }
    fingerprint_text += items[i].hash + " " + input_hashes[i] + "\n";
  }
  summary.fingerprint = internal::Sha256Hex(fingerprint_text);
  summary.total = static_cast<int>(items.size());

  // Rows that earlier runs left, by input hash and file.
  std::map<std::pair<std::string, std::string>, ManifestRow> previous;
  if (!options.force) {
    for (const fs::directory_entry& e : fs::directory_iterator(out, ec)) {
      const std::string name = e.path().filename().string();
      if (name.rfind("manifest", 0) != 0 || e.path().extension() != ".tsv") {
        continue;
      }
      std::string error;
      std::vector<ManifestRow> rows;
      const Result<std::string> text = ReadFile(e.path().string());
      if (!text.ok() || !ParseManifest(*text, &rows, &error)) {
        continue;  // another version's table: its stimuli are rendered again
      }
      for (ManifestRow& row : rows) {
        std::pair<std::string, std::string> key(
            ManifestValue(row, "input_hash"), ManifestValue(row, "file"));
        previous.emplace(std::move(key), std::move(row));
      }
    }
  }

  // Which stimuli of the shard are up to date, which to render.
  struct Planned {
    size_t item;
    std::string file;
    std::optional<ManifestRow> row;
  };
  std::vector<Planned> plan;
  std::vector<size_t> to_render;            // indices into plan
  std::vector<const ManifestRow*> earlier;  // per plan entry, or nullptr
  for (size_t i = 0; i < items.size(); ++i) {
    if (!options.shard.Contains(items[i].hash)) continue;
    Planned p{i, StimulusFileName(items[i], options.format), std::nullopt};
    const auto it = previous.find({input_hashes[i], p.file});
    earlier.push_back(it != previous.end() ? &it->second : nullptr);
    plan.push_back(std::move(p));
  }
  // Up to date only if the file is the one its row describes, whole (its
  // size and SHA-256): a file that a full disk truncated, or that was
  // changed since, is rendered again.
  std::vector<uint8_t> verified(plan.size(), 0);
  tbb::parallel_for(size_t{0}, plan.size(), [&](size_t k) {
    verified[k] = earlier[k] != nullptr &&
                  FileMatchesRow((out / plan[k].file).string(), *earlier[k]);
  });
  for (size_t k = 0; k < plan.size(); ++k) {
    Planned& p = plan[k];
    if (verified[k]) {
      p.row = RedescribeRow(*earlier[k], static_cast<int>(p.item) + 1, p.file,
                            input_hashes[p.item], items[p.item]);
      ++summary.up_to_date;
    } else {
      to_render.push_back(k);
    }
  }
  summary.in_shard = static_cast<int>(plan.size());

  const std::string tsv_path = (out / ManifestFileName(options.shard)).string();
  const std::string json_path =
      (out / ManifestInfoFileName(options.shard)).string();
  summary.manifest_path = tsv_path;
  ManifestInfo info;
  info.generator = options.generator;
  info.fingerprint = summary.fingerprint;
  info.shard = options.shard;
  info.stimuli_total = summary.total;
  info.stimuli_in_shard = summary.in_shard;
  info.software_version = options.software_version;

  std::mutex mutex;  // guards plan[].row, counters, first_error, warnings
  std::condition_variable done_cv;
  std::string first_error;
  bool first_error_input = true;
  std::set<std::string> warnings;
  int rendered = 0;
  std::atomic<bool> stop{false};

  auto write_manifest = [&](bool final) -> std::string {
    std::vector<ManifestRow> rows;
    {
      std::lock_guard<std::mutex> lock(mutex);
      for (const Planned& p : plan) {
        if (p.row) rows.push_back(*p.row);
      }
    }
    // Every image was fsynced before its rename; the renames reach the
    // disk before the rows that list them.
    if (const Status synced = SyncDirectory(out.string()); !synced.ok()) {
      return synced.message();
    }
    const std::string text = FormatManifest(rows);
    info.rows = static_cast<int>(rows.size());
    info.complete = final && info.rows == info.stimuli_in_shard;
    info.manifest_sha256 = internal::Sha256Hex(text);
    std::string error = WriteIfChanged(tsv_path, text);
    if (error.empty())
      error = WriteIfChanged(json_path, FormatManifestInfo(info));
    return error;
  };

  if (!to_render.empty()) {
    // A format the image writer cannot write is bad input, found before
    // anything is rendered.
    const float probe = 0.5f;
    stimuli::ImageWriteOptions probe_options;
    probe_options.durability = Durability::kNoSync;
    const Status probed = stimuli::WriteImageFile(
        (staging.path() / ("probe." + options.format)).string(), 1, 1, 1,
        &probe, stimuli::SampleFormat::kUInt8, probe_options);
    if (!probed.ok()) {
      staging.Remove();
      if (created) fs::remove(out, ec);  // only if still empty
      return fail("--format " + options.format + ": " + probed.message(),
                  probed.code() != StatusCode::kIoError);
    }
    fs::remove(staging.path() / ("probe." + options.format), ec);

    StimulusRendererOptions renderer_options;
    renderer_options.backend = options.backend;
    renderer_options.caches = options.caches;
    renderer_options.threads_per_render = 0;  // within the arena below
    StimulusRenderer renderer(renderer_options);
    const int jobs = options.jobs > 0
                         ? options.jobs
                         : std::max(1, tbb::info::default_concurrency());
    auto render_one = [&](size_t k) {
      Planned& p = plan[to_render[k]];
      const StimulusItem& item = items[p.item];
      RenderedStimulus rendered_stimulus;
      std::string error;
      bool input = true;
      bool ok = renderer.Render(item.spec, &rendered_stimulus, &error);
      WrittenFile written;
      if (ok) {
        // Written to the staging folder, checked, renamed into place, then
        // read back: its size and SHA-256 go into its row.
        const stimuli::RenderResult& image = rendered_stimulus.image;
        const std::string target = (out / p.file).string();
        stimuli::ImageWriteOptions write;
        write.png_level = options.png_level;
        write.object_mask = &image.mask();
        write.temporary_path = (staging.path() / p.file).string();
        write.sync_folder = false;  // once, before the manifest lists it
        stimuli::ImageWriteResult result;
        Status status;
        {
          ::relief::ScopedStage stage("encode+write");
          status = stimuli::WriteImageFile(target, image.width, image.height,
                                           image.channels, image.pixels.data(),
                                           image.format, write, &result);
        }
        ok = status.ok();
        if (!ok) {
          error = status.message();
          input = status.code() == StatusCode::kInvalidInput;
        } else if (!DescribeWrittenFile(target, &written, &error) ||
                   written.bytes != result.bytes) {
          ok = false;
          input = false;
          if (error.empty()) {
            error = target + ": cannot write: the file on disk has " +
                    std::to_string(written.bytes) + " bytes, not " +
                    std::to_string(result.bytes);
          }
        }
      }
      std::lock_guard<std::mutex> lock(mutex);
      if (!ok) {
        if (first_error.empty()) {
          first_error = error;
          first_error_input = input;
        }
        stop = true;
      } else {
        p.row = MakeManifestRow(static_cast<int>(p.item) + 1, p.file,
                                input_hashes[p.item], item,
                                rendered_stimulus.statistics, written);
        for (const std::string& w : rendered_stimulus.image.warnings) {
          warnings.insert(w);
        }
        ++rendered;
      }
      done_cv.notify_all();
    };
    bool finished = false;
    std::thread worker([&] {
      tbb::task_arena arena(jobs);
      arena.execute([&] {
        tbb::parallel_for(
            tbb::blocked_range<size_t>(0, to_render.size(), 1),
            [&](const tbb::blocked_range<size_t>& r) {
              for (size_t k = r.begin(); k != r.end(); ++k) {
                if (stop || (options.cancel && options.cancel->load())) {
                  continue;
                }
                // Isolated, so that a thread waiting inside one render never
                // starts another stimulus on its stack.
                tbb::this_task_arena::isolate([&] { render_one(k); });
              }
            },
            tbb::simple_partitioner());
      });
      std::lock_guard<std::mutex> lock(mutex);
      finished = true;
      done_cv.notify_all();
    });

    const Clock::time_point render_start = Clock::now();
    Clock::time_point last_checkpoint = render_start;
    int checkpointed = 0;
    while (true) {
      GenerateProgress progress;
      bool all_done = false;
      {
        std::unique_lock<std::mutex> lock(mutex);
        done_cv.wait_for(lock, std::chrono::milliseconds(100),
                         [&] { return finished; });
        all_done = finished;
        progress.done = rendered;
      }
      progress.to_render = static_cast<int>(to_render.size());
      progress.up_to_date = summary.up_to_date;
      progress.elapsed_s =
          std::chrono::duration<double>(Clock::now() - render_start).count();
      if (options.progress) options.progress(progress);
      if (all_done) break;
      const Clock::time_point now = Clock::now();
      if (progress.done > checkpointed &&
          std::chrono::duration<double>(now - last_checkpoint).count() >=
              options.checkpoint_s) {
        const std::string error = write_manifest(false);
        if (!error.empty()) {
          std::lock_guard<std::mutex> lock(mutex);
          if (first_error.empty()) {
            first_error = error;
            first_error_input = false;
          }
          stop = true;
        }
        checkpointed = progress.done;
        last_checkpoint = now;
      }
    }
    worker.join();
  } else if (options.progress) {
    GenerateProgress progress;
    progress.up_to_date = summary.up_to_date;
    options.progress(progress);
  }

  summary.rendered = rendered;
  summary.cancelled = first_error.empty() && options.cancel &&
                      options.cancel->load() &&
                      rendered < static_cast<int>(to_render.size());
  summary.warnings.assign(warnings.begin(), warnings.end());
  const std::string write_error = write_manifest(first_error.empty());
  staging.Remove();
  summary.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  if (!first_error.empty()) return fail(first_error, first_error_input);
  if (!write_error.empty()) return fail(write_error, false);
  return summary;
}

}  // namespace relief::protocols
