#include "relief/base/file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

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
