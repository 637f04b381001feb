#include "util.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>

#include "command.h"
#include "relief/base/file.h"
#include "relief/protocols/stimulus_render.h"
#include "relief/protocols/stimulus_set.h"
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
  const Status status = ::relief::WriteFileAtomic(path, content);
  if (!status.ok()) throw WriteError(status.message());
}

nlohmann::json StatisticsJson(const stimuli::ImageStatistics& stats) {
  auto number = [](const std::optional<double>& v) -> nlohmann::json {
    if (!v || !std::isfinite(*v)) return nullptr;
    return *v;
  };
  nlohmann::json j;
  j["pixels"] = stats.pixels;
  j["mean"] = number(stats.mean);
  j["sd"] = number(stats.sd);
  j["p5"] = number(stats.p5);
  j["p50"] = number(stats.p50);
  j["p95"] = number(stats.p95);
  j["contrast"] = number(stats.contrast);
  j["blackshot"] = number(stats.blackshot);
  j["black_level"] = stats.black_level;
  j["skewness"] = number(stats.skewness);
  j["kurtosis"] = number(stats.kurtosis);
  j["bimodality"] = number(stats.bimodality);
  j["histogram"] = {
      {"bins", 256},
      {"definition", "bin k counts values v with round(255 v) = k"},
      {"counts", stats.histogram}};
  j["notes"] = stats.notes;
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
  std::vector<protocols::StimulusItem> items;
  std::string why;
  if (!protocols::ProtocolStimuli(protocol, {}, &items, &why)) {
    throw UsageError(context + why);
  }
  std::vector<std::string> textures;
  for (const protocols::StimulusItem& item : items) {
    if (!protocols::CheckRenderable(item.spec, &why)) {
      throw UsageError(context + why);
    }
    protocols::MappedStimulus mapped;
    if (protocols::MapStimulus(item.spec, &mapped, &why) &&
        std::find(textures.begin(), textures.end(), mapped.texture_source) ==
            textures.end()) {
      textures.push_back(mapped.texture_source);
    }
  }
  for (const std::string& texture : textures) {
    if (!stimuli::LoadTexture(texture, {}, &why)) {
      throw UsageError(context + why);
    }
  }
}

}  // namespace relief::app
