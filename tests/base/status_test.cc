#include "relief/base/status.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>

namespace relief {
namespace {

TEST(StatusTest, DefaultIsOk) {
  const Status s;
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kOk);
  EXPECT_EQ(s.message(), "");
  EXPECT_EQ(s.ExitCode(), 0);
}

TEST(StatusTest, ExitCodesFollowTheCommandLineContract) {
  EXPECT_EQ(Status::InvalidInput("x").ExitCode(), 2);
  EXPECT_EQ(Status::IoError("x").ExitCode(), 1);
  EXPECT_EQ(Status::Internal("x").ExitCode(), 1);
  EXPECT_EQ(Status::Cancelled("x").ExitCode(), 130);
  EXPECT_EQ(StatusCodeName(StatusCode::kIoError), "i/o error");
}

TEST(StatusTest, WithContextPrefixesErrorsOnly) {
  const Status e = Status::InvalidInput("must be in [0, 1], got 2");
  EXPECT_EQ(e.WithContext("--s").message(), "--s: must be in [0, 1], got 2");
  EXPECT_EQ(e.WithContext("--s").code(), StatusCode::kInvalidInput);
  EXPECT_TRUE(Status::Ok().WithContext("x").ok());
}

Result<int> Half(int x) {
  if (x % 2 != 0) return Status::InvalidInput(std::to_string(x) + " is odd");
  return x / 2;
}

Result<int> Quarter(int x) {
  RELIEF_ASSIGN_OR_RETURN(const int half, Half(x));
  return Half(half);
}

Status CheckEven(int x) {
  RELIEF_RETURN_IF_ERROR(Half(x).status());
  return Status::Ok();
}

TEST(ResultTest, ValueOrStatus) {
  const Result<int> r = Half(8);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r.status().ok());
  EXPECT_EQ(*r, 4);
  const Result<int> e = Half(3);
  EXPECT_FALSE(e.ok());
  EXPECT_EQ(e.status().message(), "3 is odd");
}

TEST(ResultTest, MacrosPropagate) {
  EXPECT_EQ(*Quarter(8), 2);
  EXPECT_EQ(Quarter(6).status().message(), "3 is odd");
  EXPECT_TRUE(CheckEven(2).ok());
  EXPECT_FALSE(CheckEven(1).ok());
}

TEST(ResultTest, MoveOnlyValues) {
  Result<std::unique_ptr<int>> r(std::make_unique<int>(5));
  std::unique_ptr<int> p = std::move(r).value();
  EXPECT_EQ(*p, 5);
}

TEST(ResultDeathTest, ValueOfAnErrorIsAProgrammerError) {
  const Result<int> e = Half(3);
  EXPECT_DEATH((void)e.value(), "3 is odd");
}

TEST(CheckDeathTest, AbortsWithTheReason) {
  EXPECT_DEATH(RELIEF_CHECK(1 + 1 == 3, "arithmetic"),
               "check failed: 1 \\+ 1 == 3: arithmetic");
}

}  // namespace
}  // namespace relief
