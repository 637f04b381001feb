// Typed, line-aware reading of TOML tables for the protocol schema: every
// getter checks the type and range of one key, records a Diagnostic naming
// the file, line and dotted key when something is wrong, and marks the key as
// known, so that Finish() can report every key the schema does not know.
#ifndef RELIEF_PROTOCOLS_INTERNAL_SCHEMA_READER_H_
#define RELIEF_PROTOCOLS_INTERNAL_SCHEMA_READER_H_

#include <toml++/toml.h>

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "relief/protocols/protocol.h"

namespace relief::protocols::internal {

/// A closed or open numeric interval for range checks; NaN never passes.
struct Range {
  double lo = -1e300;
  double hi = 1e300;
  bool lo_open = false;
  bool hi_open = false;
  bool Contains(double x) const;
  std::string ToString() const;  // "[0, 1]", "(0, 90]", "> 0", ...
};

/// The most diagnostics kept for one file; the rest are counted only.
inline constexpr size_t kMaxDiagnostics = 1000;

/// Collects diagnostics for one file (the first kMaxDiagnostics of them).
class DiagnosticSink {
 public:
  DiagnosticSink(std::string file, std::vector<Diagnostic>* out)
      : file_(std::move(file)), out_(out) {}
  void Add(int line, std::string key, std::string message);
  const std::string& file() const { return file_; }
  /// Every diagnostic added, kept or not.
  size_t count() const { return out_->size() + dropped_; }
  /// Those beyond kMaxDiagnostics, counted but not kept.
  size_t dropped() const { return dropped_; }

 private:
  std::string file_;
  std::vector<Diagnostic>* out_;
  size_t dropped_ = 0;
};

/// One TOML table of the schema (possibly absent).
class TableReader {
 public:
  /// `table` may be null (the table is absent); `path` is its dotted name
  /// ("" for the root); `line` the line used for problems of absent keys.
  TableReader(DiagnosticSink* sink, const toml::table* table, std::string path,
              int line);

  bool present() const { return table_ != nullptr; }
  int line() const { return line_; }
  /// Whether `key` is present (does not mark it as known).
  bool Has(const std::string& key) const;
  /// The line of `key` if present, else the table's line.
  int LineOf(const std::string& key) const;
  /// "path.key".
  std::string KeyPath(const std::string& key) const;

  /// Reports `message` about `key` at its line.
  void Error(const std::string& key, const std::string& message);
  /// Reports a required key that is absent.
  void Missing(const std::string& key);
  /// Marks `key` as known; if present, reports it as not applicable with
  /// `reason` (e.g. "only used by staircase designs").
  void Forbid(const std::string& key, const std::string& reason);
  /// Marks `key` as known without reading it.
  void Accept(const std::string& key);

  std::optional<std::string> String(const std::string& key);
  std::optional<bool> Bool(const std::string& key);
  /// A TOML integer or float within `range`.
  std::optional<double> Number(const std::string& key, const Range& range);
  /// A TOML integer within [lo, hi].
  std::optional<int64_t> Integer(const std::string& key, int64_t lo,
                                 int64_t hi);
  /// An array of numbers (or one number when `allow_scalar`), each within
  /// `range`, with [min_size, max_size] elements, distinct if asked.
  std::optional<std::vector<double>> NumberList(const std::string& key,
                                                const Range& range,
                                                bool allow_scalar,
                                                size_t min_size,
                                                size_t max_size, bool distinct);
  /// An array of strings (or one string when `allow_scalar`).
  std::optional<std::vector<std::string>> StringList(const std::string& key,
                                                     bool allow_scalar,
                                                     size_t min_size,
                                                     size_t max_size,
                                                     bool distinct);
  /// The raw node (marks the key as known); null if absent.
  const toml::node* Node(const std::string& key);
  /// A sub-table; reports a type error if `key` is present but not a table.
  TableReader Table(const std::string& key);

  /// Reports every key of the table that no getter asked for.
  void Finish();

 private:
  std::optional<double> ToNumber(const toml::node& node, const std::string& key,
                                 int line);

  DiagnosticSink* sink_;
  const toml::table* table_;
  std::string path_;
  int line_;
  std::set<std::string> known_;
};

/// The deepest structure a protocol may have: table-header parts, dotted-key
/// parts, arrays and inline tables, counted together along any path. The
/// schema needs at most 4; toml++ recurses once per level, so a much deeper
/// text would exhaust the stack inside the parser.
inline constexpr int kMaxTomlDepth = 64;

/// Where a text nests deeper than allowed.
struct DepthExcess {
  int line = 0;   // 1-based
  int depth = 0;  // how deep it is there (at least `max_depth` + 1)
};

/// Scans TOML `text` without parsing it (strings and comments skipped,
/// brackets and braces counted, dots between key parts counted) and returns
/// the first place where the depth exceeds `max_depth`, or nothing. The
/// count never underestimates what the parser will recurse through (a
/// float's decimal point counts as a key part), so text that passes cannot
/// overflow the parser's stack. Linear in the size of the text.
std::optional<DepthExcess> FindExcessiveDepth(std::string_view text,
                                              int max_depth = kMaxTomlDepth);

/// The 1-based line where `node` starts (at least 1).
int LineOf(const toml::node& node);

/// The TOML type of a node in words ("a string", "an integer", ...).
std::string TypeName(const toml::node& node);

}  // namespace relief::protocols::internal

#endif  // RELIEF_PROTOCOLS_INTERNAL_SCHEMA_READER_H_
