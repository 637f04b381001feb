// Crash-safe file operations (POSIX): atomic replacement, durable appends,
// and repair of a torn last line.
#ifndef RELIEF_PROTOCOLS_INTERNAL_DURABLE_FILE_H_
#define RELIEF_PROTOCOLS_INTERNAL_DURABLE_FILE_H_

#include <string>
#include <string_view>

namespace relief::protocols::internal {

/// Writes `content` to `path` so that readers see the old file or the new
/// one, never a mixture: a temporary file beside it is written, fsynced and
/// renamed over `path`, then the folder is fsynced. Returns "" or an error
/// message naming the path.
std::string AtomicWriteFile(const std::string& path, std::string_view content);

/// fsyncs a folder so that a rename or a new entry in it survives a crash.
std::string SyncDirectory(const std::string& path);

/// Reads a whole file; returns false and sets *error on failure.
bool ReadWholeFile(const std::string& path, std::string* content,
                   std::string* error);

/// An append-only file whose every Append() reaches the disk (write + fsync)
/// before it returns.
class DurableAppender {
 public:
  DurableAppender() = default;
  ~DurableAppender();
  DurableAppender(const DurableAppender&) = delete;
  DurableAppender& operator=(const DurableAppender&) = delete;

  /// Opens an existing file for appending and takes an exclusive advisory
  /// lock on it (flock), so that two processes never write one log; waits
  /// up to `lock_wait_ms` for a process that is exiting (e.g. one just
  /// killed) to let go. Returns "" or an error.
  std::string Open(const std::string& path, int lock_wait_ms = 3000);
  /// Appends `bytes` in full, then fsyncs. Returns "" or an error.
  std::string Append(std::string_view bytes);
  bool is_open() const { return fd_ >= 0; }
  void Close();

 private:
  int fd_ = -1;
  std::string path_;
};

/// If the file does not end with '\n', truncates it after its last '\n'
/// (removing a line that a crash cut short) and fsyncs it. Sets *removed to
/// the number of bytes removed. Returns "" or an error.
std::string TruncateTornLine(const std::string& path, size_t* removed);

}  // namespace relief::protocols::internal

#endif  // RELIEF_PROTOCOLS_INTERNAL_DURABLE_FILE_H_
