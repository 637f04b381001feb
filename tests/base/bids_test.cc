#include "relief/base/bids.h"

#include <gtest/gtest.h>

#include <string>

namespace relief {
namespace {

TEST(BidsLabelTest, LettersAndDigitsOnly) {
  EXPECT_TRUE(IsBidsLabel("sim01"));
  EXPECT_TRUE(IsBidsLabel("P7"));
  EXPECT_FALSE(IsBidsLabel(""));
  EXPECT_FALSE(IsBidsLabel("p-01"));
  EXPECT_FALSE(IsBidsLabel("p_01"));
  EXPECT_FALSE(IsBidsLabel("../x"));
  EXPECT_FALSE(IsBidsLabel("a b"));
  EXPECT_FALSE(IsBidsLabel("caf\xc3\xa9"));
  EXPECT_TRUE(IsBidsLabel(std::string(kMaxBidsLabelLength, 'a')));
  EXPECT_FALSE(IsBidsLabel(std::string(kMaxBidsLabelLength + 1, 'a')));
}

}  // namespace
}  // namespace relief
