// Splitting, parsing and one-line text: the small string helpers every
// library needs, written once.
#ifndef RELIEF_BASE_TEXT_H_
#define RELIEF_BASE_TEXT_H_

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace relief {

/// Splits on `sep`, keeping empty fields ("a,,b" -> {"a", "", "b"}; "" ->
/// {""}).
std::vector<std::string> Split(std::string_view text, char sep);

/// `text` without leading and trailing ASCII white space.
std::string_view Trim(std::string_view text);

/// Parses the whole of `text` as a finite double (no locale, no leading or
/// trailing space); nullopt otherwise.
std::optional<double> ParseDouble(std::string_view text);
/// Parses the whole of `text` as a decimal integer that fits in 64 bits;
/// nullopt otherwise.
std::optional<long long> ParseInteger(std::string_view text);

/// A user's text quoted on one line, for diagnostics: newline, carriage
/// return and tab written as \n, \r, \t, other control characters as \xNN.
std::string EscapeOneLine(std::string_view text);

/// A library's message on one line: runs of white space (newlines
/// included) collapsed to one space, trimmed.
std::string CollapseWhitespace(std::string_view text);

/// A TSV field: tabs, newlines and carriage returns replaced by spaces.
std::string TsvField(std::string_view text);

}  // namespace relief

#endif  // RELIEF_BASE_TEXT_H_
