#include "relief/protocols/protocol.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "internal/schema_parser.h"
#include "internal/schema_reader.h"
#include "internal/sha256.h"
#include "relief/base/file.h"

namespace relief::protocols {

using internal::DiagnosticSink;

std::string Diagnostic::ToString() const {
  if (line <= 0) return file + ": " + key + ": " + message;
  return file + ":" + std::to_string(line) + ": " + key + ": " + message;
}

std::string_view DesignName(DesignType type) {
  switch (type) {
    case DesignType::kConstant:
      return "constant";
    case DesignType::kPaired:
      return "paired";
    case DesignType::kStaircase:
      return "staircase";
  }
  return "constant";
}

std::string_view LayoutName(Layout layout) {
  return layout == Layout::kSequential ? "sequential" : "side_by_side";
}

std::string_view StepTypeName(StepType type) {
  switch (type) {
    case StepType::kLinear:
      return "linear";
    case StepType::kLog:
      return "log";
    case StepType::kDecibel:
      return "db";
  }
  return "linear";
}

std::string_view StaircaseMethodName(StaircaseMethod m) {
  return m == StaircaseMethod::kQuest ? "quest" : "updown";
}

int Duration::Frames(double refresh_hz) const {
  if (unit == Unit::kFrames) return static_cast<int>(value);
  if (value <= 0) return 0;
  const double frames = std::round(value * refresh_hz / 1000.0);
  return std::max(1, static_cast<int>(frames));
}

bool LoadOptions::IsValid(std::string* why) const {
  (void)why;
  return true;
}

const std::vector<std::string>& BuiltinObjects() {
  static const std::vector<std::string> kNames = {"plane", "cylinder", "sphere",
                                                  "torus"};
  return kNames;
}

const std::vector<std::string>& KeyNames() {
  static const std::vector<std::string> kNames = [] {
    std::vector<std::string> names;
    for (char c = 'a'; c <= 'z'; ++c) names.emplace_back(1, c);
    for (char c = '0'; c <= '9'; ++c) names.emplace_back(1, c);
    for (char c = '0'; c <= '9'; ++c) names.push_back(std::string("kp_") + c);
    for (const char* name :
         {"left", "right", "up", "down", "space", "enter", "kp_enter", "tab",
          "backspace", "escape", "comma", "period", "slash", "semicolon",
          "minus", "equal", "left_shift", "right_shift"}) {
      names.emplace_back(name);
    }
    return names;
  }();
  return kNames;
}

int PixelsForDegrees(double degrees, double viewing_distance_cm,
                     double screen_width_cm, int screen_width_px) {
  const double cm =
      2.0 * viewing_distance_cm * std::tan(degrees * M_PI / 360.0);
  const double px = cm * screen_width_px / screen_width_cm;
  if (!(px < 1e9)) return 1000000000;
  return static_cast<int>(std::lround(px));
}

LoadResult ParseProtocol(std::string_view text, const std::string& path,
                         const LoadOptions& options) {
  LoadResult result;
  DiagnosticSink sink(path, &result.diagnostics);
  Protocol protocol;
  protocol.file = path;
  protocol.text = std::string(text);
  protocol.sha256 = internal::Sha256Hex(text);
  {
    std::error_code ec;
    std::filesystem::path absolute = std::filesystem::absolute(path, ec);
    if (ec) absolute = std::filesystem::path(path);
    protocol.directory = absolute.lexically_normal().parent_path().string();
  }
  // Before the parser: it recurses once per level, so a deep enough text
  // would exhaust the stack.
  if (const auto deep = internal::FindExcessiveDepth(text)) {
    sink.Add(deep->line, "toml",
             "nests deeper than " + std::to_string(internal::kMaxTomlDepth) +
                 " levels (table-header and dotted-key parts, arrays and "
                 "inline tables together)");
    return result;
  }
  toml::table root;
#if TOML_EXCEPTIONS
  try {
    root = toml::parse(text, std::string_view(path));
  } catch (const toml::parse_error& e) {
    sink.Add(std::max(1, static_cast<int>(e.source().begin.line)), "toml",
             "syntax error: " + std::string(e.description()));
    return result;
  }
#else
  toml::parse_result parsed = toml::parse(text, std::string_view(path));
  if (!parsed) {
    const toml::parse_error& e = parsed.error();
    sink.Add(std::max(1, static_cast<int>(e.source().begin.line)), "toml",
             "syntax error: " + std::string(e.description()));
    return result;
  }
  root = std::move(parsed).table();
#endif
  internal::SchemaParser parser(&sink, &protocol, options);
  parser.Run(root);
  std::stable_sort(
      result.diagnostics.begin(), result.diagnostics.end(),
      [](const Diagnostic& a, const Diagnostic& b) { return a.line < b.line; });
  if (sink.dropped() > 0) {
    result.diagnostics.push_back(
        {path, 0, "file",
         "and " + std::to_string(sink.dropped()) +
             " more problems (the first " +
             std::to_string(internal::kMaxDiagnostics) + " are listed)"});
  }
  if (result.diagnostics.empty()) result.protocol = std::move(protocol);
  return result;
}

LoadResult LoadProtocol(const std::string& path, const LoadOptions& options) {
  // A regular file of at most kMaxProtocolBytes: a FIFO, a device such as
  // /dev/zero or a folder is refused before anything blocks or grows.
  Result<std::string> text = ::relief::ReadFile(path, kMaxProtocolBytes);
  if (!text.ok()) {
    std::string why = text.status().message();
    for (const std::string& prefix :
         {path + ": ", "cannot read " + path + ": "}) {
      if (why.rfind(prefix, 0) == 0) why = why.substr(prefix.size());
    }
    LoadResult result;
    result.diagnostics.push_back({path, 0, "file", "cannot read: " + why});
    return result;
  }
  return ParseProtocol(*text, path, options);
}

}  // namespace relief::protocols
