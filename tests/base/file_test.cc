#include "relief/base/file.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

namespace relief {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    std::string pattern =
        (fs::temp_directory_path() / "relief-base-XXXXXX").string();
    path_ = ::mkdtemp(pattern.data());
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string operator/(const std::string& name) const {
    return path_ + "/" + name;
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void Put(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

int CountEntries(const std::string& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

TEST(WriteFileAtomicTest, ReplacesWholeAndLeavesNoTemporary) {
  TempDir dir;
  const std::string path = dir / "a.json";
  EXPECT_TRUE(WriteFileAtomic(path, "one\n").ok());
  EXPECT_TRUE(WriteFileAtomic(path, "two\n", Durability::kNoSync).ok());
  EXPECT_EQ(Slurp(path), "two\n");
  EXPECT_EQ(CountEntries(dir.path()), 1);
}

TEST(WriteFileAtomicTest, FailureIsAnIoErrorNamingThePath) {
  TempDir dir;
  const Status s = WriteFileAtomic(dir / "missing/a.json", "x");
  EXPECT_EQ(s.code(), StatusCode::kIoError);
  EXPECT_NE(s.message().find("missing/a.json"), std::string::npos);
  EXPECT_EQ(s.ExitCode(), 1);
}

TEST(WriteFileAtomicTest, NeverReplacesAFolderDeviceOrFifo) {
  TempDir dir;
  const std::string fifo = dir / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  fs::create_directory(dir / "sub");
  for (const std::string& path : {fifo, dir / "sub"}) {
    const Status s = WriteFileAtomic(path, "x");
    EXPECT_EQ(s.code(), StatusCode::kInvalidInput) << path;
    EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
  }
  struct stat st;
  ASSERT_EQ(::stat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  EXPECT_TRUE(fs::is_directory(dir / "sub"));
  EXPECT_EQ(CountEntries(dir.path()), 2);  // no temporary left
}

TEST(DurableAppenderTest, FullDiskIsAnIoError) {
  // /dev/full fails every write with ENOSPC.
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  DurableAppender full;
  ASSERT_TRUE(full.Open("/dev/full").ok());
  const Status s = full.Append("data", Durability::kNoSync);
  EXPECT_EQ(s.code(), StatusCode::kIoError);
  EXPECT_NE(s.message().find("/dev/full"), std::string::npos);
}

TEST(ReadFileTest, ReadsRegularFilesWithinTheLimit) {
  TempDir dir;
  const std::string path = dir / "p.toml";
  Put(path, "abc");
  const Result<std::string> r = ReadFile(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(*r, "abc");
  EXPECT_EQ(*RegularFileSize(path), 3);
}

TEST(ReadFileTest, RefusesLargeFilesWithoutReadingThem) {
  TempDir dir;
  const std::string path = dir / "big.tsv";
  Put(path, std::string(100, 'x'));
  const Result<std::string> r = ReadFile(path, 99, "table");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidInput);
  EXPECT_EQ(r.status().message(),
            "table " + path + ": larger than the limit of 99 bytes");
  EXPECT_TRUE(ReadFile(path, 100).ok());
}

TEST(ReadFileTest, RefusesSpecialFilesWithoutBlocking) {
  TempDir dir;
  const std::string fifo = dir / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& path : {fifo, std::string("/dev/zero")}) {
    const Result<std::string> r = ReadFile(path, kMaxTextFileBytes, "protocol");
    ASSERT_FALSE(r.ok()) << path;
    EXPECT_EQ(
        r.status().message(),
        "protocol " + path + ": not a regular file (a FIFO, device or socket)");
  }
  EXPECT_EQ(ReadFile(dir.path()).status().message(),
            dir.path() + ": is a folder");
  EXPECT_EQ(ReadFile(dir / "nope").status().message(),
            dir / "nope" + ": no such file");
  EXPECT_FALSE(CheckRegularFile(fifo).ok());
}

TEST(DurableAppenderTest, AppendsReachTheFile) {
  TempDir dir;
  const std::string path = dir / "log.tsv";
  Put(path, "h\n");
  DurableAppender log;
  ASSERT_TRUE(log.Open(path).ok());
  EXPECT_TRUE(log.Append("1\n").ok());
  EXPECT_TRUE(log.Append("2\n", Durability::kNoSync).ok());
  EXPECT_TRUE(log.Sync().ok());
  EXPECT_EQ(Slurp(path), "h\n1\n2\n");
  DurableAppender missing;
  EXPECT_FALSE(missing.Open(dir / "nope.tsv").ok());
  EXPECT_FALSE(missing.Append("x").ok());
}

TEST(DurableAppenderTest, SecondWriterIsRefused) {
  TempDir dir;
  const std::string path = dir / "log.tsv";
  Put(path, "h\n");
  DurableAppender first, second;
  ASSERT_TRUE(first.Open(path).ok());
  const Status s = second.Open(path, /*lock_wait_ms=*/20);
  EXPECT_EQ(s.message(), path + " is in use by another process");
  first.Close();
  EXPECT_TRUE(second.Open(path, 20).ok());
}

TEST(WriteNewFileTest, WritesANewFileAndRefusesAnExistingOne) {
  TempDir dir;
  const std::string path = dir / "new.txt";
  ASSERT_TRUE(WriteNewFile(path, "one\n").ok());
  EXPECT_EQ(Slurp(path), "one\n");
  const Status again = WriteNewFile(path, "two\n", Durability::kNoSync);
  EXPECT_EQ(again.code(), StatusCode::kIoError);
  EXPECT_EQ(again.message().rfind("cannot create " + path + ": ", 0), 0u)
      << again.message();
  EXPECT_EQ(Slurp(path), "one\n");
}

std::string HostName() {
  char host[256] = {};
  EXPECT_EQ(::gethostname(host, sizeof(host) - 1), 0);
  return host;
}

TEST(FileLockTest, ASecondHolderIsToldWhoHoldsIt) {
  TempDir dir;
  const std::string path = dir / "x.lock";
  FileLock first, second;
  ASSERT_TRUE(first.Acquire(path, 0).ok());
  EXPECT_TRUE(first.held());
  EXPECT_EQ(Slurp(path), std::to_string(::getpid()) + " " + HostName() + "\n");
  const Status busy = second.TryAcquire(path);
  EXPECT_EQ(busy.code(), StatusCode::kIoError);
  EXPECT_TRUE(second.busy());
  EXPECT_FALSE(second.held());
  const std::string holder =
      "process " + std::to_string(::getpid()) + " on " + HostName();
  EXPECT_EQ(second.holder(), holder);
  EXPECT_EQ(busy.message(),
            path + " is held by another process (" + holder + ")");
  const Status waited = second.Acquire(path, 30);
  EXPECT_EQ(waited.message(), path + " is held by another process (" + holder +
                                  ") for more than 0.03 s");
  first.Release();
  EXPECT_FALSE(first.held());
  EXPECT_EQ(Slurp(path), "");  // emptied: names no one once released
  ASSERT_TRUE(second.TryAcquire(path).ok());
  EXPECT_FALSE(second.busy());
  EXPECT_TRUE(second.held());
}

TEST(FileLockTest, TheDestructorReleasesAndAWaiterGetsTheLock) {
  TempDir dir;
  const std::string path = dir / "x.lock";
  auto first = std::make_unique<FileLock>();
  ASSERT_TRUE(first->Acquire(path, 0).ok());
  std::thread releaser([&first] {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    first.reset();
  });
  FileLock second;
  // Waits (polling) until the destructor lets go; the generous bound is
  // never reached unless the release is lost.
  const Status s = second.Acquire(path, 60000);
  releaser.join();
  EXPECT_TRUE(s.ok()) << s.message();
  EXPECT_TRUE(second.held());
}

TEST(FileLockTest, AnotherKindOfLockerIsReportedWithoutAName) {
  TempDir dir;
  const std::string path = dir / "x.lock";
  // A stale line of a process that no longer exists names no one.
  Put(path, "999999999 " + HostName() + "\n");
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX), 0);
  FileLock lock;
  const Status s = lock.TryAcquire(path);
  ::close(fd);
  EXPECT_TRUE(lock.busy());
  EXPECT_EQ(lock.holder(), "");
  EXPECT_EQ(s.message(), path + " is held by another process");
  EXPECT_TRUE(lock.TryAcquire(path).ok());  // released with its descriptor
}

TEST(FileLockTest, AMissingFolderIsAnIoErrorNotBusy) {
  TempDir dir;
  FileLock lock;
  const std::string path = dir / "no/such/folder/x.lock";
  const Status s = lock.Acquire(path, 1000);
  EXPECT_EQ(s.code(), StatusCode::kIoError);
  EXPECT_FALSE(lock.busy());
  EXPECT_FALSE(lock.held());
  EXPECT_EQ(s.message().rfind("cannot create the lock file " + path + ": ", 0),
            0u)
      << s.message();
}

TEST(TruncateTornLineTest, KeepsWholeLines) {
  TempDir dir;
  const std::string path = dir / "log.tsv";
  size_t removed = 99;
  Put(path, "h\n1\n2");
  EXPECT_TRUE(TruncateTornLine(path, &removed).ok());
  EXPECT_EQ(removed, 1u);
  EXPECT_EQ(Slurp(path), "h\n1\n");
  EXPECT_TRUE(TruncateTornLine(path, &removed).ok());
  EXPECT_EQ(removed, 0u);
  Put(path, "no newline at all");
  EXPECT_TRUE(TruncateTornLine(path, &removed).ok());
  EXPECT_EQ(Slurp(path), "");
}

TEST(TemporaryTest, CommitAndStaleRemoval) {
  TempDir dir;
  const std::string path = dir / "img.png";
  const std::string temp = TemporaryPathFor(path);
  EXPECT_EQ(fs::path(temp).parent_path(), fs::path(dir.path()));
  Put(temp, "png");
  EXPECT_TRUE(CommitTemporary(temp, path).ok());
  EXPECT_EQ(Slurp(path), "png");
  EXPECT_FALSE(fs::exists(temp));
  // A temporary of a live process (this one) stays; one of a process that
  // cannot exist goes.
  const std::string live = TemporaryPathFor(path);
  Put(live, "x");
  const std::string dead = dir / ".img.png.2147483646.0.tmp";
  Put(dead, "x");
  EXPECT_EQ(RemoveStaleTemporaries(path), 1);
  EXPECT_TRUE(fs::exists(live));
  EXPECT_FALSE(fs::exists(dead));
  // A whole folder: other files' dead temporaries go, other files stay.
  const std::string other_dead = dir / ".manifest.tsv.2147483646.3.tmp";
  Put(other_dead, "x");
  Put(dir / ".hidden", "x");
  Put(dir / "plain.tmp", "x");
  EXPECT_EQ(RemoveStaleTemporariesIn(dir.path()), 1);
  EXPECT_FALSE(fs::exists(other_dead));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(dir / ".hidden"));
  EXPECT_TRUE(fs::exists(dir / "plain.tmp"));
}

}  // namespace
}  // namespace relief
