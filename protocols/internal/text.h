// Number formatting and small text helpers shared by the log writers.
#ifndef RELIEF_PROTOCOLS_INTERNAL_TEXT_H_
#define RELIEF_PROTOCOLS_INTERNAL_TEXT_H_

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace relief::protocols::internal {

/// The shortest decimal text that reads back as exactly `x` (std::to_chars),
/// in plain notation for magnitudes in [1e-4, 1e15) ("600000", "0.09"),
/// scientific otherwise; "n/a" for NaN or infinities (never written as
/// numbers).
std::string FormatNumber(double x);

/// `x` or "n/a" when empty.
std::string FormatOptional(const std::optional<double>& x);

/// Parses a whole string as a finite double; nullopt otherwise.
std::optional<double> ParseDouble(std::string_view text);
/// Parses a whole string as a decimal integer; nullopt otherwise.
std::optional<long long> ParseInteger(std::string_view text);

/// Splits on `sep`, keeping empty fields.
std::vector<std::string> Split(std::string_view text, char sep);

/// Replaces tabs, newlines and carriage returns by spaces (TSV fields).
std::string TsvField(std::string_view text);

/// `text` on one line: newline, carriage return and tab written as \n, \r,
/// \t, other control characters as \xNN (diagnostics quote the user's
/// text, which may hold any of them).
std::string OneLine(std::string_view text);

}  // namespace relief::protocols::internal

#endif  // RELIEF_PROTOCOLS_INTERNAL_TEXT_H_
