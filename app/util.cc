#include "util.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <set>
#include <string_view>
#include <type_traits>

#include "command.h"
#include "relief/base/file.h"
#include "relief/protocols/stimulus_render.h"
#include "relief/protocols/stimulus_set.h"
#include "relief/stimuli/statistics_fields.h"
#include "relief/stimuli/texture.h"

namespace relief::app {

namespace {

bool ParseDouble(std::string_view text, double* value) {
  const auto [ptr, ec] =
      std::from_chars(text.data(), text.data() + text.size(), *value);
  return ec == std::errc() && ptr == text.data() + text.size() &&
         std::isfinite(*value);
}

std::vector<std::string> Split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const size_t end = text.find(sep, start);
    parts.push_back(text.substr(start, end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return parts;
}

}  // namespace

void ParseSize(const std::string& text, const std::string& flag, int* width,
               int* height) {
  const size_t x = text.find_first_of("xX");
  int w = 0, h = 0;
  bool ok = x != std::string::npos;
  if (ok) {
    const char* b = text.data();
    const auto r1 = std::from_chars(b, b + x, w);
    const auto r2 = std::from_chars(b + x + 1, b + text.size(), h);
    ok = r1.ec == std::errc() && r1.ptr == b + x && r2.ec == std::errc() &&
         r2.ptr == b + text.size();
  }
  if (!ok || w <= 0 || h <= 0 || w > 16384 || h > 16384) {
    throw UsageError(flag + " '" + text +
                     "' is not WxH with W and H in [1, 16384]");
  }
  *width = w;
  *height = h;
}

void ParsePair(const std::string& text, const std::string& flag, double* x,
               double* y) {
  const std::vector<std::string> parts = Split(text, ',');
  if (parts.size() != 2 || !ParseDouble(parts[0], x) ||
      !ParseDouble(parts[1], y)) {
    throw UsageError(flag + " '" + text + "' is not X,Y with finite numbers");
  }
}

std::vector<double> ParseNumberList(const std::string& text,
                                    const std::string& flag) {
  std::vector<double> values;
  for (const std::string& item : Split(text, ',')) {
    const std::vector<std::string> range = Split(item, ':');
    double a = 0, b = 0, step = 0;
    if (range.size() == 1 && ParseDouble(item, &a)) {
      values.push_back(a);
    } else if (range.size() == 3 && ParseDouble(range[0], &a) &&
               ParseDouble(range[1], &b) && ParseDouble(range[2], &step) &&
               step > 0 && b >= a && (b - a) / step < 1e6) {
      const long n = std::lround(std::floor((b - a) / step + 1e-9));
      for (long i = 0; i <= n; ++i) values.push_back(a + i * step);
    } else {
      throw UsageError(flag + " '" + item +
                       "' is not a finite number or lo:hi:step range");
    }
  }
  return values;
}

void WriteFileAtomic(const std::string& path, const std::string& content) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : ".";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw UsageError(path + ": folder " + dir.string() + " does not exist");
  }
  // A unique temporary beside the file, every write and the close checked,
  // renamed into place; removed on failure. A write failure is exit 1.
  ThrowIfError(::relief::WriteFileAtomic(path, content, Durability::kNoSync));
}

nlohmann::json StatisticsJson(const stimuli::ImageStatistics& stats) {
  nlohmann::json j;
  stimuli::VisitStatisticsFields(stats, [&j](const char* name,
                                             const auto& value) {
    using T = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<T, std::optional<double>>) {
      j[name] = value && std::isfinite(*value) ? nlohmann::json(*value)
                                               : nlohmann::json(nullptr);
    } else if constexpr (std::is_same_v<T, decltype(stats.histogram)>) {
      j[name] = {{"bins", 256},
                 {"definition", "bin k counts values v with round(255 v) = k"},
                 {"counts", value}};
    } else {
      j[name] = value;
    }
  });
  return j;
}

void WarnOnce(const std::string& message) {
  static std::mutex mutex;
  static std::set<std::string> seen;
  std::lock_guard<std::mutex> lock(mutex);
  if (seen.insert(message).second) {
    std::fprintf(stderr, "relief: warning: %s\n", message.c_str());
  }
}

void RequireRenderable(const protocols::Protocol& protocol,
                       const std::string& context) {
  const Result<std::vector<protocols::StimulusItem>> items =
      protocols::ProtocolStimuli(protocol, {});
  if (!items.ok()) throw UsageError(context + items.status().message());
  std::vector<std::string> textures;
  for (const protocols::StimulusItem& item : *items) {
    if (const Status s = protocols::CheckRenderable(item.spec); !s.ok()) {
      throw UsageError(context + s.message());
    }
    // Physical stimuli have no texture.
    const Result<protocols::MappedStimulus> mapped =
        protocols::MapStimulus(item.spec);
    if (mapped.ok() && std::find(textures.begin(), textures.end(),
                                 mapped->texture_source) == textures.end()) {
      textures.push_back(mapped->texture_source);
    }
  }
  // A known built-in texture needs no file and cannot fail to generate:
  // its name is checked, not the texture made (plaster's generation was
  // 0.15 s of CPU, nine tenths of `relief protocol check`).
  const std::vector<std::string> builtins = stimuli::BuiltinTextureNames();
  std::string why;
  for (const std::string& texture : textures) {
    const std::string_view prefix = "builtin:";
    if (texture.rfind(prefix, 0) == 0 &&
        std::find(builtins.begin(), builtins.end(),
                  texture.substr(prefix.size())) != builtins.end()) {
      continue;
    }
    if (!stimuli::LoadTexture(texture, {}, &why)) {
      throw UsageError(context + why);
    }
  }
}

namespace {
std::string& CommandLineStorage() {
  static std::string line;
  return line;
}

// `arg` quoted for a POSIX shell when it holds anything but safe characters.
std::string ShellQuoted(const std::string& arg) {
  const bool safe =
      !arg.empty() && std::all_of(arg.begin(), arg.end(), [](unsigned char c) {
        return std::isalnum(c) ||
               std::string_view("_-+./:=,@%").find(static_cast<char>(c)) !=
                   std::string_view::npos;
      });
  if (safe) return arg;
  std::string out(1, '\'');
  for (char c : arg) {
    if (c == '\'') {
      out.append("'\\''");
    } else {
      out.push_back(c);
    }
  }
  out.push_back('\'');
  return out;
}
}  // namespace

void SetCommandLine(int argc, const char* const* argv) {
  std::string line = "relief";
  for (int i = 1; i < argc; ++i) {
    line.push_back(' ');
    line.append(ShellQuoted(argv[i]));
  }
  CommandLineStorage() = line;
}

const std::string& CommandLine() { return CommandLineStorage(); }

}  // namespace relief::app
