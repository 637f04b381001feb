// Files, read with a bound and written so that nothing half-written ever
// sits under its final name (POSIX).
//
// Reading: only regular files are read (a FIFO, a device such as /dev/zero,
// a directory or a socket is refused before anything blocks), and never more
// than the caller's byte limit. Writing: WriteFileAtomic writes a temporary
// file beside the target, checks every write, flush and close, optionally
// fsyncs, and renames it into place; DurableAppender appends whole records.
// Every failure comes back as a Status whose one-line message names the
// file; write failures are StatusCode::kIoError (exit status 1), unreadable
// or oversized inputs kInvalidInput (exit status 2).
#ifndef RELIEF_BASE_FILE_H_
#define RELIEF_BASE_FILE_H_

#include <cstdint>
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

/// If the file does not end with '\n', truncates it after its last '\n'
/// (removing a line that a crash cut short) and fsyncs it. Sets *removed to
/// the number of bytes removed.
Status TruncateTornLine(const std::string& path, size_t* removed);

}  // namespace relief

#endif  // RELIEF_BASE_FILE_H_
