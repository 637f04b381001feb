#include "relief/base/format.h"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace relief {

std::string FormatNumber(double x) {
  if (!std::isfinite(x)) return "n/a";
  if (x == 0) return "0";  // also for -0
  char buffer[400];
  // Plain decimals for the magnitudes a lab uses (no "6e+05"); the shortest
  // round-trip form either way.
  const double magnitude = std::fabs(x);
  const auto result = (magnitude >= 1e-4 && magnitude < 1e15)
                          ? std::to_chars(buffer, buffer + sizeof(buffer), x,
                                          std::chars_format::fixed)
                          : std::to_chars(buffer, buffer + sizeof(buffer), x);
  return std::string(buffer, result.ptr);
}

std::string FormatNumber(const std::optional<double>& x) {
  return x ? FormatNumber(*x) : std::string("n/a");
}

std::string FormatShortest(double x) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), x);
  return std::string(buffer, result.ptr);
}

std::string FormatFull(double x) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.17g", x);
  return buffer;
}

std::string FormatFixed(double x, int digits) {
  if (!std::isfinite(x)) return "n/a";
  // Two passes: %f of a huge value has as many digits as the value.
  const int n = std::snprintf(nullptr, 0, "%.*f", digits, x);
  std::string out(static_cast<size_t>(n), '\0');
  std::snprintf(out.data(), out.size() + 1, "%.*f", digits, x);
  return out;
}

std::string FormatSignificant(double x, int digits) {
  if (!std::isfinite(x)) return "n/a";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*g", digits, x);
  return buffer;
}

}  // namespace relief
