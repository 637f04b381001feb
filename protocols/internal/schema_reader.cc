#include "schema_reader.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "relief/base/format.h"
#include "relief/base/text.h"

namespace relief::protocols::internal {
namespace {

size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1,
                         diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string Quote(const std::string& s) { return "'" + s + "'"; }

// A number as written in TOML, including nan and inf.
std::string Describe(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return FormatNumber(x);
}

}  // namespace

std::optional<DepthExcess> FindExcessiveDepth(std::string_view text,
                                              int max_depth) {
  // depth = base (the levels of the enclosing brackets and braces) + chain
  // (the dots of the key and value being read). A comma or a new line ends
  // a key-value pair and resets the chain; a bracket or a brace opens one
  // level on top of the current depth and closes back to what it was.
  std::vector<int> bases;
  int base = 0;
  int chain = 0;
  int line = 1;
  const size_t n = text.size();
  size_t i = 0;
  while (i < n) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      chain = 0;
      ++i;
    } else if (c == '#') {  // a comment, to the end of the line
      while (i < n && text[i] != '\n') ++i;
    } else if (c == '"' || c == '\'') {
      const bool basic = c == '"';
      const bool multi = i + 2 < n && text[i + 1] == c && text[i + 2] == c;
      i += multi ? 3 : 1;
      while (i < n) {
        const char d = text[i];
        if (d == '\n') {
          if (!multi) break;  // unterminated: the parser will say so
          ++line;
        } else if (basic && d == '\\') {
          if (i + 1 < n && text[i + 1] == '\n') ++line;
          i += 2;
          continue;
        } else if (d == c) {
          if (!multi) {
            ++i;
            break;
          }
          if (i + 2 < n && text[i + 1] == c && text[i + 2] == c) {
            i += 3;
            // A multi-line string may end in up to two more quotes.
            while (i < n && text[i] == c) ++i;
            break;
          }
        }
        ++i;
      }
    } else if (c == '[' || c == '{') {
      bases.push_back(base);
      base += chain + 1;
      chain = 0;
      if (base > max_depth) return DepthExcess{line, base};
      ++i;
    } else if (c == ']' || c == '}') {
      if (!bases.empty()) {
        base = bases.back();
        bases.pop_back();
      }
      chain = 0;
      ++i;
    } else if (c == ',') {
      chain = 0;
      ++i;
    } else if (c == '.') {
      ++chain;
      if (base + chain > max_depth) return DepthExcess{line, base + chain};
      ++i;
    } else {
      ++i;
    }
  }
  return std::nullopt;
}

bool Range::Contains(double x) const {
  if (std::isnan(x)) return false;
  const bool above = lo_open ? x > lo : x >= lo;
  const bool below = hi_open ? x < hi : x <= hi;
  return above && below;
}

std::string Range::ToString() const {
  const bool has_lo = lo > -1e299;
  const bool has_hi = hi < 1e299;
  if (has_lo && has_hi) {
    return std::string(lo_open ? "(" : "[") + FormatNumber(lo) + ", " +
           FormatNumber(hi) + (hi_open ? ")" : "]");
  }
  if (has_lo) return std::string(lo_open ? "> " : ">= ") + FormatNumber(lo);
  if (has_hi) return std::string(hi_open ? "< " : "<= ") + FormatNumber(hi);
  return "finite";
}

void DiagnosticSink::Add(int line, std::string key, std::string message) {
  if (out_->size() >= kMaxDiagnostics) {
    ++dropped_;
    return;
  }
  // One line each, whatever the file holds (TOML's own messages quote the
  // offending characters, newlines included; quoted keys may hold any).
  out_->push_back({file_, line, ::relief::EscapeOneLine(key),
                   ::relief::EscapeOneLine(message)});
}

int LineOf(const toml::node& node) {
  return std::max(1, static_cast<int>(node.source().begin.line));
}

std::string TypeName(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    default:
      return "nothing";
  }
}

TableReader::TableReader(DiagnosticSink* sink, const toml::table* table,
                         std::string path, int line)
    : sink_(sink), table_(table), path_(std::move(path)), line_(line) {
  if (table_ != nullptr && table_->source().begin.line > 0) {
    line_ = static_cast<int>(table_->source().begin.line);
  }
}

bool TableReader::Has(const std::string& key) const {
  return table_ != nullptr && table_->get(key) != nullptr;
}

int TableReader::LineOf(const std::string& key) const {
  if (table_ != nullptr) {
    if (const toml::node* node = table_->get(key)) {
      return internal::LineOf(*node);
    }
  }
  return std::max(1, line_);
}

std::string TableReader::KeyPath(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void TableReader::Error(const std::string& key, const std::string& message) {
  sink_->Add(LineOf(key), KeyPath(key), message);
}

void TableReader::Missing(const std::string& key) {
  known_.insert(key);
  sink_->Add(std::max(1, line_), KeyPath(key),
             "missing" + (path_.empty() ? std::string()
                                        : " (required in [" + path_ + "])"));
}

void TableReader::Forbid(const std::string& key, const std::string& reason) {
  known_.insert(key);
  if (Has(key)) Error(key, "not allowed here: " + reason);
}

void TableReader::Accept(const std::string& key) { known_.insert(key); }

const toml::node* TableReader::Node(const std::string& key) {
  known_.insert(key);
  return table_ == nullptr ? nullptr : table_->get(key);
}

std::optional<std::string> TableReader::String(const std::string& key) {
  const toml::node* node = Node(key);
  if (node == nullptr) return std::nullopt;
  if (const auto* s = node->as_string()) return s->get();
  Error(key, "expected a string, got " + TypeName(*node));
  return std::nullopt;
}

std::optional<bool> TableReader::Bool(const std::string& key) {
  const toml::node* node = Node(key);
  if (node == nullptr) return std::nullopt;
  if (const auto* b = node->as_boolean()) return b->get();
  Error(key, "expected a boolean (true or false), got " + TypeName(*node));
  return std::nullopt;
}

std::optional<double> TableReader::ToNumber(const toml::node& node,
                                            const std::string& key, int line) {
  if (const auto* i = node.as_integer()) return static_cast<double>(i->get());
  if (const auto* f = node.as_floating_point()) {
    if (!std::isfinite(f->get())) {
      sink_->Add(line, KeyPath(key),
                 "expected a finite number, got " + FormatNumber(f->get()));
      return std::nullopt;
    }
    return f->get();
  }
  sink_->Add(line, KeyPath(key), "expected a number, got " + TypeName(node));
  return std::nullopt;
}

std::optional<double> TableReader::Number(const std::string& key,
                                          const Range& range) {
  const toml::node* node = Node(key);
  if (node == nullptr) return std::nullopt;
  if (node->is_floating_point() &&
      std::isnan(node->as_floating_point()->get())) {
    Error(key, "expected a number in " + range.ToString() + ", got nan");
    return std::nullopt;
  }
  if (node->is_floating_point() &&
      std::isinf(node->as_floating_point()->get())) {
    Error(key, "must be in " + range.ToString() + ", got " +
                   std::string(node->as_floating_point()->get() > 0 ? "inf"
                                                                    : "-inf"));
    return std::nullopt;
  }
  const std::optional<double> x = ToNumber(*node, key, LineOf(key));
  if (!x) return std::nullopt;
  if (!range.Contains(*x)) {
    Error(key, "must be in " + range.ToString() + ", got " + FormatNumber(*x));
    return std::nullopt;
  }
  return x;
}

std::optional<int64_t> TableReader::Integer(const std::string& key, int64_t lo,
                                            int64_t hi) {
  const toml::node* node = Node(key);
  if (node == nullptr) return std::nullopt;
  const auto* i = node->as_integer();
  if (i == nullptr) {
    Error(key, "expected an integer, got " + TypeName(*node));
    return std::nullopt;
  }
  const int64_t v = i->get();
  if (v < lo || v > hi) {
    Error(key, "must be an integer in [" + std::to_string(lo) + ", " +
                   std::to_string(hi) + "], got " + std::to_string(v));
    return std::nullopt;
  }
  return v;
}

std::optional<std::vector<double>> TableReader::NumberList(
    const std::string& key, const Range& range, bool allow_scalar,
    size_t min_size, size_t max_size, bool distinct) {
  const toml::node* node = Node(key);
  if (node == nullptr) return std::nullopt;
  std::vector<double> out;
  bool ok = true;
  auto take = [&](const toml::node& element, const std::string& element_key) {
    const int line = internal::LineOf(element);
    if (element.is_floating_point() &&
        !std::isfinite(element.as_floating_point()->get())) {
      sink_->Add(line, KeyPath(element_key),
                 "must be in " + range.ToString() + ", got " +
                     Describe(element.as_floating_point()->get()));
      ok = false;
      return;
    }
    const std::optional<double> x = ToNumber(element, element_key, line);
    if (!x) {
      ok = false;
      return;
    }
    if (!range.Contains(*x)) {
      sink_->Add(
          line, KeyPath(element_key),
          "must be in " + range.ToString() + ", got " + FormatNumber(*x));
      ok = false;
      return;
    }
    if (distinct && std::find(out.begin(), out.end(), *x) != out.end()) {
      sink_->Add(line, KeyPath(element_key),
                 "repeats the level " + FormatNumber(*x));
      ok = false;
      return;
    }
    out.push_back(*x);
  };
  if (const auto* array = node->as_array()) {
    if (array->size() < min_size || array->size() > max_size) {
      Error(key, "expected " +
                     (min_size == max_size ? std::to_string(min_size)
                                           : std::to_string(min_size) + " to " +
                                                 std::to_string(max_size)) +
                     " numbers, got " + std::to_string(array->size()));
      return std::nullopt;
    }
    for (size_t i = 0; i < array->size(); ++i) {
      take(*array->get(i), key + "[" + std::to_string(i) + "]");
    }
  } else if (allow_scalar &&
             (node->is_integer() || node->is_floating_point())) {
    if (min_size > 1) {
      Error(key, "expected an array of at least " + std::to_string(min_size) +
                     " numbers");
      return std::nullopt;
    }
    take(*node, key);
  } else {
    Error(key, std::string("expected ") +
                   (allow_scalar ? "a number or an array of numbers"
                                 : "an array of numbers") +
                   ", got " + TypeName(*node));
    return std::nullopt;
  }
  if (!ok) return std::nullopt;
  return out;
}

std::optional<std::vector<std::string>> TableReader::StringList(
    const std::string& key, bool allow_scalar, size_t min_size, size_t max_size,
    bool distinct) {
  const toml::node* node = Node(key);
  if (node == nullptr) return std::nullopt;
  std::vector<std::string> out;
  bool ok = true;
  auto take = [&](const toml::node& element, const std::string& element_key) {
    const auto* s = element.as_string();
    if (s == nullptr) {
      sink_->Add(internal::LineOf(element), KeyPath(element_key),
                 "expected a string, got " + TypeName(element));
      ok = false;
      return;
    }
    if (distinct && std::find(out.begin(), out.end(), s->get()) != out.end()) {
      sink_->Add(internal::LineOf(element), KeyPath(element_key),
                 "repeats " + Quote(s->get()));
      ok = false;
      return;
    }
    out.push_back(s->get());
  };
  if (const auto* array = node->as_array()) {
    if (array->size() < min_size || array->size() > max_size) {
      Error(key, "expected " +
                     (min_size == max_size ? std::to_string(min_size)
                                           : std::to_string(min_size) + " to " +
                                                 std::to_string(max_size)) +
                     " strings, got " + std::to_string(array->size()));
      return std::nullopt;
    }
    for (size_t i = 0; i < array->size(); ++i) {
      take(*array->get(i), key + "[" + std::to_string(i) + "]");
    }
  } else if (allow_scalar && node->is_string()) {
    if (min_size > 1) {
      Error(key, "expected an array of at least " + std::to_string(min_size) +
                     " strings");
      return std::nullopt;
    }
    take(*node, key);
  } else {
    Error(key, std::string("expected ") +
                   (allow_scalar ? "a string or an array of strings"
                                 : "an array of strings") +
                   ", got " + TypeName(*node));
    return std::nullopt;
  }
  if (!ok) return std::nullopt;
  return out;
}

TableReader TableReader::Table(const std::string& key) {
  const toml::node* node = Node(key);
  if (node == nullptr) return TableReader(sink_, nullptr, KeyPath(key), line_);
  if (const auto* table = node->as_table()) {
    return TableReader(sink_, table, KeyPath(key), internal::LineOf(*node));
  }
  Error(key,
        "expected a table ([" + KeyPath(key) + "]), got " + TypeName(*node));
  return TableReader(sink_, nullptr, KeyPath(key), LineOf(key));
}

void TableReader::Finish() {
  if (table_ == nullptr) return;
  for (auto&& [key, node] : *table_) {
    const std::string name(key.str());
    if (known_.count(name) != 0) continue;
    std::string message = "unknown key";
    std::string best;
    size_t best_distance = 3;
    for (const std::string& candidate : known_) {
      const size_t d = EditDistance(name, candidate);
      if (d < best_distance) {
        best_distance = d;
        best = candidate;
      }
    }
    if (!best.empty()) message += " (did you mean " + Quote(best) + "?)";
    const int line = key.source().begin.line > 0
                         ? static_cast<int>(key.source().begin.line)
                         : internal::LineOf(node);
    sink_->Add(line, KeyPath(name), message);
  }
}

}  // namespace relief::protocols::internal
