#include "relief/base/text.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace relief {
namespace {

using ::testing::ElementsAre;

TEST(SplitTest, KeepsEmptyFields) {
  EXPECT_THAT(Split("a,,b", ','), ElementsAre("a", "", "b"));
  EXPECT_THAT(Split("", ','), ElementsAre(""));
  EXPECT_THAT(Split("a,", ','), ElementsAre("a", ""));
  EXPECT_THAT(Split("x\ty", '\t'), ElementsAre("x", "y"));
}

TEST(TrimTest, AsciiWhiteSpace) {
  EXPECT_EQ(Trim("  a b \r\n"), "a b");
  EXPECT_EQ(Trim(" \t "), "");
  EXPECT_EQ(Trim(""), "");
}

TEST(ParseTest, WholeFiniteNumbersOnly) {
  EXPECT_EQ(ParseDouble("0.25"), 0.25);
  EXPECT_EQ(ParseDouble("-1e3"), -1000.0);
  EXPECT_FALSE(ParseDouble(""));
  EXPECT_FALSE(ParseDouble(" 1"));
  EXPECT_FALSE(ParseDouble("1x"));
  EXPECT_FALSE(ParseDouble("nan"));
  EXPECT_FALSE(ParseDouble("inf"));
  EXPECT_FALSE(ParseDouble("1e999"));
  EXPECT_EQ(ParseInteger("42"), 42);
  EXPECT_EQ(ParseInteger("-7"), -7);
  EXPECT_FALSE(ParseInteger("4.2"));
  EXPECT_FALSE(ParseInteger("99999999999999999999"));
  EXPECT_FALSE(ParseInteger(""));
}

TEST(EscapeOneLineTest, ControlCharactersEscaped) {
  EXPECT_EQ(EscapeOneLine("a\nb\rc\td"), "a\\nb\\rc\\td");
  EXPECT_EQ(EscapeOneLine(std::string("x\x01y\x7f", 4)), "x\\x01y\\x7f");
  EXPECT_EQ(EscapeOneLine("plain"), "plain");
}

TEST(CollapseWhitespaceTest, OneSpaceBetweenWords) {
  EXPECT_EQ(CollapseWhitespace("  error:\n  bad   value \n"),
            "error: bad value");
  EXPECT_EQ(CollapseWhitespace(""), "");
}

TEST(TsvFieldTest, NoSeparatorsLeft) {
  EXPECT_EQ(TsvField("a\tb\nc\rd"), "a b c d");
}

}  // namespace
}  // namespace relief
