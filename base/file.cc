#include "relief/base/file.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "relief/base/format.h"

namespace relief {
namespace {

std::string Errno(std::string_view what, const std::string& path) {
  return std::string(what) + " " + path + ": " + std::strerror(errno);
}

std::string Role(std::string_view what, const std::string& path) {
  return what.empty() ? path : std::string(what) + " " + path;
}

Status WriteAll(int fd, std::string_view bytes, const std::string& path) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return Status::IoError(Errno("cannot write", path));
    }
    done += static_cast<size_t>(n);
  }
  return Status::Ok();
}

std::string ParentOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

}  // namespace

Status CheckRegularFile(const std::string& path, std::string_view what) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT || errno == ENOTDIR) {
      return Status::InvalidInput(Role(what, path) + ": no such file");
    }
    return Status::InvalidInput(Errno("cannot read", Role(what, path)));
  }
  if (S_ISDIR(st.st_mode)) {
    return Status::InvalidInput(Role(what, path) + ": is a folder");
  }
  if (!S_ISREG(st.st_mode)) {
    return Status::InvalidInput(Role(what, path) +
                                ": not a regular file (a FIFO, device or "
                                "socket)");
  }
  return Status::Ok();
}

Result<int64_t> RegularFileSize(const std::string& path,
                                std::string_view what) {
  RELIEF_RETURN_IF_ERROR(CheckRegularFile(path, what));
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    return Status::InvalidInput(Errno("cannot read", Role(what, path)));
  }
  return static_cast<int64_t>(st.st_size);
}

Result<int64_t> ReadFilePieces(
    const std::string& path, int64_t max_bytes, std::string_view what,
    const std::function<void(std::string_view)>& piece, int64_t* size) {
  RELIEF_ASSIGN_OR_RETURN(const int64_t stat_size, RegularFileSize(path, what));
  const std::string too_large = Role(what, path) +
                                ": larger than the limit of " +
                                std::to_string(max_bytes) + " bytes";
  if (stat_size > max_bytes) return Status::InvalidInput(too_large);
  if (size != nullptr) *size = stat_size;
  // O_NONBLOCK: if the path was swapped for a FIFO since the check, open
  // must not wait for a writer.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) {
    return Status::InvalidInput(Errno("cannot read", Role(what, path)));
  }
  struct stat st;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return Status::InvalidInput(Role(what, path) +
                                ": not a regular file (a FIFO, device or "
                                "socket)");
  }
  int64_t total = 0;
  char buffer[1 << 16];
  while (true) {
    const ssize_t n = ::read(fd, buffer, sizeof(buffer));
    if (n < 0) {
      if (errno == EINTR) continue;
      const Status error =
          Status::InvalidInput(Errno("cannot read", Role(what, path)));
      ::close(fd);
      return error;
    }
    if (n == 0) break;
    if (total + n > max_bytes) {
      ::close(fd);
      return Status::InvalidInput(too_large);
    }
    piece(std::string_view(buffer, static_cast<size_t>(n)));
    total += n;
  }
  ::close(fd);
  return total;
}

Result<std::string> ReadFile(const std::string& path, int64_t max_bytes,
                             std::string_view what) {
  std::string content;
  int64_t size = 0;
  RELIEF_RETURN_IF_ERROR(ReadFilePieces(
                             path, max_bytes, what,
                             [&](std::string_view piece) {
                               if (content.empty()) {
                                 content.reserve(static_cast<size_t>(size));
                               }
                               content.append(piece);
                             },
                             &size)
                             .status());
  return content;
}

std::string TemporaryPathFor(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const size_t slash = path.find_last_of('/');
  const std::string dir =
      slash == std::string::npos ? "" : path.substr(0, slash + 1);
  const std::string name =
      slash == std::string::npos ? path : path.substr(slash + 1);
  return dir + "." + name + "." + std::to_string(::getpid()) + "." +
         std::to_string(counter.fetch_add(1)) + ".tmp";
}

namespace {

// Removes from `dir` (ending in '/', or empty for the working folder) the
// files ".NAME.PID.N.tmp" whose name starts with `prefix` (".NAME." for
// one file's temporaries, "." for all) and whose writer PID is not alive.
int RemoveDeadTemporaries(const std::string& dir, const std::string& prefix) {
  DIR* d = ::opendir(dir.empty() ? "." : dir.c_str());
  if (d == nullptr) return 0;
  int removed = 0;
  while (const dirent* e = ::readdir(d)) {
    const std::string_view name(e->d_name);
    if (!name.starts_with(prefix) || !name.starts_with(".") ||
        !name.ends_with(".tmp")) {
      continue;
    }
    // ".NAME.PID.N.tmp": the writer's PID is the third field from the end.
    const std::string_view stem = name.substr(0, name.size() - 4);
    const size_t counter_dot = stem.find_last_of('.');
    if (counter_dot == std::string_view::npos || counter_dot == 0) continue;
    const size_t pid_dot = stem.find_last_of('.', counter_dot - 1);
    if (pid_dot == std::string_view::npos || pid_dot == 0) continue;
    const std::string pid_text(
        stem.substr(pid_dot + 1, counter_dot - pid_dot - 1));
    const std::string counter_text(stem.substr(counter_dot + 1));
    char* end = nullptr;
    const long pid = std::strtol(pid_text.c_str(), &end, 10);
    if (pid_text.empty() || *end != '\0' || pid <= 0) continue;
    std::strtol(counter_text.c_str(), &end, 10);
    if (counter_text.empty() || *end != '\0') continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM) continue;
    const std::string full = dir + std::string(name);
    if (::unlink(full.c_str()) == 0) ++removed;
  }
  ::closedir(d);
  return removed;
}

}  // namespace

int RemoveStaleTemporaries(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const std::string dir =
      slash == std::string::npos ? "" : path.substr(0, slash + 1);
  const std::string name =
      slash == std::string::npos ? path : path.substr(slash + 1);
  return RemoveDeadTemporaries(dir, "." + name + ".");
}

int RemoveStaleTemporariesIn(const std::string& dir) {
  std::string d = dir;
  if (!d.empty() && d.back() != '/') d += '/';
  return RemoveDeadTemporaries(d, ".");
}

Status SyncDirectory(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return Status::IoError(Errno("cannot open folder", path));
  Status status;
  if (::fsync(fd) != 0 && errno != EINVAL) {
    status = Status::IoError(Errno("cannot sync", path));
  }
  ::close(fd);
  return status;
}

Status CommitTemporary(const std::string& temporary, const std::string& path,
                       Durability durability) {
  if (durability == Durability::kSync) {
    const int fd = ::open(temporary.c_str(), O_RDONLY | O_CLOEXEC);
    Status status;
    if (fd < 0) {
      status = Status::IoError(Errno("cannot open", temporary));
    } else {
      if (::fsync(fd) != 0) {
        status = Status::IoError(Errno("cannot sync", path));
      }
      ::close(fd);
    }
    if (!status.ok()) {
      ::unlink(temporary.c_str());
      return status;
    }
  }
  if (::rename(temporary.c_str(), path.c_str()) != 0) {
    const Status status = Status::IoError(Errno("cannot rename onto", path));
    ::unlink(temporary.c_str());
    return status;
  }
  if (durability == Durability::kSync) return SyncDirectory(ParentOf(path));
  return Status::Ok();
}

Status WriteNewFile(const std::string& path, std::string_view content,
                    Durability durability) {
  const int fd =
      ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return Status::IoError(Errno("cannot create", path));
  Status status = WriteAll(fd, content, path);
  if (status.ok() && durability == Durability::kSync && ::fsync(fd) != 0) {
    status = Status::IoError(Errno("cannot sync", path));
  }
  if (::close(fd) != 0 && status.ok()) {
    status = Status::IoError(Errno("cannot write", path));
  }
  return status;
}

Status WriteFileAtomic(const std::string& path, std::string_view content,
                       Durability durability) {
  // The rename would replace a folder, device or FIFO (/dev/null) with the
  // file: refused, the path named.
  struct stat st;
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    return Status::InvalidInput(path +
                                ": exists and is not a regular file (a "
                                "folder, device or FIFO); not replaced");
  }
  const std::string temp = TemporaryPathFor(path);
  const int fd =
      ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return Status::IoError(Errno("cannot create", path));
  Status status = WriteAll(fd, content, path);
  if (status.ok() && durability == Durability::kSync && ::fsync(fd) != 0) {
    status = Status::IoError(Errno("cannot sync", path));
  }
  if (::close(fd) != 0 && status.ok()) {
    status = Status::IoError(Errno("cannot write", path));
  }
  if (!status.ok()) {
    ::unlink(temp.c_str());
    return status;
  }
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    status = Status::IoError(Errno("cannot rename onto", path));
    ::unlink(temp.c_str());
    return status;
  }
  if (durability == Durability::kSync) return SyncDirectory(ParentOf(path));
  return Status::Ok();
}

DurableAppender::~DurableAppender() { Close(); }

Status DurableAppender::Open(const std::string& path, int lock_wait_ms) {
  Close();
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) return Status::IoError(Errno("cannot open for appending", path));
  path_ = path;
  for (int waited = 0;; waited += 10) {
    if (::flock(fd_, LOCK_EX | LOCK_NB) == 0) return Status::Ok();
    if (errno != EWOULDBLOCK && errno != EINTR) {
      const Status error = Status::IoError(Errno("cannot lock", path));
      Close();
      return error;
    }
    if (waited >= lock_wait_ms) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  Close();
  return Status::IoError(path + " is in use by another process");
}

Status DurableAppender::Append(std::string_view bytes, Durability durability) {
  if (fd_ < 0) return Status::Internal("log " + path_ + " is not open");
  RELIEF_RETURN_IF_ERROR(WriteAll(fd_, bytes, path_));
  if (durability == Durability::kSync) return Sync();
  return Status::Ok();
}

Status DurableAppender::Sync() {
  if (fd_ < 0) return Status::Internal("log " + path_ + " is not open");
  if (::fsync(fd_) != 0) return Status::IoError(Errno("cannot sync", path_));
  return Status::Ok();
}

void DurableAppender::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

FileLock::~FileLock() { Release(); }

namespace {

// "PID HOST" of this process, as a holder writes it into its lock file.
std::string HolderLine() {
  char host[256] = {};
  if (::gethostname(host, sizeof(host) - 1) != 0) host[0] = '\0';
  return std::to_string(::getpid()) + " " + host + "\n";
}

// "process PID on HOST" from a lock file's "PID HOST" line; empty when the
// file holds no such line, or names a process of this host that is gone.
std::string ReadHolder(int fd) {
  char buffer[300] = {};
  const ssize_t n = ::pread(fd, buffer, sizeof(buffer) - 1, 0);
  if (n <= 0) return "";
  const std::string line(buffer, static_cast<size_t>(n));
  const size_t space = line.find(' ');
  const size_t end = line.find('\n');
  if (space == std::string::npos || end == std::string::npos || space == 0 ||
      end < space) {
    return "";
  }
  const std::string pid = line.substr(0, space);
  const std::string host = line.substr(space + 1, end - space - 1);
  if (pid.find_first_not_of("0123456789") != std::string::npos ||
      pid.size() > 9) {
    return "";
  }
  char here[256] = {};
  if (::gethostname(here, sizeof(here) - 1) == 0 && host == here &&
      ::kill(static_cast<pid_t>(std::stol(pid)), 0) != 0 && errno == ESRCH) {
    return "";
  }
  return "process " + pid + (host.empty() ? "" : " on " + host);
}

}  // namespace

Status FileLock::Acquire(const std::string& path, int wait_ms) {
  Release();
  busy_ = false;
  holder_.clear();
  path_ = path;
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    return Status::IoError(Errno("cannot create the lock file", path));
  }
  for (int waited = 0;; waited += 10) {
    if (::flock(fd_, LOCK_EX | LOCK_NB) == 0) {
      // Who holds it, for the message of a process that finds it taken; a
      // failure to say so leaves the lock held all the same.
      const std::string line = HolderLine();
      if (::ftruncate(fd_, 0) == 0) {
        (void)!::pwrite(fd_, line.data(), line.size(), 0);
      }
      return Status::Ok();
    }
    if (errno != EWOULDBLOCK && errno != EINTR) {
      const Status error = Status::IoError(Errno("cannot lock", path));
      ::close(fd_);
      fd_ = -1;
      return error;
    }
    if (waited >= wait_ms) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  busy_ = true;
  holder_ = ReadHolder(fd_);
  ::close(fd_);
  fd_ = -1;
  std::string message = path + " is held by another process";
  if (!holder_.empty()) message += " (" + holder_ + ")";
  if (wait_ms > 0) {
    message += " for more than " + FormatNumber(wait_ms / 1000.0) + " s";
  }
  return Status::IoError(message);
}

void FileLock::Release() {
  if (fd_ < 0) return;
  // Emptied while still held, so that no later reader names this process.
  (void)!::ftruncate(fd_, 0);
  ::close(fd_);  // closing releases the flock
  fd_ = -1;
}

Status TruncateTornLine(const std::string& path, size_t* removed) {
  *removed = 0;
  // Logs may exceed the text limit; they are read whole here regardless.
  RELIEF_ASSIGN_OR_RETURN(const std::string content,
                          ReadFile(path, int64_t{1} << 40));
  if (content.empty() || content.back() == '\n') return Status::Ok();
  const size_t last = content.find_last_of('\n');
  const size_t keep = last == std::string::npos ? 0 : last + 1;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) return Status::IoError(Errno("cannot open", path));
  Status status;
  if (::ftruncate(fd, static_cast<off_t>(keep)) != 0) {
    status = Status::IoError(Errno("cannot truncate", path));
  } else if (::fsync(fd) != 0) {
    status = Status::IoError(Errno("cannot sync", path));
  }
  ::close(fd);
  if (status.ok()) *removed = content.size() - keep;
  return status;
}

}  // namespace relief
