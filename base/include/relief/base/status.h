// The one channel for recoverable errors: relief::Status (success or a
// one-line message with a code) and relief::Result<T> (a value or the Status
// saying why there is none). Libraries return them; only the executable
// turns a code into an exit status (Status::ExitCode).
#ifndef RELIEF_BASE_STATUS_H_
#define RELIEF_BASE_STATUS_H_

#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "relief/base/check.h"

namespace relief {

enum class StatusCode {
  kOk,
  /// The caller's input is wrong: a flag, a value out of range, a file that
  /// cannot be read or does not parse. Exit status 2.
  kInvalidInput,
  /// Reading or writing failed for a reason that is not the input's fault
  /// (a full disk, a write error, a lock held by another process). Exit 1.
  kIoError,
  /// Something that should not fail did (a GL driver error, a solver that
  /// threw). Exit 1.
  kInternal,
  /// The user asked to stop (SIGINT). Exit 130.
  kCancelled,
};

/// "ok", "invalid input", "i/o error", "internal error", "cancelled".
std::string_view StatusCodeName(StatusCode code);

class [[nodiscard]] Status {
 public:
  /// Success.
  Status() = default;
  /// `code` must not be kOk; `message` is one line (no newline).
  Status(StatusCode code, std::string message);

  static Status Ok() { return Status(); }
  static Status InvalidInput(std::string message) {
    return Status(StatusCode::kInvalidInput, std::move(message));
  }
  static Status IoError(std::string message) {
    return Status(StatusCode::kIoError, std::move(message));
  }
  static Status Internal(std::string message) {
    return Status(StatusCode::kInternal, std::move(message));
  }
  static Status Cancelled(std::string message) {
    return Status(StatusCode::kCancelled, std::move(message));
  }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  /// Empty on success.
  const std::string& message() const { return message_; }
  /// The exit status of the command-line contract: 0 ok, 2 invalid input,
  /// 1 i/o or internal failure, 130 cancelled.
  int ExitCode() const;
  /// The same status with "context: " in front of the message (success
  /// stays success).
  Status WithContext(std::string_view context) const;
  /// Marks a status as deliberately ignored.
  void IgnoreError() const {}

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

/// A value of type T, or the Status saying why there is none.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  /// `status` must not be ok.
  Result(Status status) : status_(std::move(status)) {  // NOLINT
    RELIEF_CHECK(!status_.ok(), "a Result without a value needs an error");
  }

  bool ok() const { return value_.has_value(); }
  /// Ok when the result holds a value.
  const Status& status() const { return status_; }

  const T& value() const& {
    RELIEF_CHECK(ok(), status_.message());
    return *value_;
  }
  T& value() & {
    RELIEF_CHECK(ok(), status_.message());
    return *value_;
  }
  T&& value() && {
    RELIEF_CHECK(ok(), status_.message());
    return std::move(*value_);
  }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

 private:
  std::optional<T> value_;
  Status status_;
};

}  // namespace relief

/// Returns the Status of `expr` from the enclosing function unless it is ok.
#define RELIEF_RETURN_IF_ERROR(expr)                 \
  do {                                               \
    ::relief::Status relief_status_ = (expr);        \
    if (!relief_status_.ok()) return relief_status_; \
  } while (0)

#define RELIEF_STATUS_CONCAT_INNER_(a, b) a##b
#define RELIEF_STATUS_CONCAT_(a, b) RELIEF_STATUS_CONCAT_INNER_(a, b)

/// `RELIEF_ASSIGN_OR_RETURN(auto x, F());` declares x from F()'s value, or
/// returns F()'s Status from the enclosing function.
#define RELIEF_ASSIGN_OR_RETURN(lhs, expr)                           \
  auto RELIEF_STATUS_CONCAT_(relief_result_, __LINE__) = (expr);     \
  if (!RELIEF_STATUS_CONCAT_(relief_result_, __LINE__).ok())         \
    return RELIEF_STATUS_CONCAT_(relief_result_, __LINE__).status(); \
  lhs = std::move(RELIEF_STATUS_CONCAT_(relief_result_, __LINE__)).value()

#endif  // RELIEF_BASE_STATUS_H_
