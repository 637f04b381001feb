#include "relief/analysis/data_input.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace relief::analysis {
namespace {

namespace fs = std::filesystem;

struct Table {
  std::string path;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> lines;  // 1-based line number of each row
  int header_line = 0;

  int Column(std::string_view name) const {
    for (size_t j = 0; j < header.size(); ++j) {
      if (header[j] == name) return static_cast<int>(j);
    }
    return -1;
  }
  bool Has(std::string_view name) const { return Column(name) >= 0; }
};

std::string Trim(std::string s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t\r\n");
  s = s.substr(first, last - first + 1);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') {
    s = s.substr(1, s.size() - 2);
  }
  return s;
}

std::vector<std::string> Split(const std::string& line, char delim) {
  std::vector<std::string> out;
  if (delim == ' ') {
    std::istringstream in(line);
    std::string f;
    while (in >> f) out.push_back(Trim(f));
    return out;
  }
  std::string f;
  std::istringstream in(line);
  while (std::getline(in, f, delim)) out.push_back(Trim(f));
  if (!line.empty() && line.back() == delim) out.push_back("");
  return out;
}

bool ReadTable(const std::string& path, Table* t, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = path + ": cannot open the file";
    return false;
  }
  t->path = path;
  std::string line;
  int number = 0;
  char delim = '\t';
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    if (t->header.empty()) {
      if (line.find('\t') == std::string::npos) {
        delim = line.find(',') != std::string::npos ? ',' : ' ';
      }
      t->header = Split(line, delim);
      t->header_line = number;
      for (size_t j = 0; j < t->header.size(); ++j) {
        if (t->header[j].empty()) {
          *error = path + ":" + std::to_string(number) + ": column " +
                   std::to_string(j + 1) + " has an empty name";
          return false;
        }
        for (size_t l = 0; l < j; ++l) {
          if (t->header[l] == t->header[j]) {
            *error = path + ":" + std::to_string(number) + ": column '" +
                     t->header[j] + "' appears twice in the header";
            return false;
          }
        }
      }
      continue;
    }
    std::vector<std::string> fields = Split(line, delim);
    if (fields.size() != t->header.size()) {
      *error = path + ":" + std::to_string(number) + ": expected " +
               std::to_string(t->header.size()) + " columns, found " +
               std::to_string(fields.size());
      return false;
    }
    t->rows.push_back(std::move(fields));
    t->lines.push_back(number);
  }
  if (in.bad()) {
    *error = path + ": read error";
    return false;
  }
  if (t->header.empty()) {
    *error = path + ": empty file (no header row)";
    return false;
  }
  return true;
}

std::string Where(const Table& t, size_t row, const std::string& column) {
  return t.path + ":" + std::to_string(t.lines[row]) + ": column '" + column +
         "'";
}

bool ParseNumber(const std::string& s, double* v) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && errno != ERANGE && std::isfinite(*v);
}

bool ParseCount(const std::string& s, int* v) {
  double d;
  if (!ParseNumber(s, &d) || d != std::floor(d) || d < 0 || d > 1e9) {
    return false;
  }
  *v = static_cast<int>(d);
  return true;
}

bool IsMissing(const std::string& s) { return s == "n/a" || s.empty(); }

bool Lower(std::string s, std::string_view needle) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return s.find(needle) != std::string::npos;
}

// The observer of a trial-log file: sub-<id> in its name, else its stem.
// (No std::regex: GCC 12's sanitizer build warns inside it.)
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

const char* kObserverColumns[] = {"participant_id", "observer"};

int ObserverColumn(const Table& t) {
  for (const char* c : kObserverColumns) {
    if (t.Has(c)) return t.Column(c);
  }
  return -1;
}

InputKind Detect(const Table& t, bool* paired_log) {
  *paired_log = false;
  if (t.Has("a") && t.Has("b") && t.Has("a_wins") && t.Has("b_wins")) {
    return InputKind::kPaired;
  }
  if (t.Has("x") && t.Has("n") && t.Has("k")) return InputKind::kAggregated;
  if (t.Has("chose_test")) {
    const int d = t.Column("design");
    if (d >= 0) {
      for (const auto& row : t.rows) {
        if (Lower(row[d], "paired")) {
          *paired_log = true;
          return InputKind::kPaired;
        }
      }
    }
    return InputKind::kTrialLog;
  }
  return InputKind::kAuto;
}

bool Require(const Table& t, std::initializer_list<std::string_view> cols,
             std::string_view kind, std::string* error) {
  for (std::string_view c : cols) {
    if (!t.Has(c)) {
      *error = t.path + ":" + std::to_string(t.header_line) + ": column '" +
               std::string(c) + "' missing (needed for input kind " +
               std::string(kind) + ")";
      return false;
    }
  }
  return true;
}

// Accumulates curves by (observer, condition) and angle.
class CurveCollector {
 public:
  void Add(const std::string& observer, const std::vector<std::string>& cond,
           std::optional<double> theta, BinomialPoint p, bool merge_x) {
    const auto key = std::make_pair(observer, cond);
    auto it = index_.find(key);
    if (it == index_.end()) {
      it = index_.emplace(key, groups_.size()).first;
      groups_.push_back({observer, cond, {}});
    }
    CurveGroup& g = groups_[it->second];
    CurveData* curve = nullptr;
    for (CurveData& c : g.curves) {
      if (c.theta_deg == theta) curve = &c;
    }
    if (!curve) {
      g.curves.push_back({theta, {}});
      curve = &g.curves.back();
    }
    if (merge_x) {
      for (BinomialPoint& q : curve->points) {
        if (q.x == p.x) {
          q.n += p.n;
          q.k += p.k;
          return;
        }
      }
    }
    curve->points.push_back(p);
  }

  std::vector<CurveGroup> Take(bool sort_x) {
    for (CurveGroup& g : groups_) {
      std::stable_sort(g.curves.begin(), g.curves.end(),
                       [](const CurveData& a, const CurveData& b) {
                         return a.theta_deg.value_or(-1e300) <
                                b.theta_deg.value_or(-1e300);
                       });
      if (!sort_x) continue;
      for (CurveData& c : g.curves) {
        std::stable_sort(c.points.begin(), c.points.end(),
                         [](const BinomialPoint& a, const BinomialPoint& b) {
                           return a.x < b.x;
                         });
      }
    }
    return std::move(groups_);
  }

 private:
  std::map<std::pair<std::string, std::vector<std::string>>, size_t> index_;
  std::vector<CurveGroup> groups_;
};

bool ReadTheta(const Table& t, size_t r, int col, std::optional<double>* theta,
               bool* missing, std::string* error) {
  *missing = false;
  theta->reset();
  if (col < 0) return true;
  const std::string& s = t.rows[r][col];
  if (IsMissing(s)) {
    *missing = true;
    return true;
  }
  double v;
  if (!ParseNumber(s, &v)) {
    *error = Where(t, r, "theta_deg") + ": '" + s + "' is not a number";
    return false;
  }
  *theta = v;
  return true;
}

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

bool InputOptions::IsValid(std::string* why) const {
  if (x_column.empty()) {
    if (why) *why = "the x column name is empty";
    return false;
  }
  for (const std::string& b : by) {
    if (b.empty()) {
      if (why) *why = "an empty column name in --by";
      return false;
    }
  }
  return true;
}

bool ReadInputs(const InputOptions& options,
                const std::vector<std::string>& paths, InputData* out,
                std::string* error) {
  *out = InputData();
  std::vector<std::string> files;
  for (const std::string& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<std::string> found;
      for (auto it = fs::recursive_directory_iterator(p, ec);
           !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (it->is_regular_file() && name.size() > 8 &&
            name.substr(name.size() - 8) == "_beh.tsv") {
          found.push_back(it->path().string());
        }
      }
      if (ec) {
        *error = p + ": cannot read the folder: " + ec.message();
        return false;
      }
      if (found.empty()) {
        *error = p + ": no *_beh.tsv trial logs in this folder";
        return false;
      }
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
    } else {
      files.push_back(p);
    }
  }
  if (files.empty()) {
    *error = "no input files";
    return false;
  }

  CurveCollector collector;
  std::map<std::pair<std::string, std::string>, std::pair<int, int>> pair_index;
  std::vector<std::pair<std::string, std::string>> pair_order;
  std::vector<std::string> observers;
  auto note_observer = [&](const std::string& o) {
    if (std::find(observers.begin(), observers.end(), o) == observers.end()) {
      observers.push_back(o);
    }
  };
  int skipped_response = 0, skipped_x = 0, skipped_theta = 0;
  int skipped_practice = 0;
  // Practice trials (practice = 1 in relief's trial logs) are not data.
  auto is_practice = [](const Table& t, const std::vector<std::string>& row) {
    return t.Has("practice") && row[t.Column("practice")] == "1";
  };
  bool condition_columns_set = false;

  for (const std::string& path : files) {
    Table t;
    if (!ReadTable(path, &t, error)) return false;
    bool paired_log = false;
    InputKind kind = Detect(t, &paired_log);
    if (options.kind != InputKind::kAuto) {
      kind = options.kind;
      paired_log = kind == InputKind::kPaired && !t.Has("a_wins");
    }
    if (kind == InputKind::kAuto) {
      *error = path + ":" + std::to_string(t.header_line) +
               ": cannot tell the input kind from the header (expected x, n, "
               "k; a, b, a_wins, b_wins; or a trial log with chose_test)";
      return false;
    }
    if (out->kind != InputKind::kAuto && out->kind != kind) {
      *error = path + ": is a " + std::string(InputKindName(kind)) +
               " input but the earlier files are " +
               std::string(InputKindName(out->kind));
      return false;
    }
    out->kind = kind;

    if (kind == InputKind::kPaired) {
      if (paired_log) {
        if (!Require(t, {"test_mode", "reference_mode", "chose_test"},
                     "paired (trial log)", error)) {
          return false;
        }
        out->files.emplace_back(path, "paired-comparison trial log");
      } else {
        if (!Require(t, {"a", "b", "a_wins", "b_wins"}, "paired", error)) {
          return false;
        }
        out->files.emplace_back(path, "paired-comparison table");
      }
      const int oc = ObserverColumn(t);
      for (size_t r = 0; r < t.rows.size(); ++r) {
        const auto& row = t.rows[r];
        std::string a, b;
        int aw = 0, bw = 0;
        if (paired_log) {
          if (is_practice(t, row)) {
            ++skipped_practice;
            continue;
          }
          a = row[t.Column("test_mode")];
          b = row[t.Column("reference_mode")];
          const std::string& c = row[t.Column("chose_test")];
          if (IsMissing(c)) {
            ++skipped_response;
            continue;
          }
          if (c != "0" && c != "1") {
            *error =
                Where(t, r, "chose_test") + ": '" + c + "' is not 1, 0 or n/a";
            return false;
          }
          (c == "1" ? aw : bw) = 1;
          if (IsMissing(a) || IsMissing(b)) {
            *error =
                Where(t, r, IsMissing(a) ? "test_mode" : "reference_mode") +
                ": missing item";
            return false;
          }
        } else {
          a = row[t.Column("a")];
          b = row[t.Column("b")];
          if (IsMissing(a) || IsMissing(b)) {
            *error = Where(t, r, IsMissing(a) ? "a" : "b") + ": missing item";
            return false;
          }
          for (const char* col : {"a_wins", "b_wins"}) {
            int* dst = std::string(col) == "a_wins" ? &aw : &bw;
            const std::string& s = row[t.Column(col)];
            if (!ParseCount(s, dst)) {
              *error = Where(t, r, col) + ": '" + s +
                       "' is not a non-negative integer";
              return false;
            }
          }
        }
        note_observer(oc >= 0 ? row[oc] : ObserverFromPath(path));
        const auto key = std::make_pair(a, b);
        if (!pair_index.count(key)) pair_order.push_back(key);
        pair_index[key].first += aw;
        pair_index[key].second += bw;
      }
      continue;
    }

    std::vector<std::string> cond_cols;
    const int oc = ObserverColumn(t);
    if (kind == InputKind::kAggregated) {
      if (!Require(t, {"x", "n", "k"}, "aggregated", error)) return false;
      out->files.emplace_back(path, "aggregated table");
      for (const std::string& h : t.header) {
        if (h == "x" || h == "n" || h == "k" || h == "theta_deg") continue;
        if (oc >= 0 && h == t.header[oc]) continue;
        cond_cols.push_back(h);
      }
    } else {
      if (!Require(t, {"chose_test"}, "trials", error)) return false;
      if (!t.Has(options.x_column)) {
        *error = path + ":" + std::to_string(t.header_line) + ": column '" +
                 options.x_column + "' missing (the x column; see --x)";
        return false;
      }
      for (const std::string& b : options.by) {
        if (!t.Has(b)) {
          *error = path + ":" + std::to_string(t.header_line) + ": column '" +
                   b + "' missing (named by --by)";
          return false;
        }
        if (b != "theta_deg") cond_cols.push_back(b);
      }
      out->files.emplace_back(path, "trial log");
    }
    if (!condition_columns_set) {
      out->condition_columns = cond_cols;
      condition_columns_set = true;
    } else if (cond_cols != out->condition_columns) {
      *error = path + ":" + std::to_string(t.header_line) +
               ": condition columns differ from the earlier files'";
      return false;
    }
    const int tc = t.Column("theta_deg");
    if (tc >= 0) out->has_theta = true;
    for (size_t r = 0; r < t.rows.size(); ++r) {
      const auto& row = t.rows[r];
      std::vector<std::string> cond;
      for (const std::string& c : cond_cols) cond.push_back(row[t.Column(c)]);
      std::optional<double> theta;
      bool theta_missing = false;
      if (!ReadTheta(t, r, tc, &theta, &theta_missing, error)) return false;
      const std::string observer =
          oc >= 0 ? row[oc]
                  : (kind == InputKind::kTrialLog ? ObserverFromPath(path)
                                                  : std::string("all"));
      BinomialPoint p;
      if (kind == InputKind::kAggregated) {
        const std::string& xs = row[t.Column("x")];
        const std::string& ns = row[t.Column("n")];
        const std::string& ks = row[t.Column("k")];
        if (!ParseNumber(xs, &p.x)) {
          *error = Where(t, r, "x") + ": '" + xs + "' is not a finite number";
          return false;
        }
        if (!ParseCount(ns, &p.n)) {
          *error =
              Where(t, r, "n") + ": '" + ns + "' is not a non-negative integer";
          return false;
        }
        if (!ParseCount(ks, &p.k)) {
          *error =
              Where(t, r, "k") + ": '" + ks + "' is not a non-negative integer";
          return false;
        }
        if (p.k > p.n) {
          *error = Where(t, r, "k") + ": k = " + ks + " exceeds n = " + ns;
          return false;
        }
        if (theta_missing) {
          *error = Where(t, r, "theta_deg") + ": missing value";
          return false;
        }
        note_observer(observer);
        collector.Add(observer, cond, theta, p, false);
      } else {
        if (is_practice(t, row)) {
          ++skipped_practice;
          continue;
        }
        const std::string& c = row[t.Column("chose_test")];
        if (IsMissing(c)) {
          ++skipped_response;
          continue;
        }
        if (c != "0" && c != "1") {
          *error =
              Where(t, r, "chose_test") + ": '" + c + "' is not 1, 0 or n/a";
          return false;
        }
        const std::string& xs = row[t.Column(options.x_column)];
        if (IsMissing(xs)) {
          ++skipped_x;
          continue;
        }
        if (!ParseNumber(xs, &p.x)) {
          *error = Where(t, r, options.x_column) + ": '" + xs +
                   "' is not a finite number";
          return false;
        }
        if (theta_missing) {
          ++skipped_theta;
          continue;
        }
        p.n = 1;
        p.k = c == "1";
        note_observer(observer);
        collector.Add(observer, cond, theta, p, true);
      }
    }
  }
  if (skipped_practice > 0) {
    out->warnings.push_back(std::to_string(skipped_practice) +
                            " practice trials (practice = 1) excluded");
  }
  if (skipped_response > 0) {
    out->warnings.push_back(std::to_string(skipped_response) +
                            " trials without a response (chose_test n/a) "
                            "skipped");
  }
  if (skipped_x > 0) {
    out->warnings.push_back(std::to_string(skipped_x) + " trials with " +
                            options.x_column + " = n/a skipped");
  }
  if (skipped_theta > 0) {
    out->warnings.push_back(std::to_string(skipped_theta) +
                            " trials with theta_deg = n/a skipped");
  }
  out->observers = observers;
  if (out->kind == InputKind::kPaired) {
    for (const auto& key : pair_order) {
      const auto& w = pair_index[key];
      out->pairs.push_back({key.first, key.second, w.first, w.second});
    }
    if (out->pairs.empty())
      out->warnings.push_back("no comparisons in the input");
  } else {
    out->groups = collector.Take(out->kind == InputKind::kTrialLog);
    if (out->groups.empty()) out->warnings.push_back("no trials in the input");
  }
  return true;
}

}  // namespace relief::analysis
