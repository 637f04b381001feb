#include "relief/base/format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>

namespace relief {
namespace {

TEST(FormatNumberTest, PlainShortestRoundTripInTheLabRange) {
  EXPECT_EQ(FormatNumber(600000.0), "600000");
  EXPECT_EQ(FormatNumber(0.09), "0.09");
  EXPECT_EQ(FormatNumber(-2.5), "-2.5");
  EXPECT_EQ(FormatNumber(1e-5), "1e-05");
  EXPECT_EQ(FormatNumber(1e20), "1e+20");
  EXPECT_EQ(FormatNumber(0.0), "0");
  EXPECT_EQ(FormatNumber(-0.0), "0");
  const double third = 1.0 / 3.0;
  EXPECT_EQ(std::strtod(FormatNumber(third).c_str(), nullptr), third);
}

TEST(FormatNumberTest, UndefinedIsNa) {
  EXPECT_EQ(FormatNumber(std::nan("")), "n/a");
  EXPECT_EQ(FormatNumber(std::numeric_limits<double>::infinity()), "n/a");
  EXPECT_EQ(FormatNumber(std::optional<double>()), "n/a");
  EXPECT_EQ(FormatNumber(std::optional<double>(0.5)), "0.5");
}

TEST(FormatShortestTest, ShortAndSpelledOut) {
  EXPECT_EQ(FormatShortest(0.09), "0.09");
  EXPECT_EQ(FormatShortest(1e300), "1e+300");
  EXPECT_EQ(FormatShortest(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(FormatShortest(-std::numeric_limits<double>::infinity()), "-inf");
  EXPECT_EQ(FormatShortest(std::nan("")), "nan");
  EXPECT_LE(FormatShortest(-std::numeric_limits<double>::denorm_min()).size(),
            24u);
}

TEST(FormatFullTest, SeventeenDigits) {
  EXPECT_EQ(FormatFull(0.1), "0.10000000000000001");
  EXPECT_EQ(FormatFull(2.0), "2");
}

TEST(FormatFixedTest, DigitsAfterThePoint) {
  EXPECT_EQ(FormatFixed(3.14159, 2), "3.14");
  EXPECT_EQ(FormatFixed(-0.5, 0), "-0");
  EXPECT_EQ(FormatFixed(std::nan(""), 3), "n/a");
  // %f of a huge value is long but whole.
  EXPECT_EQ(FormatFixed(1e300, 1).size(), 303u);
}

TEST(FormatSignificantTest, SignificantDigits) {
  EXPECT_EQ(FormatSignificant(0.0123456, 3), "0.0123");
  EXPECT_EQ(FormatSignificant(123456.0, 3), "1.23e+05");
  EXPECT_EQ(FormatSignificant(std::numeric_limits<double>::infinity(), 3),
            "n/a");
}

}  // namespace
}  // namespace relief
