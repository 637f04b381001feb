#include "relief/analysis/data_input.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <unordered_map>

#include "relief/base/format.h"
#include "relief/base/text.h"

namespace relief::analysis {
namespace {

namespace fs = std::filesystem;

// ------------------------------------------------------------- messages

std::string At(const std::string& path, int64_t line) {
  return path + ":" + std::to_string(line);
}

// A user's text in a message: quoted, on one line, at most 40 characters.
std::string Quote(std::string_view text) {
  constexpr size_t kShown = 40;
  std::string shown = EscapeOneLine(text.substr(0, kShown));
  if (text.size() > kShown) shown += "...";
  return "'" + shown + "'";
}

bool IsMissing(std::string_view s) {
  return s.empty() || s == "n/a" || s == "N/A" || s == "NA" || s == "NaN" ||
         s == "nan" || s == "None" || s == "null";
}

bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

bool ContainsIgnoreCase(std::string_view text, std::string_view needle) {
  if (needle.size() > text.size()) return false;
  for (size_t i = 0; i + needle.size() <= text.size(); ++i) {
    if (EqualsIgnoreCase(text.substr(i, needle.size()), needle)) return true;
  }
  return false;
}

// 1/0, true/false in any case (jsPsych writes true/false, Python True/False)
// and 1.0/0.0 (pandas writes integer columns with gaps as floats).
std::optional<bool> ParseBoolean(std::string_view s) {
  if (EqualsIgnoreCase(s, "true")) return true;
  if (EqualsIgnoreCase(s, "false")) return false;
  const std::optional<double> v = ParseDouble(s);
  if (v && *v == 1.0) return true;
  if (v && *v == 0.0) return false;
  return std::nullopt;
}

// A count: a non-negative integer, also written as 40.0.
std::optional<int64_t> ParseCount(std::string_view s) {
  if (const std::optional<long long> i = ParseInteger(s)) {
    if (*i < 0) return std::nullopt;
    return static_cast<int64_t>(*i);
  }
  const std::optional<double> d = ParseDouble(s);
  if (!d || *d < 0 || *d != std::floor(*d) || *d > 9.007199254740992e15) {
    return std::nullopt;
  }
  return static_cast<int64_t>(*d);
}

// ------------------------------------------------------------- records

enum class CellType : uint8_t { kValue, kObject, kArray };

// What a file's header says, before its rows are read.
struct Schema {
  std::string path;
  std::string format;  // "TSV", "CSV", ..., "JSON"
  bool json = false;
  std::vector<std::string> header;  // "" for an unnamed column
  int64_t header_line = 1;
};

// One data row: a cell per header column.
struct Record {
  int64_t line = 0;
  std::vector<std::string> cells;
  std::vector<CellType> types;
};

using HeaderFn = std::function<Status(const Schema&)>;
using RecordFn = std::function<Status(const Record&)>;

// Lines starting with '#' after the header: skipped, and said so (a data
// row whose first field starts with '#' would otherwise vanish).
struct CommentLines {
  int64_t count = 0;
  int64_t first = 0;
};

// ------------------------------------------------------- delimited text

// Reads delimited text one record at a time: quoted fields ("" for a
// quote; a quote inside a quoted field that is not followed by a
// delimiter or a line end is kept as it is, as PsychoPy writes them), LF,
// CRLF and CR line ends, blank and '#' lines skipped. `delim` ' ' means
// runs of spaces and tabs.
class DelimitedReader {
 public:
  DelimitedReader(const std::string& path, std::string_view text, char delim)
      : path_(path), text_(text), delim_(delim) {}

  /// The next record's fields; false at the end of the text.
  Result<bool> Next(std::vector<std::string>* fields, int64_t* record_line,
                    size_t max_fields) {
    SkipBlankAndCommentLines();
    if (pos_ >= text_.size()) return false;
    *record_line = line_;
    size_t count = 0;
    while (true) {
      if (count >= max_fields) {
        return Status::InvalidInput(At(path_, *record_line) + ": more than " +
                                    std::to_string(max_fields - 1) +
                                    " columns (the limit of one file)");
      }
      if (fields->size() <= count) fields->emplace_back();
      std::string& cell = (*fields)[count++];
      cell.clear();
      RELIEF_RETURN_IF_ERROR(ReadField(&cell, *record_line, count));
      if (delim_ == ' ') {
        while (pos_ < text_.size() &&
               (text_[pos_] == ' ' || text_[pos_] == '\t')) {
          ++pos_;
        }
        if (AtLineEnd()) break;
        continue;
      }
      if (pos_ < text_.size() && text_[pos_] == delim_) {
        ++pos_;
        continue;
      }
      break;
    }
    EndLine();
    fields->resize(count);
    return true;
  }

 private:
  bool AtLineEnd() const {
    return pos_ >= text_.size() || text_[pos_] == '\n' || text_[pos_] == '\r';
  }

  // Consumes one line end (\n, \r\n or \r), if there is one.
  void EndLine() {
    if (pos_ >= text_.size()) return;
    if (text_[pos_] == '\r') {
      ++pos_;
      if (pos_ < text_.size() && text_[pos_] == '\n') ++pos_;
      ++line_;
    } else if (text_[pos_] == '\n') {
      ++pos_;
      ++line_;
    }
  }

  void SkipBlankAndCommentLines() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n' || c == '\r') {
        EndLine();
      } else if (c == '#') {
        if (comments_ && comments_->count++ == 0) comments_->first = line_;
        while (!AtLineEnd()) ++pos_;
      } else {
        return;
      }
    }
  }

 public:
  /// Counts the comment lines from now on.
  void CountComments(CommentLines* comments) { comments_ = comments; }

 private:
  bool IsBlank(char c) const {
    return c == ' ' || (c == '\t' && delim_ != '\t');
  }

  Status ReadField(std::string* cell, int64_t record_line, size_t column) {
    const size_t n = text_.size();
    while (pos_ < n && IsBlank(text_[pos_])) ++pos_;
    if (pos_ < n && text_[pos_] == '"') {
      ++pos_;
      while (true) {
        if (pos_ >= n) {
          return Status::InvalidInput(
              At(path_, record_line) + ": column " + std::to_string(column) +
              ": a quoted field that does not end (a missing '\"')");
        }
        const char c = text_[pos_];
        if (c == '"') {
          if (pos_ + 1 < n && text_[pos_ + 1] == '"') {
            *cell += '"';
            pos_ += 2;
            continue;
          }
          size_t j = pos_ + 1;
          while (j < n && IsBlank(text_[j])) ++j;
          const bool closes = j >= n || text_[j] == delim_ ||
                              text_[j] == '\n' || text_[j] == '\r' ||
                              (delim_ == ' ' && j > pos_ + 1);
          if (closes) {
            pos_ = j;
            return Status::Ok();
          }
          *cell += '"';
          ++pos_;
          continue;
        }
        if (c == '\n' ||
            (c == '\r' && (pos_ + 1 >= n || text_[pos_ + 1] != '\n'))) {
          ++line_;
        }
        *cell += c;
        ++pos_;
      }
    }
    const size_t start = pos_;
    while (pos_ < n && text_[pos_] != '\n' && text_[pos_] != '\r' &&
           text_[pos_] != delim_ && !(delim_ == ' ' && text_[pos_] == '\t')) {
      ++pos_;
    }
    *cell = std::string(Trim(text_.substr(start, pos_ - start)));
    return Status::Ok();
  }

  const std::string& path_;
  std::string_view text_;
  char delim_;
  size_t pos_ = 0;
  int64_t line_ = 1;
  CommentLines* comments_ = nullptr;
};

// The delimiter of the header line: tab, else comma, else semicolon (outside
// quotes), else runs of spaces.
char DetectDelimiter(std::string_view text) {
  size_t start = 0;
  // Skip blank and comment lines, as the reader does.
  while (start < text.size()) {
    if (text[start] == '\n' || text[start] == '\r') {
      ++start;
    } else if (text[start] == '#') {
      while (start < text.size() && text[start] != '\n' &&
             text[start] != '\r') {
        ++start;
      }
    } else {
      break;
    }
  }
  bool quoted = false, tab = false, comma = false, semicolon = false;
  size_t end = start;
  for (; end < text.size(); ++end) {
    const char c = text[end];
    if (c == '"') {
      quoted = !quoted;
    } else if (!quoted) {
      if (c == '\n' || c == '\r') break;
      tab |= c == '\t';
      comma |= c == ',';
      semicolon |= c == ';';
    }
  }
  if (tab) return '\t';
  if (comma) return ',';
  if (semicolon) return ';';
  const std::string_view line = Trim(text.substr(start, end - start));
  return line.find(' ') != std::string_view::npos ? ' ' : '\t';
}

Status ReadDelimited(Schema* schema, std::string_view text,
                     const InputLimits& limits, const HeaderFn& on_header,
                     const RecordFn& on_record, CommentLines* comments) {
  const char delim = DetectDelimiter(text);
  schema->format = delim == '\t'  ? "TSV"
                   : delim == ',' ? "CSV"
                   : delim == ';' ? "semicolon-separated text"
                                  : "space-separated text";
  DelimitedReader reader(schema->path, text, delim);
  const size_t max_columns = static_cast<size_t>(limits.max_columns);
  std::vector<std::string> fields;
  int64_t line = 0;
  RELIEF_ASSIGN_OR_RETURN(const bool has_header,
                          reader.Next(&fields, &line, max_columns + 1));
  if (!has_header) {
    return Status::InvalidInput(schema->path + ": empty file (no header row)");
  }
  // Empty cells at the end of the header (PsychoPy ends every line with
  // the delimiter) are not columns.
  while (!fields.empty() && fields.back().empty()) fields.pop_back();
  if (fields.empty()) {
    return Status::InvalidInput(At(schema->path, line) +
                                ": the header row has no column names");
  }
  if (fields.size() > max_columns) {
    return Status::InvalidInput(At(schema->path, line) + ": more than " +
                                std::to_string(max_columns) +
                                " columns (the limit of one file)");
  }
  schema->header = fields;
  schema->header_line = line;
  RELIEF_RETURN_IF_ERROR(on_header(*schema));
  reader.CountComments(comments);
  const size_t width = schema->header.size();
  Record record;
  int64_t rows = 0;
  while (true) {
    RELIEF_ASSIGN_OR_RETURN(
        const bool more, reader.Next(&fields, &record.line, max_columns + 1));
    if (!more) break;
    bool all_empty = true;
    for (const std::string& f : fields) all_empty = all_empty && f.empty();
    if (all_empty) continue;  // a line of empty fields
    if (fields.size() > width) {
      bool extra_empty = true;
      for (size_t j = width; j < fields.size(); ++j) {
        extra_empty = extra_empty && fields[j].empty();
      }
      if (extra_empty) fields.resize(width);
    }
    if (fields.size() != width) {
      return Status::InvalidInput(
          At(schema->path, record.line) + ": expected " +
          std::to_string(width) + " columns, found " +
          std::to_string(fields.size()) + " (the header is line " +
          std::to_string(schema->header_line) + ")");
    }
    if (++rows > limits.max_rows) {
      return Status::InvalidInput(At(schema->path, record.line) +
                                  ": more than " +
                                  std::to_string(limits.max_rows) +
                                  " data rows (the limit of one file)");
    }
    record.cells.swap(fields);
    RELIEF_RETURN_IF_ERROR(on_record(record));
    record.cells.swap(fields);
  }
  return Status::Ok();
}

// ------------------------------------------------------------------ JSON

// A character iterator that tells where the JSON parser is, so that
// records and errors can be given their line.
class TrackingIterator {
 public:
  using iterator_category = std::input_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;

  TrackingIterator(const char* p, const char** where) : p_(p), where_(where) {}
  reference operator*() const { return *p_; }
  TrackingIterator& operator++() {
    *where_ = ++p_;
    return *this;
  }
  TrackingIterator operator++(int) {
    TrackingIterator old = *this;
    ++*this;
    return old;
  }
  bool operator==(const TrackingIterator& o) const { return p_ == o.p_; }
  bool operator!=(const TrackingIterator& o) const { return p_ != o.p_; }

 private:
  const char* p_;
  const char** where_;
};

// An array of flat objects, one trial each (jsPsych's data.get().json()).
// Read twice: once for the keys (the columns, in order of first
// appearance), once for the records. Nested objects and arrays are marked
// as such; nothing else of them is kept.
class JsonTrials : public nlohmann::json_sax<nlohmann::json> {
 public:
  JsonTrials(Schema* schema, std::string_view text, const InputLimits& limits)
      : schema_(schema), text_(text), limits_(limits) {}

  Status Read(const HeaderFn& on_header, const RecordFn& on_record) {
    RELIEF_RETURN_IF_ERROR(Pass(false));
    schema_->header = keys_;
    schema_->header_line = array_line_;
    RELIEF_RETURN_IF_ERROR(on_header(*schema_));
    on_record_ = &on_record;
    record_.cells.assign(keys_.size(), "");
    record_.types.assign(keys_.size(), CellType::kValue);
    return Pass(true);
  }

  bool null() override { return Value(""); }
  bool boolean(bool v) override { return Value(v ? "true" : "false"); }
  bool number_integer(number_integer_t v) override {
    return Value(std::to_string(v));
  }
  bool number_unsigned(number_unsigned_t v) override {
    return Value(std::to_string(v));
  }
  bool number_float(number_float_t, const string_t& text) override {
    return Value(text);
  }
  bool string(string_t& v) override { return Value(v); }
  bool binary(binary_t&) override { return Value(""); }

  bool start_object(std::size_t) override {
    if (depth_ == 0) {
      return Fail(At(schema_->path, Line()) +
                  ": a JSON object where an array of trials was expected "
                  "(jsPsych's jsPsych.data.get().json() writes an array)");
    }
    if (depth_ == 1) {
      ++records_;
      if (records_ > limits_.max_rows) {
        return Fail(At(schema_->path, Line()) + ": more than " +
                    std::to_string(limits_.max_rows) +
                    " records (the limit of one file)");
      }
      record_.line = Line();
      for (int col : touched_) {
        record_.cells[col].clear();
        record_.types[col] = CellType::kValue;
      }
      touched_.clear();
      depth_ = 2;
      return true;
    }
    if (depth_ == 2) Nested(CellType::kObject);
    ++depth_;
    return true;
  }

  bool key(string_t& k) override {
    if (depth_ != 2) return true;
    const auto it = key_index_.find(k);
    if (it != key_index_.end()) {
      column_ = it->second;
      return true;
    }
    if (emitting_) {  // cannot happen: the first pass saw every key
      column_ = -1;
      return true;
    }
    if (static_cast<int>(keys_.size()) >= limits_.max_columns) {
      return Fail(At(schema_->path, Line()) + ": more than " +
                  std::to_string(limits_.max_columns) +
                  " distinct keys (the limit of one file)");
    }
    column_ = static_cast<int>(keys_.size());
    key_index_.emplace(k, column_);
    keys_.push_back(k);
    return true;
  }

  bool end_object() override {
    if (depth_ == 2) {
      depth_ = 1;
      if (emitting_) {
        status_ = (*on_record_)(record_);
        return status_.ok();
      }
      return true;
    }
    --depth_;
    return true;
  }

  bool start_array(std::size_t) override {
    if (depth_ == 0) {
      array_line_ = Line();
      depth_ = 1;
      return true;
    }
    if (depth_ == 1) {
      return Fail(At(schema_->path, Line()) +
                  ": an array inside the array of trials (each trial must "
                  "be an object)");
    }
    if (depth_ == 2) Nested(CellType::kArray);
    ++depth_;
    return true;
  }

  bool end_array() override {
    --depth_;
    return true;
  }

  bool parse_error(std::size_t position, const std::string&,
                   const nlohmann::detail::exception& ex) override {
    const size_t at = std::min(position, text_.size());
    int64_t line = 1;
    size_t line_start = 0;
    for (size_t i = 0; i < at; ++i) {
      if (text_[i] == '\n') {
        ++line;
        line_start = i + 1;
      }
    }
    // "[json.exception.parse_error.101] parse error at line 1, column 2:
    // syntax error ..." -> "syntax error ...".
    std::string why = ex.what();
    const size_t column = why.find("column ");
    const size_t colon =
        column == std::string::npos ? column : why.find(": ", column);
    if (colon != std::string::npos) why = why.substr(colon + 2);
    status_ = Status::InvalidInput(
        At(schema_->path, line) + ":" +
        std::to_string(at > line_start ? at - line_start : 1) +
        ": not valid JSON: " + CollapseWhitespace(why));
    return false;
  }

 private:
  Status Pass(bool emit) {
    emitting_ = emit;
    depth_ = 0;
    records_ = 0;
    where_ = text_.data();
    counted_ = text_.data();
    line_ = 1;
    status_ = Status::Ok();
    const char* begin = text_.data();
    const char* end = begin + text_.size();
    const bool ok = nlohmann::json::sax_parse(
        TrackingIterator(begin, &where_), TrackingIterator(end, &where_), this);
    if (!ok && status_.ok()) {
      status_ = Status::InvalidInput(schema_->path + ": not valid JSON");
    }
    return status_;
  }

  bool Fail(std::string message) {
    status_ = Status::InvalidInput(std::move(message));
    return false;
  }

  // The line of the character the parser read last.
  int64_t Line() {
    const char* last = where_ > text_.data() ? where_ - 1 : where_;
    for (; counted_ < last; ++counted_) line_ += *counted_ == '\n';
    return line_;
  }

  bool Value(std::string_view v) {
    if (depth_ == 0) {
      return Fail(At(schema_->path, Line()) +
                  ": a single JSON value where an array of trials was "
                  "expected");
    }
    if (depth_ == 1) {
      return Fail(At(schema_->path, Line()) +
                  ": a value inside the array of trials (each trial must be "
                  "an object)");
    }
    if (depth_ == 2 && emitting_ && column_ >= 0) {
      record_.cells[column_].assign(v.data(), v.size());
      record_.types[column_] = CellType::kValue;
      touched_.push_back(column_);
    }
    return true;
  }

  void Nested(CellType type) {
    if (!emitting_ || column_ < 0) return;
    record_.cells[column_].clear();
    record_.types[column_] = type;
    touched_.push_back(column_);
  }

  Schema* schema_;
  std::string_view text_;
  const InputLimits& limits_;
  const RecordFn* on_record_ = nullptr;
  bool emitting_ = false;
  int depth_ = 0;
  int64_t records_ = 0;
  int64_t array_line_ = 1;
  std::vector<std::string> keys_;
  std::unordered_map<std::string, int> key_index_;
  int column_ = -1;
  Record record_;
  std::vector<int> touched_;
  const char* where_ = nullptr;
  const char* counted_ = nullptr;
  int64_t line_ = 1;
  Status status_;
};

// ------------------------------------------------------------ the file

// Reads one file (bounded, regular files only), skips a UTF-8 byte-order
// mark and hands its header and records to the callbacks.
Status ReadTableFile(const std::string& path, const InputLimits& limits,
                     const HeaderFn& on_header, const RecordFn& on_record,
                     CommentLines* comments) {
  RELIEF_ASSIGN_OR_RETURN(const int64_t size, RegularFileSize(path));
  if (size > limits.max_file_bytes) {
    return Status::InvalidInput(
        path + ": " + std::to_string(size) + " bytes, more than the limit of " +
        std::to_string(limits.max_file_bytes) +
        " for one input file (--max-input-mib raises it)");
  }
  RELIEF_ASSIGN_OR_RETURN(const std::string content,
                          ReadFile(path, limits.max_file_bytes));
  std::string_view text = content;
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  if (text.substr(0, 2) == "\xFF\xFE" || text.substr(0, 2) == "\xFE\xFF") {
    return Status::InvalidInput(
        path + ": UTF-16 text; save it as UTF-8 (e.g. \"CSV UTF-8\")");
  }
  const size_t nul = text.find('\0');
  if (nul != std::string_view::npos) {
    const int64_t line = 1 + std::count(text.begin(), text.begin() + nul, '\n');
    return Status::InvalidInput(At(path, line) +
                                ": a NUL byte: not a text table");
  }
  Schema schema;
  schema.path = path;
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first != std::string_view::npos &&
      (text[first] == '[' || text[first] == '{')) {
    schema.format = "JSON";
    schema.json = true;
    JsonTrials json(&schema, text, limits);
    return json.Read(on_header, on_record);
  }
  return ReadDelimited(&schema, text, limits, on_header, on_record, comments);
}

// The observer of a trial-log file: sub-<id> in its name, else its stem.
std::string ObserverFromPath(const std::string& path) {
  const std::string name = fs::path(path).filename().string();
  for (size_t at = name.find("sub-"); at != std::string::npos;
       at = name.find("sub-", at + 1)) {
    if (at != 0 && name[at - 1] != '_') continue;
    size_t end = at + 4;
    while (end < name.size() &&
           std::isalnum(static_cast<unsigned char>(name[end]))) {
      ++end;
    }
    if (end > at + 4) return name.substr(at + 4, end - at - 4);
  }
  return fs::path(path).stem().string();
}

// The tool that wrote a file, from its columns; "" when unknown.
std::string ToolOf(const Schema& s) {
  bool psychopy = false, jspsych_type = false, jspsych_core = false;
  for (const std::string& h : s.header) {
    psychopy |= h == "psychopyVersion" || h == "expName" ||
                (h.size() > 9 && h.compare(h.size() - 9, 9, ".thisRepN") == 0);
    jspsych_type |= h == "trial_type";
    jspsych_core |=
        h == "internal_node_id" || h == "trial_index" || h == "time_elapsed";
  }
  if (psychopy) return "PsychoPy";
  if (jspsych_type && jspsych_core) return "jsPsych";
  return "";
}

// Relief's factor columns that a trial log pools unless --by names them.
const char* const kFactorColumns[] = {"object",    "texture",
                                      "test_mode", "reference_mode",
                                      "phi_deg",   "reference_s"};
const char* const kObserverColumns[] = {"participant_id", "observer",
                                        "participant", "subject"};
constexpr int64_t kNoLine = -1;

std::string Plural(int64_t n, const std::string& noun) {
  return std::to_string(n) + " " + noun + (n == 1 ? "" : "s");
}

// ------------------------------------------------------------- counting

// Curves by (observer, condition) and angle, counted in 64 bits.
class Collector {
 public:
  struct Point {
    double x;
    int64_t n, k;
  };
  struct Curve {
    std::optional<double> theta;
    std::vector<Point> points;
    std::map<double, size_t> by_x;
    int64_t trials = 0;
  };
  struct Group {
    std::string observer;
    std::vector<std::string> condition;
    std::vector<Curve> curves;
  };

  // Adds n trials, k of them "yes", at x. `merge` pools equal x. `where`
  // names the row for the errors (limits).
  Status Add(const std::string& observer, const std::vector<std::string>& cond,
             std::optional<double> theta, double x, int64_t n, int64_t k,
             bool merge, const InputLimits& limits,
             const std::function<std::string(const char*)>& where) {
    auto key = std::make_pair(observer, cond);
    auto it = index_.find(key);
    if (it == index_.end()) {
      if (static_cast<int>(groups_.size()) >= limits.max_groups) {
        return Status::InvalidInput(
            where(nullptr) + ": more than " +
            std::to_string(limits.max_groups) +
            " observer and condition groups (the limit of one analysis)");
      }
      it = index_.emplace(std::move(key), groups_.size()).first;
      groups_.push_back({observer, cond, {}});
    }
    Group& g = groups_[it->second];
    Curve* curve = nullptr;
    for (Curve& c : g.curves) {
      if (c.theta == theta) curve = &c;
    }
    if (!curve) {
      if (static_cast<int>(g.curves.size()) >= limits.max_angles) {
        return Status::InvalidInput(
            where("theta") + ": more than " +
            std::to_string(limits.max_angles) + " angles for observer " +
            Quote(observer) + " (the limit of one observer and condition)");
      }
      g.curves.push_back({theta, {}, {}, 0});
      curve = &g.curves.back();
    }
    if (n > kMaxTrialsPerCurve - curve->trials) {
      return Status::InvalidInput(
          where("n") + ": the trials of this curve add up to more than " +
          std::to_string(kMaxTrialsPerCurve) + " (the fits' limit)");
    }
    curve->trials += n;
    if (merge) {
      const auto found = curve->by_x.find(x);
      if (found != curve->by_x.end()) {
        Point& p = curve->points[found->second];
        p.n += n;
        p.k += k;
        return Status::Ok();
      }
      curve->by_x.emplace(x, curve->points.size());
    }
    curve->points.push_back({x, n, k});
    return Status::Ok();
  }

  std::vector<CurveGroup> Take(bool sort_x) {
    std::vector<CurveGroup> out;
    out.reserve(groups_.size());
    for (Group& g : groups_) {
      CurveGroup cg{g.observer, g.condition, {}};
      std::stable_sort(
          g.curves.begin(), g.curves.end(), [](const Curve& a, const Curve& b) {
            return a.theta.value_or(-1e300) < b.theta.value_or(-1e300);
          });
      for (Curve& c : g.curves) {
        if (sort_x) {
          std::stable_sort(
              c.points.begin(), c.points.end(),
              [](const Point& a, const Point& b) { return a.x < b.x; });
        }
        CurveData data;
        data.theta_deg = c.theta;
        for (const Point& p : c.points) {
          // Add() kept every curve's total within kMaxTrialsPerCurve.
          data.points.push_back(
              {p.x, static_cast<int>(p.n), static_cast<int>(p.k)});
        }
        cg.curves.push_back(std::move(data));
      }
      out.push_back(std::move(cg));
    }
    groups_.clear();
    index_.clear();
    return out;
  }

 private:
  std::map<std::pair<std::string, std::vector<std::string>>, size_t> index_;
  std::vector<Group> groups_;
};

// ------------------------------------------------------------ the reader

class InputReader {
 public:
  explicit InputReader(const InputOptions& options) : o_(options) {}

  Status ReadPath(const std::string& path) {
    CommentLines comments;
    RELIEF_RETURN_IF_ERROR(ReadTableFile(
        path, o_.limits, [this](const Schema& s) { return OnHeader(s); },
        [this](const Record& r) { return OnRecord(r); }, &comments));
    if (comments.count > 0) {
      out_.warnings.push_back(
          path + ": " + Plural(comments.count, "line") +
          " starting with '#' after the header skipped as comments (the "
          "first is line " +
          std::to_string(comments.first) + ")");
    }
    return Status::Ok();
  }

  Status EndFile() {
    if (!kind_decided_) RELIEF_RETURN_IF_ERROR(Decide(nullptr));
    if (o_.response_value && responses_ > 0) {
      if (value_seen_) {
        value_seen_anywhere_ = true;
      } else {
        // A file of one observer who never answered yes is possible; a
        // value that no file has is a typo (checked in Finish).
        std::string seen;
        for (const std::string& v : values_) {
          seen += (seen.empty() ? "" : ", ") + Quote(v);
        }
        out_.warnings.push_back(
            schema_.path + ": column " + Quote(schema_.header[yes_col_]) +
            ": no row has the value " + Quote(*o_.response_value) +
            " named by --response (values: " + seen + ")");
        unseen_warning_ = out_.warnings.size() - 1;
      }
    }
    out_.files.emplace_back(schema_.path, Describe());
    return Status::Ok();
  }

  Result<InputData> Finish() {
    if (o_.response_value && unseen_warning_ && !value_seen_anywhere_) {
      return Status::InvalidInput(out_.warnings[*unseen_warning_]);
    }
    if (skipped_practice_ > 0) {
      out_.warnings.push_back(Plural(skipped_practice_, "practice trial") +
                              " (practice = 1) excluded");
    }
    for (const auto& [column, count] : skipped_response_) {
      out_.warnings.push_back(Plural(count, "row") + " without a " + column +
                              " value skipped (no response, or not a trial)");
    }
    if (skipped_x_ > 0) {
      out_.warnings.push_back(Plural(skipped_x_, "trial") +
                              " without a value of " + out_.x_column +
                              " skipped");
    }
    if (skipped_theta_ > 0) {
      out_.warnings.push_back(Plural(skipped_theta_, "trial") +
                              " without a value of " + o_.theta_column +
                              " skipped");
    }
    for (const auto& [column, values] : factor_values_) {
      if (values.size() < 2) continue;
      std::string list;
      for (const std::string& v : values) {
        list += (list.empty() ? "" : ", ") + v;
      }
      if (values.size() > 3) list = list.substr(0, list.rfind(',')) + ", ...";
      out_.warnings.push_back(
          "column '" + column + "' takes " +
          (values.size() > 3 ? std::string("several")
                             : std::to_string(values.size())) +
          " values (" + list + ") that are pooled into one curve; --by " +
          column + " fits them apart");
    }
    if (out_.kind == InputKind::kPaired) {
      for (const auto& key : pair_order_) {
        const auto& w = pair_wins_[key];
        out_.pairs.push_back({key.first, key.second, static_cast<int>(w.first),
                              static_cast<int>(w.second)});
      }
      if (out_.pairs.empty()) {
        out_.warnings.push_back("no comparisons in the input");
      }
    } else {
      out_.groups = collector_.Take(out_.kind == InputKind::kTrialLog);
      if (out_.groups.empty())
        out_.warnings.push_back("no trials in the input");
    }
    return std::move(out_);
  }

 private:
  // ---- columns

  // The column `name`: -1 when absent; an error when two columns have it.
  Result<int> Find(std::string_view name) const {
    int found = -1;
    for (size_t j = 0; j < schema_.header.size(); ++j) {
      if (schema_.header[j] != name) continue;
      if (found >= 0) {
        return Status::InvalidInput(HeaderAt() + ": column " + Quote(name) +
                                    " appears twice (columns " +
                                    std::to_string(found + 1) + " and " +
                                    std::to_string(j + 1) + ")");
      }
      found = static_cast<int>(j);
    }
    return found;
  }

  std::string HeaderAt() const { return At(schema_.path, schema_.header_line); }

  Status Missing(std::string_view name, std::string_view why) const {
    if (schema_.json) {
      return Status::InvalidInput(schema_.path + ": no record has the key " +
                                  Quote(name) + " (" + std::string(why) + ")");
    }
    return Status::InvalidInput(HeaderAt() + ": column " + Quote(name) +
                                " missing (" + std::string(why) + ")");
  }

  // The column `name`, which must exist.
  Result<int> Need(std::string_view name, std::string_view why) const {
    RELIEF_ASSIGN_OR_RETURN(const int col, Find(name));
    if (col < 0) return Missing(name, why);
    return col;
  }

  std::string Where(int col) const {
    return At(schema_.path, line_) + ": column " +
           Quote(col >= 0 ? schema_.header[col] : std::string());
  }

  // A cell's text; nested JSON values are refused.
  Result<std::string_view> Cell(const Record& r, int col) const {
    if (!r.types.empty() && r.types[col] != CellType::kValue) {
      return Status::InvalidInput(
          Where(col) + ": a JSON " +
          (r.types[col] == CellType::kObject ? "object" : "array") +
          " where a single value was expected");
    }
    return std::string_view(r.cells[col]);
  }

  // ---- the header

  // A file's header: its columns, and its kind where the header settles it.
  Status OnHeader(const Schema& s) {
    ResetForFile(s);
    RELIEF_RETURN_IF_ERROR(FindCommonColumns());
    const bool mapped =
        !o_.response_column.empty() || !o_.correct_column.empty();
    // An aggregated table's level column: x, or the --x column when it is
    // named explicitly or the table has no x.
    const bool x_named =
        HasColumn(o_.x_column) &&
        (o_.x_column != InputOptions().x_column || !HasColumn("x"));
    header_kind_ = o_.kind;
    if (header_kind_ == InputKind::kAuto) {
      RELIEF_RETURN_IF_ERROR(DetectKind(mapped, x_named));
    }
    if (header_kind_ == InputKind::kAggregated) {
      RELIEF_RETURN_IF_ERROR(AggregatedColumns(x_named));
      return Decide(nullptr);
    }
    if (header_kind_ == InputKind::kPaired && HasColumn("a_wins")) {
      RELIEF_RETURN_IF_ERROR(PairedTableColumns());
      return Decide(nullptr);
    }
    return TrialLogColumns();
  }

  // Forgets the previous file's columns and answers.
  void ResetForFile(const Schema& s) {
    schema_ = s;
    tool_ = ToolOf(s);
    kind_decided_ = false;
    paired_log_ = false;
    design_.clear();
    design_line_ = kNoLine;
    values_.clear();
    value_seen_ = false;
    responses_ = 0;
    x_col_ = theta_col_ = yes_col_ = observer_col_ = design_col_ =
        practice_col_ = n_col_ = k_col_ = a_col_ = b_col_ = aw_col_ = bw_col_ =
            test_col_ = reference_col_ = keys_col_ = -1;
    by_cols_.clear();
    factor_cols_.clear();
  }

  // The columns of every kind: observer, angle, design and practice.
  Status FindCommonColumns() {
    if (!o_.observer_column.empty()) {
      RELIEF_ASSIGN_OR_RETURN(observer_col_,
                              Need(o_.observer_column, "named by --observer"));
    } else {
      for (const char* c : kObserverColumns) {
        RELIEF_ASSIGN_OR_RETURN(observer_col_, Find(c));
        if (observer_col_ >= 0) break;
      }
    }
    RELIEF_ASSIGN_OR_RETURN(theta_col_, Find(o_.theta_column));
    if (theta_col_ < 0 && o_.theta_column != InputOptions().theta_column) {
      return Missing(o_.theta_column, "named by --theta");
    }
    RELIEF_ASSIGN_OR_RETURN(design_col_, Find("design"));
    RELIEF_ASSIGN_OR_RETURN(practice_col_, Find("practice"));
    return Status::Ok();
  }

  // Whether the header names a column `name`. Detection looks at names
  // only; the columns used are checked for duplicates when they are taken.
  bool HasColumn(std::string_view name) const {
    return std::find(schema_.header.begin(), schema_.header.end(), name) !=
           schema_.header.end();
  }

  // The input kind from the header's names (`mapped`: --response or
  // --correct names the answer column).
  Status DetectKind(bool mapped, bool x_named) {
    if (mapped) {
      header_kind_ = InputKind::kTrialLog;
    } else if (HasColumn("a") && HasColumn("b") && HasColumn("a_wins") &&
               HasColumn("b_wins")) {
      header_kind_ = InputKind::kPaired;
    } else if (HasColumn("n") && HasColumn("k") &&
               (HasColumn("x") || x_named)) {
      header_kind_ = InputKind::kAggregated;
    } else if (HasColumn("chose_test")) {
      header_kind_ = InputKind::kTrialLog;
    } else {
      std::string hint;
      if (!tool_.empty()) {
        hint = "; this looks like a " + tool_ + " " + schema_.format +
               ": name the answer column with --correct COL (accuracy) or "
               "--response COL[=VALUE] (chose the test)";
      }
      return Status::InvalidInput(
          HeaderAt() +
          ": cannot tell the input kind from the header (expected x, n, k; "
          "a, b, a_wins, b_wins; or a trial log with chose_test)" +
          hint);
    }
    return Status::Ok();
  }

  // A trial log: psychometric or paired, as its design column says.
  Status TrialLogColumns() {
    const std::string yes = !o_.correct_column.empty()    ? o_.correct_column
                            : !o_.response_column.empty() ? o_.response_column
                                                          : "chose_test";
    const char* why = !o_.correct_column.empty() ? "named by --correct"
                      : !o_.response_column.empty()
                          ? "named by --response"
                          : "the response of a trial log";
    RELIEF_ASSIGN_OR_RETURN(yes_col_, Need(yes, why));
    // PsychoPy scores a trial without a key press as incorrect
    // (key_resp.corr = 0, key_resp.keys = None); it is a missing response.
    const std::string suffix = ".corr";
    if (!o_.correct_column.empty() && tool_ == "PsychoPy" &&
        o_.correct_column.size() > suffix.size() &&
        o_.correct_column.compare(o_.correct_column.size() - suffix.size(),
                                  suffix.size(), suffix) == 0) {
      RELIEF_ASSIGN_OR_RETURN(
          keys_col_, Find(o_.correct_column.substr(
                              0, o_.correct_column.size() - suffix.size()) +
                          ".keys"));
    }
    if (design_col_ < 0 || header_kind_ == InputKind::kPaired) {
      return Decide(nullptr);
    }
    return Status::Ok();  // decided by the first row's design
  }

  Status AggregatedColumns(bool x_named) {
    const std::string x_name = x_named ? o_.x_column : "x";
    RELIEF_ASSIGN_OR_RETURN(x_col_, Need(x_name, "the stimulus level"));
    RELIEF_ASSIGN_OR_RETURN(n_col_, Need("n", "trials"));
    RELIEF_ASSIGN_OR_RETURN(k_col_, Need("k", "\"yes\" counts"));
    RELIEF_RETURN_IF_ERROR(ByColumns());
    return RefuseOtherColumns(
        {x_col_, n_col_, k_col_, theta_col_, observer_col_},
        "x, n, k, " + o_.theta_column);
  }

  Status PairedTableColumns() {
    if (!o_.by.empty()) {
      return Status::InvalidInput(
          HeaderAt() +
          ": --by does not apply to paired comparisons (they are pooled "
          "over observers and conditions)");
    }
    RELIEF_ASSIGN_OR_RETURN(a_col_, Need("a", "paired table"));
    RELIEF_ASSIGN_OR_RETURN(b_col_, Need("b", "paired table"));
    RELIEF_ASSIGN_OR_RETURN(aw_col_, Need("a_wins", "paired table"));
    RELIEF_ASSIGN_OR_RETURN(bw_col_, Need("b_wins", "paired table"));
    return RefuseOtherColumns({a_col_, b_col_, aw_col_, bw_col_, observer_col_},
                              "a, b, a_wins, b_wins");
  }

  // In tables of counts a column that is not named is an error: it would
  // otherwise be pooled (or, before, silently become a condition).
  Status RefuseOtherColumns(std::vector<int> known, const std::string& names) {
    for (int c : by_cols_) known.push_back(c);
    for (size_t j = 0; j < schema_.header.size(); ++j) {
      if (std::find(known.begin(), known.end(), static_cast<int>(j)) !=
          known.end()) {
        continue;
      }
      if (schema_.header[j].empty()) {
        return Status::InvalidInput(
            HeaderAt() + ": column " + std::to_string(j + 1) +
            " has no name (a pandas index? write the table with "
            "index=False)");
      }
      const bool paired = a_col_ >= 0;
      return Status::InvalidInput(
          HeaderAt() + ": column " + Quote(schema_.header[j]) + " is not " +
          names + " or an observer column; " +
          (paired ? std::string("paired comparisons are pooled, so remove it "
                                "or split the table")
                  : "name it with --by to fit its values apart, or remove "
                    "it"));
    }
    return Status::Ok();
  }

  Status ByColumns() {
    std::vector<std::string> names;
    for (const std::string& b : o_.by) {
      RELIEF_ASSIGN_OR_RETURN(const int col, Need(b, "named by --by"));
      if (b == o_.theta_column) continue;
      if (std::find(by_cols_.begin(), by_cols_.end(), col) != by_cols_.end()) {
        continue;
      }
      by_cols_.push_back(col);
      names.push_back(b);
    }
    if (!condition_columns_set_) {
      out_.condition_columns = names;
      condition_columns_set_ = true;
    } else if (names != out_.condition_columns) {
      return Status::InvalidInput(
          HeaderAt() + ": condition columns differ from the earlier files'");
    }
    return Status::Ok();
  }

  // Settles the file's kind (for trial logs with a design column, from the
  // first row) and the columns that kind needs.
  Status Decide(const Record* first) {
    kind_decided_ = true;
    InputKind kind = header_kind_;
    if (kind == InputKind::kTrialLog && first && design_col_ >= 0 &&
        o_.kind == InputKind::kAuto) {
      RELIEF_ASSIGN_OR_RETURN(const std::string_view d,
                              Cell(*first, design_col_));
      if (ContainsIgnoreCase(d, "paired")) kind = InputKind::kPaired;
    }
    if (kind == InputKind::kPaired && aw_col_ < 0) {
      paired_log_ = true;
      if (!o_.by.empty()) {
        return Status::InvalidInput(
            HeaderAt() +
            ": --by does not apply to paired comparisons (they are pooled "
            "over observers and conditions)");
      }
      RELIEF_ASSIGN_OR_RETURN(test_col_,
                              Need("test_mode", "paired-comparison trial log"));
      RELIEF_ASSIGN_OR_RETURN(
          reference_col_,
          Need("reference_mode", "paired-comparison trial log"));
      if (yes_col_ < 0) {
        RELIEF_ASSIGN_OR_RETURN(
            yes_col_, Need("chose_test", "paired-comparison trial log"));
      }
    } else if (kind == InputKind::kTrialLog) {
      RELIEF_ASSIGN_OR_RETURN(x_col_,
                              Need(o_.x_column, "the x column; see --x"));
      RELIEF_RETURN_IF_ERROR(ByColumns());
      for (const char* f : kFactorColumns) {
        RELIEF_ASSIGN_OR_RETURN(const int col, Find(f));
        if (col >= 0 &&
            std::find(by_cols_.begin(), by_cols_.end(), col) ==
                by_cols_.end() &&
            col != x_col_) {
          factor_cols_.push_back(col);
        }
      }
    }
    if (out_.kind != InputKind::kAuto && out_.kind != kind) {
      return Status::InvalidInput(schema_.path + ": is a " +
                                  std::string(InputKindName(kind)) +
                                  " input but the earlier files are " +
                                  std::string(InputKindName(out_.kind)));
    }
    out_.kind = kind;
    file_kind_ = kind;
    if (theta_col_ >= 0 && kind != InputKind::kPaired) out_.has_theta = true;
    if (kind != InputKind::kPaired) {
      out_.x_column = x_col_ >= 0 ? schema_.header[x_col_] : o_.x_column;
    }
    if (yes_col_ >= 0) out_.yes_rule = YesRule();
    return Status::Ok();
  }

  std::string YesRule() const {
    const std::string& col = schema_.header[yes_col_];
    if (!o_.correct_column.empty()) {
      return col +
             " is 1 or true (the answer was correct: accuracy-coded "
             "two-alternative data)";
    }
    if (o_.response_value) return col + " is " + Quote(*o_.response_value);
    return col + " is 1 or true";
  }

  std::string Describe() const {
    std::string what;
    switch (file_kind_) {
      case InputKind::kTrialLog:
        what = "trial log";
        break;
      case InputKind::kAggregated:
        what = "aggregated table";
        break;
      case InputKind::kPaired:
        what = paired_log_ ? "paired-comparison trial log"
                           : "paired-comparison table";
        break;
      case InputKind::kAuto:
        break;
    }
    std::string text = what + " (" + schema_.format;
    if (!tool_.empty()) text += " from " + tool_;
    text += ")";
    if (yes_col_ >= 0) text += "; yes = " + YesRule();
    return text;
  }

  // ---- the rows

  Status OnRecord(const Record& r) {
    line_ = r.line;
    ++out_.rows;
    if (!kind_decided_) RELIEF_RETURN_IF_ERROR(Decide(&r));
    if (design_col_ >= 0 && file_kind_ != InputKind::kAggregated &&
        !(file_kind_ == InputKind::kPaired && !paired_log_)) {
      RELIEF_ASSIGN_OR_RETURN(const std::string_view d, Cell(r, design_col_));
      if (design_line_ == kNoLine) {
        design_ = std::string(d);
        design_line_ = r.line;
      } else if (d != design_) {
        return Status::InvalidInput(
            Where(design_col_) + ": design " + Quote(d) + " here but " +
            Quote(design_) + " on line " + std::to_string(design_line_) +
            ": one log holds one design (split the file)");
      }
    }
    switch (file_kind_) {
      case InputKind::kAggregated:
        return AggregatedRow(r);
      case InputKind::kPaired:
        return paired_log_ ? PairedLogRow(r) : PairedTableRow(r);
      default:
        return TrialRow(r);
    }
  }

  bool IsPractice(const Record& r) const {
    if (practice_col_ < 0) return false;
    if (!r.types.empty() && r.types[practice_col_] != CellType::kValue) {
      return false;
    }
    const std::optional<bool> p = ParseBoolean(r.cells[practice_col_]);
    return p && *p;
  }

  Result<std::string> Observer(const Record& r, bool trial_log) const {
    if (observer_col_ < 0) {
      return trial_log ? ObserverFromPath(schema_.path) : std::string("all");
    }
    RELIEF_ASSIGN_OR_RETURN(const std::string_view o, Cell(r, observer_col_));
    if (IsMissing(o)) {
      return Status::InvalidInput(Where(observer_col_) + ": no observer");
    }
    return std::string(o);
  }

  Result<std::vector<std::string>> Condition(const Record& r) const {
    std::vector<std::string> cond;
    for (int c : by_cols_) {
      RELIEF_ASSIGN_OR_RETURN(const std::string_view v, Cell(r, c));
      cond.push_back(IsMissing(v) ? "n/a" : std::string(v));
    }
    return cond;
  }

  // theta: nullopt with *missing when the cell is missing.
  Result<std::optional<double>> Theta(const Record& r, bool* missing) const {
    *missing = false;
    if (theta_col_ < 0) return std::optional<double>();
    RELIEF_ASSIGN_OR_RETURN(const std::string_view s, Cell(r, theta_col_));
    if (IsMissing(s)) {
      *missing = true;
      return std::optional<double>();
    }
    const std::optional<double> v = ParseDouble(s);
    if (!v) {
      return Status::InvalidInput(Where(theta_col_) + ": " + Quote(s) +
                                  " is not a finite number");
    }
    if (*v < 0.0 || *v > kMaxThetaDeg) {
      return Status::InvalidInput(
          Where(theta_col_) + ": " + FormatShortest(*v) +
          " degrees is outside [0, " + FormatShortest(kMaxThetaDeg) + "]");
    }
    return std::optional<double>(*v);
  }

  Result<double> Level(const Record& r, bool* missing) const {
    RELIEF_ASSIGN_OR_RETURN(const std::string_view s, Cell(r, x_col_));
    *missing = IsMissing(s);
    if (*missing) return 0.0;
    const std::optional<double> v = ParseDouble(s);
    if (!v) {
      return Status::InvalidInput(Where(x_col_) + ": " + Quote(s) +
                                  " is not a finite number");
    }
    if (std::fabs(*v) > kMaxAbsLevel) {
      return Status::InvalidInput(Where(x_col_) + ": " + FormatShortest(*v) +
                                  " is outside [-1e12, 1e12]");
    }
    return *v;
  }

  Result<int64_t> Count(const Record& r, int col) const {
    RELIEF_ASSIGN_OR_RETURN(const std::string_view s, Cell(r, col));
    const std::optional<int64_t> v = ParseCount(s);
    if (!v) {
      const std::optional<double> d = ParseDouble(s);
      return Status::InvalidInput(Where(col) + ": " +
                                  (d ? FormatShortest(*d) : Quote(s)) +
                                  " is not a non-negative integer");
    }
    if (*v > kMaxTrialsPerCurve) {
      return Status::InvalidInput(
          Where(col) + ": " + std::to_string(*v) + " is more than the " +
          std::to_string(kMaxTrialsPerCurve) + " trials a curve may hold");
    }
    return *v;
  }

  // The response: yes, no, or nullopt when missing.
  Result<std::optional<bool>> Yes(const Record& r) {
    RELIEF_ASSIGN_OR_RETURN(const std::string_view s, Cell(r, yes_col_));
    if (o_.response_value) {
      if (s == *o_.response_value) {
        value_seen_ = true;
      } else if (IsMissing(s)) {
        return std::optional<bool>();
      }
      ++responses_;
      if (std::find(values_.begin(), values_.end(), s) == values_.end()) {
        if (values_.size() >= 2) {
          return Status::InvalidInput(
              Where(yes_col_) + ": a third value " + Quote(s) + " after " +
              Quote(values_[0]) + " and " + Quote(values_[1]) +
              ": --response COL=VALUE needs a column of two values");
        }
        values_.emplace_back(s);
      }
      return std::optional<bool>(s == *o_.response_value);
    }
    if (IsMissing(s)) return std::optional<bool>();
    const std::optional<bool> b = ParseBoolean(s);
    if (!b) {
      return Status::InvalidInput(
          Where(yes_col_) + ": " + Quote(s) +
          " is not 1, 0, true, false or missing" +
          (o_.correct_column.empty() && !o_.response_column.empty()
               ? " (--response COL=VALUE names the value that means yes)"
               : ""));
    }
    return b;
  }

  auto WhereFn() const {
    return [this](const char* which) {
      const int col = which == nullptr                ? -1
                      : std::string(which) == "theta" ? theta_col_
                      : std::string(which) == "n"     ? n_col_
                                                      : -1;
      return col >= 0 ? Where(col) : At(schema_.path, line_);
    };
  }

  Status AggregatedRow(const Record& r) {
    bool missing = false;
    RELIEF_ASSIGN_OR_RETURN(const double x, Level(r, &missing));
    if (missing) {
      return Status::InvalidInput(Where(x_col_) + ": missing value");
    }
    RELIEF_ASSIGN_OR_RETURN(const int64_t n, Count(r, n_col_));
    RELIEF_ASSIGN_OR_RETURN(const int64_t k, Count(r, k_col_));
    if (k > n) {
      return Status::InvalidInput(Where(k_col_) + ": k = " + std::to_string(k) +
                                  " exceeds n = " + std::to_string(n));
    }
    RELIEF_ASSIGN_OR_RETURN(const std::optional<double> theta,
                            Theta(r, &missing));
    if (missing) {
      return Status::InvalidInput(Where(theta_col_) + ": missing value");
    }
    RELIEF_ASSIGN_OR_RETURN(const std::string observer, Observer(r, false));
    RELIEF_ASSIGN_OR_RETURN(const std::vector<std::string> cond, Condition(r));
    RELIEF_RETURN_IF_ERROR(collector_.Add(observer, cond, theta, x, n, k, false,
                                          o_.limits, WhereFn()));
    NoteObserver(observer);
    out_.trials += n;
    return Status::Ok();
  }

  Status TrialRow(const Record& r) {
    if (IsPractice(r)) {
      ++skipped_practice_;
      return Status::Ok();
    }
    if (keys_col_ >= 0 && IsMissing(r.cells[keys_col_])) {
      ++skipped_response_[schema_.header[keys_col_]];
      return Status::Ok();
    }
    RELIEF_ASSIGN_OR_RETURN(const std::optional<bool> yes, Yes(r));
    if (!yes) {
      ++skipped_response_[schema_.header[yes_col_]];
      return Status::Ok();
    }
    bool missing = false;
    RELIEF_ASSIGN_OR_RETURN(const double x, Level(r, &missing));
    if (missing) {
      ++skipped_x_;
      return Status::Ok();
    }
    RELIEF_ASSIGN_OR_RETURN(const std::optional<double> theta,
                            Theta(r, &missing));
    if (missing) {
      ++skipped_theta_;
      return Status::Ok();
    }
    RELIEF_ASSIGN_OR_RETURN(const std::string observer, Observer(r, true));
    RELIEF_ASSIGN_OR_RETURN(const std::vector<std::string> cond, Condition(r));
    RELIEF_RETURN_IF_ERROR(collector_.Add(
        observer, cond, theta, x, 1, *yes ? 1 : 0, true, o_.limits, WhereFn()));
    NoteObserver(observer);
    ++out_.trials;
    for (int c : factor_cols_) {
      if (r.types.empty() || r.types[c] == CellType::kValue) {
        std::set<std::string>& values = factor_values_[schema_.header[c]];
        if (values.size() <= 3) values.insert(r.cells[c]);
      }
    }
    return Status::Ok();
  }

  Status AddPair(std::string a, std::string b, int64_t aw, int64_t bw) {
    auto key = std::make_pair(std::move(a), std::move(b));
    auto it = pair_wins_.find(key);
    if (it == pair_wins_.end()) {
      pair_order_.push_back(key);
      it =
          pair_wins_.emplace(key, std::make_pair(int64_t{0}, int64_t{0})).first;
    }
    const int64_t total = it->second.first + it->second.second;
    if (aw + bw > kMaxTrialsPerCurve - total) {
      return Status::InvalidInput(
          At(schema_.path, line_) +
          ": the comparisons of this pair add up to more than " +
          std::to_string(kMaxTrialsPerCurve) + " (the fits' limit)");
    }
    it->second.first += aw;
    it->second.second += bw;
    out_.trials += aw + bw;
    return Status::Ok();
  }

  Status PairedLogRow(const Record& r) {
    if (IsPractice(r)) {
      ++skipped_practice_;
      return Status::Ok();
    }
    RELIEF_ASSIGN_OR_RETURN(const std::optional<bool> yes, Yes(r));
    if (!yes) {
      ++skipped_response_[schema_.header[yes_col_]];
      return Status::Ok();
    }
    RELIEF_ASSIGN_OR_RETURN(const std::string_view a, Cell(r, test_col_));
    RELIEF_ASSIGN_OR_RETURN(const std::string_view b, Cell(r, reference_col_));
    if (IsMissing(a) || IsMissing(b)) {
      return Status::InvalidInput(
          Where(IsMissing(a) ? test_col_ : reference_col_) + ": missing item");
    }
    RELIEF_ASSIGN_OR_RETURN(const std::string observer, Observer(r, true));
    NoteObserver(observer);
    return AddPair(std::string(a), std::string(b), *yes ? 1 : 0, *yes ? 0 : 1);
  }

  Status PairedTableRow(const Record& r) {
    RELIEF_ASSIGN_OR_RETURN(const std::string_view a, Cell(r, a_col_));
    RELIEF_ASSIGN_OR_RETURN(const std::string_view b, Cell(r, b_col_));
    if (IsMissing(a) || IsMissing(b)) {
      return Status::InvalidInput(Where(IsMissing(a) ? a_col_ : b_col_) +
                                  ": missing item");
    }
    RELIEF_ASSIGN_OR_RETURN(const int64_t aw, Count(r, aw_col_));
    RELIEF_ASSIGN_OR_RETURN(const int64_t bw, Count(r, bw_col_));
    RELIEF_ASSIGN_OR_RETURN(const std::string observer, Observer(r, false));
    NoteObserver(observer);
    return AddPair(std::string(a), std::string(b), aw, bw);
  }

  void NoteObserver(const std::string& o) {
    if (observer_set_.insert(o).second) out_.observers.push_back(o);
  }

  const InputOptions& o_;
  InputData out_;
  Collector collector_;
  std::map<std::pair<std::string, std::string>, std::pair<int64_t, int64_t>>
      pair_wins_;
  std::vector<std::pair<std::string, std::string>> pair_order_;
  std::set<std::string> observer_set_;
  bool condition_columns_set_ = false;
  int64_t skipped_practice_ = 0, skipped_x_ = 0, skipped_theta_ = 0;
  std::map<std::string, int64_t> skipped_response_;
  std::map<std::string, std::set<std::string>> factor_values_;

  // The file being read.
  Schema schema_;
  std::string tool_;
  int64_t line_ = 0;
  InputKind header_kind_ = InputKind::kAuto;
  InputKind file_kind_ = InputKind::kAuto;
  bool kind_decided_ = false;
  bool paired_log_ = false;
  std::string design_;
  int64_t design_line_ = kNoLine;
  std::vector<std::string> values_;  // of the --response column
  bool value_seen_ = false;
  bool value_seen_anywhere_ = false;
  std::optional<size_t> unseen_warning_;
  int64_t responses_ = 0;
  int x_col_ = -1, theta_col_ = -1, yes_col_ = -1, observer_col_ = -1,
      design_col_ = -1, practice_col_ = -1, n_col_ = -1, k_col_ = -1,
      a_col_ = -1, b_col_ = -1, aw_col_ = -1, bw_col_ = -1, test_col_ = -1,
      reference_col_ = -1, keys_col_ = -1;
  std::vector<int> by_cols_;
  std::vector<int> factor_cols_;
};

}  // namespace

std::string_view InputKindName(InputKind kind) {
  switch (kind) {
    case InputKind::kAuto:
      return "auto";
    case InputKind::kTrialLog:
      return "trials";
    case InputKind::kAggregated:
      return "aggregated";
    case InputKind::kPaired:
      return "paired";
  }
  return "auto";
}

std::optional<InputKind> ParseInputKind(std::string_view name) {
  for (InputKind k : {InputKind::kAuto, InputKind::kTrialLog,
                      InputKind::kAggregated, InputKind::kPaired}) {
    if (InputKindName(k) == name) return k;
  }
  return std::nullopt;
}

bool InputLimits::IsValid(std::string* why) const {
  if (max_file_bytes < 1 || max_file_bytes > (int64_t{1} << 30)) {
    if (why) *why = "the input file size limit must be in [1 byte, 1 GiB]";
    return false;
  }
  if (max_rows < 1 || max_columns < 1 || max_groups < 1 || max_angles < 1) {
    if (why) *why = "the input limits must be positive";
    return false;
  }
  return true;
}

bool InputOptions::IsValid(std::string* why) const {
  if (x_column.empty()) {
    if (why) *why = "the x column name is empty";
    return false;
  }
  if (theta_column.empty()) {
    if (why) *why = "the theta column name is empty";
    return false;
  }
  for (const std::string& b : by) {
    if (b.empty()) {
      if (why) *why = "an empty column name in --by";
      return false;
    }
  }
  if (!response_column.empty() && !correct_column.empty()) {
    if (why) {
      *why =
          "--response and --correct exclude each other (one column says "
          "what counts as yes)";
    }
    return false;
  }
  if (response_value && response_column.empty()) {
    if (why) *why = "a --response value without a column";
    return false;
  }
  if ((!response_column.empty() || !correct_column.empty()) &&
      (kind == InputKind::kAggregated || kind == InputKind::kPaired)) {
    if (why) {
      *why =
          "--response and --correct apply to trial logs (one trial a row), "
          "not to tables of counts";
    }
    return false;
  }
  return limits.IsValid(why);
}

Status ParseResponseMapping(std::string_view text, InputOptions* options) {
  const size_t eq = text.find('=');
  const std::string_view column = Trim(text.substr(0, eq));
  if (column.empty()) {
    return Status::InvalidInput("--response " + Quote(text) +
                                ": expected COL or COL=VALUE");
  }
  options->response_column = std::string(column);
  if (eq == std::string_view::npos) {
    options->response_value.reset();
  } else {
    options->response_value = std::string(text.substr(eq + 1));
  }
  return Status::Ok();
}

Result<InputData> ReadInputs(const InputOptions& options,
                             const std::vector<std::string>& paths) {
  std::string why;
  if (!options.IsValid(&why)) return Status::InvalidInput(why);
  std::vector<std::string> files;
  for (const std::string& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<std::string> found;
      for (auto it = fs::recursive_directory_iterator(p, ec);
           !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
        const std::string name = it->path().filename().string();
        std::error_code type_ec;
        if (it->is_regular_file(type_ec) && name.size() > 8 &&
            name.substr(name.size() - 8) == "_beh.tsv") {
          found.push_back(it->path().string());
        }
      }
      if (ec) {
        return Status::InvalidInput(
            p + ": cannot read the folder: " + ec.message());
      }
      if (found.empty()) {
        return Status::InvalidInput(p +
                                    ": no *_beh.tsv trial logs in this folder");
      }
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
    } else {
      files.push_back(p);
    }
  }
  if (files.empty()) return Status::InvalidInput("no input files");
  InputReader reader(options);
  for (const std::string& path : files) {
    RELIEF_RETURN_IF_ERROR(reader.ReadPath(path));
    RELIEF_RETURN_IF_ERROR(reader.EndFile());
  }
  return reader.Finish();
}

bool ReadInputs(const InputOptions& options,
                const std::vector<std::string>& paths, InputData* out,
                std::string* error) {
  Result<InputData> r = ReadInputs(options, paths);
  if (!r.ok()) {
    *error = r.status().message();
    *out = InputData();
    return false;
  }
  *out = std::move(r).value();
  return true;
}

}  // namespace relief::analysis
