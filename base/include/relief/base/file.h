// Files, read with a bound and written so that nothing half-written ever
// sits under its final name (POSIX).
//
// Reading: only regular files are read (a FIFO, a device such as /dev/zero,
// a directory or a socket is refused before anything blocks), and never more
// than the caller's byte limit. Writing: WriteFileAtomic writes a temporary
// file beside the target, checks every write, flush and close, optionally
// fsyncs, and renames it into place; DurableAppender appends whole records;
// FileLock keeps two processes out of one file or folder.
// Every failure comes back as a Status whose one-line message names the
// file; write failures are StatusCode::kIoError (exit status 1), unreadable
// or oversized inputs kInvalidInput (exit status 2).
#ifndef RELIEF_BASE_FILE_H_
#define RELIEF_BASE_FILE_H_

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include "relief/base/status.h"

namespace relief {

/// The size limit for text inputs (protocols, tables, trial logs, meshes
/// and materials) unless a reader states its own: 16 MiB.
inline constexpr int64_t kMaxTextFileBytes = int64_t{16} << 20;

/// Ok when `path` names an existing regular file (symbolic links followed).
/// Otherwise kInvalidInput: "PATH: no such file", "PATH: is a folder",
/// "PATH: not a regular file (a FIFO, device or socket)". `what` names the
/// role in the message ("texture", "protocol"); empty for none.
Status CheckRegularFile(const std::string& path, std::string_view what = "");

/// The size of the regular file `path` in bytes, or the error of
/// CheckRegularFile.
Result<int64_t> RegularFileSize(const std::string& path,
                                std::string_view what = "");

/// Reads the whole regular file `path`. Refuses (kInvalidInput, one line
/// naming the file and the limit) files larger than `max_bytes`, without
/// reading them; the limit is checked again while reading, so a file that
/// grows meanwhile is refused too.
Result<std::string> ReadFile(const std::string& path,
                             int64_t max_bytes = kMaxTextFileBytes,
                             std::string_view what = "");

/// ReadFile's checks and errors, but the file handed to `piece` a part of
/// at most 64 KiB at a time instead of kept whole (for a digest of a large
/// file). `size` (if not null) gets the file's size before the first part.
/// Returns the number of bytes read.
Result<int64_t> ReadFilePieces(
    const std::string& path, int64_t max_bytes, std::string_view what,
    const std::function<void(std::string_view)>& piece,
    int64_t* size = nullptr);

enum class Durability {
  /// Written, flushed, closed and renamed; the kernel decides when the
  /// bytes reach the disk.
  kNoSync,
  /// Also fsynced (file, then folder) before returning: survives a crash.
  kSync,
};

/// Writes `content` to `path` so that readers see the old file or the new
/// one, never a mixture or a truncated file: a uniquely named temporary file
/// beside it (".NAME.PID.N.tmp") is written in full, closed and renamed over
/// `path`. Any failure (a full disk, a read-only folder) removes the
/// temporary file, leaves `path` as it was and returns kIoError naming the
/// path. A `path` that exists and is not a regular file (a folder, a device
/// such as /dev/null, a FIFO) is not replaced: kInvalidInput.
Status WriteFileAtomic(const std::string& path, std::string_view content,
                       Durability durability = Durability::kSync);

/// Creates the new file `path` (refusing one that exists), writes `content`
/// in full, fsyncs it with kSync and closes it; no temporary file and no
/// rename, for files in a folder that only this process writes (a staged
/// folder renamed into place later). kIoError "cannot create|write|sync
/// PATH: REASON" on failure (a partly written file is left for the caller's
/// clean-up of its folder).
Status WriteNewFile(const std::string& path, std::string_view content,
                    Durability durability = Durability::kSync);

/// A temporary file name beside `path` for writers that cannot take a
/// buffer (image encoders): write it, then CommitTemporary().
std::string TemporaryPathFor(const std::string& path);

/// Removes the temporary files of TemporaryPathFor(path) left behind by
/// processes that no longer run (a writer that was killed); temporaries of
/// live processes are kept. Returns how many were removed.
int RemoveStaleTemporaries(const std::string& path);

/// The same for every file of the folder `dir` (not its subfolders).
int RemoveStaleTemporariesIn(const std::string& dir);

/// Renames a fully written `temporary` onto `path` (fsyncing both the file
/// and the folder with kSync). On failure removes `temporary`.
Status CommitTemporary(const std::string& temporary, const std::string& path,
                       Durability durability = Durability::kSync);

/// fsyncs a folder so that a rename or a new entry in it survives a crash.
Status SyncDirectory(const std::string& path);

/// An append-only file that holds an exclusive advisory lock (flock) while
/// open, so that two processes never write one log.
class DurableAppender {
 public:
  DurableAppender() = default;
  ~DurableAppender();
  DurableAppender(const DurableAppender&) = delete;
  DurableAppender& operator=(const DurableAppender&) = delete;

  /// Opens an existing file for appending and locks it; waits up to
  /// `lock_wait_ms` for a process that is exiting (e.g. one just killed) to
  /// let go, then fails with "PATH is in use by another process".
  Status Open(const std::string& path, int lock_wait_ms = 3000);
  /// Appends `bytes` in full; with kSync also fsyncs before returning.
  Status Append(std::string_view bytes,
                Durability durability = Durability::kSync);
  /// fsyncs what was appended so far.
  Status Sync();
  bool is_open() const { return fd_ >= 0; }
  void Close();

 private:
  int fd_ = -1;
  std::string path_;
};

/// An exclusive advisory lock (flock) on a lock file, held while the object
/// lives or until Release(); the kernel releases it when the process dies,
/// so a killed holder never leaves a stale lock. The holder writes "PID
/// HOST" into the lock file (and empties it on Release), so that a process
/// that finds the lock taken can say who holds it. Locks taken through two
/// FileLock objects (or two open() calls) exclude each other even within
/// one process.
class FileLock {
 public:
  FileLock() = default;
  ~FileLock();
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

  /// Releases any lock this object holds, creates `path` if needed and locks
  /// it, polling every 10 ms for up to `wait_ms` while another holder keeps
  /// it. On failure kIoError: "cannot create the lock file PATH: REASON",
  /// "cannot lock PATH: REASON", or, with busy() true, "PATH is held by
  /// another process (HOLDER) for more than S s" (without "(HOLDER)" when
  /// the holder did not say; "for more than" only when `wait_ms` > 0).
  Status Acquire(const std::string& path, int wait_ms);
  /// Acquire without waiting.
  Status TryAcquire(const std::string& path) { return Acquire(path, 0); }

  /// Whether this object holds its lock now.
  bool held() const { return fd_ >= 0; }
  /// After a failed Acquire: whether it failed because another holder kept
  /// the lock (not because the file could not be created or locked).
  bool busy() const { return busy_; }
  /// After a busy failure: "process PID on HOST" as the holder wrote it
  /// into the lock file; empty when it did not (another kind of locker, or
  /// one that has not written yet).
  const std::string& holder() const { return holder_; }
  /// The lock file of the last Acquire.
  const std::string& path() const { return path_; }

  /// Empties the lock file and releases the lock (nothing when not held).
  void Release();

 private:
  int fd_ = -1;
  bool busy_ = false;
  std::string holder_;
  std::string path_;
};

/// If the file does not end with '\n', truncates it after its last '\n'
/// (removing a line that a crash cut short) and fsyncs it. Sets *removed to
/// the number of bytes removed.
Status TruncateTornLine(const std::string& path, size_t* removed);

}  // namespace relief

#endif  // RELIEF_BASE_FILE_H_
