#include "protocols/internal/durable_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "relief/base/format.h"
#include "relief/base/text.h"
#include "tests/protocols/test_util.h"

namespace relief::protocols::internal {
namespace {

using testing::ReadFile;
using testing::TempDir;
using testing::WriteFile;

TEST(DurableFileTest, AtomicWriteReplacesWholeAndLeavesNoTemporary) {
  TempDir dir;
  const std::string path = dir / "a.json";
  EXPECT_EQ(AtomicWriteFile(path, "one\n"), "");
  EXPECT_EQ(AtomicWriteFile(path, "two\n"), "");
  EXPECT_EQ(ReadFile(path), "two\n");
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  EXPECT_NE(AtomicWriteFile(dir / "missing/a.json", "x"), "");
}

TEST(DurableFileTest, AppendsReachTheFile) {
  TempDir dir;
  const std::string path = dir / "log.tsv";
  WriteFile(path, "h\n");
  DurableAppender log;
  ASSERT_EQ(log.Open(path), "");
  EXPECT_EQ(log.Append("1\n"), "");
  EXPECT_EQ(log.Append("2\n"), "");
  EXPECT_EQ(ReadFile(path), "h\n1\n2\n");
  DurableAppender missing;
  EXPECT_NE(missing.Open(dir / "nope.tsv"), "");
  EXPECT_NE(missing.Append("x"), "");
}

TEST(DurableFileTest, TruncateTornLineKeepsWholeLines) {
  TempDir dir;
  const std::string path = dir / "log.tsv";
  size_t removed = 99;
  WriteFile(path, "h\n1\n2");
  EXPECT_EQ(TruncateTornLine(path, &removed), "");
  EXPECT_EQ(removed, 1u);
  EXPECT_EQ(ReadFile(path), "h\n1\n");
  EXPECT_EQ(TruncateTornLine(path, &removed), "");
  EXPECT_EQ(removed, 0u);
  EXPECT_EQ(ReadFile(path), "h\n1\n");
  WriteFile(path, "no newline at all");
  EXPECT_EQ(TruncateTornLine(path, &removed), "");
  EXPECT_EQ(ReadFile(path), "");
}

TEST(TextTest, NumbersRoundTripInShortestForm) {
  EXPECT_EQ(FormatNumber(0.1), "0.1");
  EXPECT_EQ(FormatNumber(0.09), "0.09");
  EXPECT_EQ(FormatNumber(-0.0), "0");
  EXPECT_EQ(FormatNumber(40), "40");
  EXPECT_EQ(FormatNumber(1.0 / 3), "0.3333333333333333");
  EXPECT_EQ(FormatNumber(std::nan("")), "n/a");
  for (double x : {0.1 + 0.2, 1e-300, 123456.789, 0.06000000000000001}) {
    EXPECT_EQ(ParseDouble(FormatNumber(x)), x);
  }
  EXPECT_FALSE(ParseDouble("1.5x").has_value());
  EXPECT_FALSE(ParseDouble("").has_value());
  EXPECT_EQ(ParseInteger("-12"), -12);
  EXPECT_FALSE(ParseInteger("12.0").has_value());
}

}  // namespace
}  // namespace relief::protocols::internal
