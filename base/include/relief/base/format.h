// Number formatting, one function per purpose. Every function is
// locale-independent (std::to_chars / std::snprintf in the "C" locale).
#ifndef RELIEF_BASE_FORMAT_H_
#define RELIEF_BASE_FORMAT_H_

#include <optional>
#include <string>

namespace relief {

/// For data files (TSV, JSON, manifests): the shortest decimal text that
/// reads back as exactly `x`, in plain notation for magnitudes in
/// [1e-4, 1e15) ("600000", "0.09") and scientific otherwise ("1e-05");
/// "0" for ±0; "n/a" for NaN and infinities, which are never written as
/// numbers.
std::string FormatNumber(double x);
/// FormatNumber(*x), or "n/a" when `x` is empty.
std::string FormatNumber(const std::optional<double>& x);

/// For messages: the shortest round-trip form in std::to_chars' default
/// notation ("0.09", "1e+300"), never longer than 24 characters; "nan",
/// "inf" and "-inf" spelled out.
std::string FormatShortest(double x);

/// printf's %.17g: 17 significant digits, which always round-trip. The
/// statistics tables (docs/STIMULI.md "Statistics") are written this way.
std::string FormatFull(double x);

/// `digits` digits after the decimal point (printf's %.*f), for tables a
/// person reads; "n/a" for NaN and infinities.
std::string FormatFixed(double x, int digits);

/// `digits` significant digits (printf's %.*g), for plot labels and
/// reports; "n/a" for NaN and infinities.
std::string FormatSignificant(double x, int digits);

}  // namespace relief

#endif  // RELIEF_BASE_FORMAT_H_
