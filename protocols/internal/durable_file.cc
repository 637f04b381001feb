#include "durable_file.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

namespace relief::protocols::internal {
namespace {

std::string Errno(const std::string& what, const std::string& path) {
  return what + " " + path + ": " + std::strerror(errno);
}

std::string WriteAll(int fd, std::string_view bytes, const std::string& path) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return Errno("cannot write", path);
    }
    done += static_cast<size_t>(n);
  }
  return "";
}

std::string ParentOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

}  // namespace

std::string SyncDirectory(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return Errno("cannot open folder", path);
  std::string error;
  if (::fsync(fd) != 0 && errno != EINVAL) error = Errno("cannot sync", path);
  ::close(fd);
  return error;
}

std::string AtomicWriteFile(const std::string& path, std::string_view content) {
  const std::string temp = path + ".tmp";
  const int fd =
      ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Errno("cannot create", temp);
  std::string error = WriteAll(fd, content, temp);
  if (error.empty() && ::fsync(fd) != 0) error = Errno("cannot sync", temp);
  if (::close(fd) != 0 && error.empty()) error = Errno("cannot close", temp);
  if (!error.empty()) {
    ::unlink(temp.c_str());
    return error;
  }
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    error = Errno("cannot rename onto", path);
    ::unlink(temp.c_str());
    return error;
  }
  return SyncDirectory(ParentOf(path));
}

bool ReadWholeFile(const std::string& path, std::string* content,
                   std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = Errno("cannot read", path);
    return false;
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) {
    *error = "cannot read " + path;
    return false;
  }
  *content = buffer.str();
  return true;
}

DurableAppender::~DurableAppender() { Close(); }

std::string DurableAppender::Open(const std::string& path, int lock_wait_ms) {
  Close();
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) return Errno("cannot open for appending", path);
  path_ = path;
  for (int waited = 0;; waited += 10) {
    if (::flock(fd_, LOCK_EX | LOCK_NB) == 0) return "";
    if (errno != EWOULDBLOCK && errno != EINTR) {
      const std::string error = Errno("cannot lock", path);
      Close();
      return error;
    }
    if (waited >= lock_wait_ms) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  Close();
  return path + " is in use by another process";
}

std::string DurableAppender::Append(std::string_view bytes) {
  if (fd_ < 0) return "log " + path_ + " is not open";
  std::string error = WriteAll(fd_, bytes, path_);
  if (!error.empty()) return error;
  if (::fsync(fd_) != 0) return Errno("cannot sync", path_);
  return "";
}

void DurableAppender::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

std::string TruncateTornLine(const std::string& path, size_t* removed) {
  *removed = 0;
  std::string content, error;
  if (!ReadWholeFile(path, &content, &error)) return error;
  if (content.empty() || content.back() == '\n') return "";
  const size_t last = content.find_last_of('\n');
  const size_t keep = last == std::string::npos ? 0 : last + 1;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) return Errno("cannot open", path);
  if (::ftruncate(fd, static_cast<off_t>(keep)) != 0) {
    error = Errno("cannot truncate", path);
  } else if (::fsync(fd) != 0) {
    error = Errno("cannot sync", path);
  }
  ::close(fd);
  if (error.empty()) *removed = content.size() - keep;
  return error;
}

}  // namespace relief::protocols::internal
