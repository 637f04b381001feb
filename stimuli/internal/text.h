// Small text helpers shared by the stimuli sources.
#ifndef RELIEF_STIMULI_INTERNAL_TEXT_H_
#define RELIEF_STIMULI_INTERNAL_TEXT_H_

#include <string>

namespace relief::stimuli::internal {

/// `value` in the shortest form that round-trips ("nan", "inf" spelled out);
/// for messages. Results use %.17g (see statistics.h).
std::string FormatNumber(double value);

/// `text` with newlines and runs of spaces collapsed to single spaces and
/// trimmed, so that library messages fit a one-line error.
std::string OneLine(const std::string& text);

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_TEXT_H_
