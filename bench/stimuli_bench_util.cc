#include "bench/stimuli_bench_util.h"

#include <stdlib.h>

#include <filesystem>
#include <set>

#include "relief/protocols/protocol.h"
#include "relief/stimuli/texture.h"

namespace relief::bench {

std::string MakeTempDir(const std::string& prefix) {
  std::string pattern =
      (std::filesystem::temp_directory_path() / (prefix + "-XXXXXX")).string();
  if (mkdtemp(pattern.data()) == nullptr) return "";
  return pattern;
}

bool ProtocolItems(const std::string& protocol, int size,
                   const std::string& observer,
                   std::vector<protocols::StimulusItem>* items,
                   std::string* error) {
  const std::string path =
      std::string(RELIEF_SOURCE_DIR) + "/protocols/" + protocol + ".toml";
  const protocols::LoadResult loaded = protocols::LoadProtocol(path);
  if (!loaded.ok()) {
    *error = "cannot load protocols/" + protocol + ".toml";
    return false;
  }
  protocols::Protocol p = *loaded.protocol;
  if (size > 0) p.stimulus.width_px = p.stimulus.height_px = size;
  protocols::StimulusSetOptions o;
  o.observer = observer;
  items->clear();
  Result<std::vector<protocols::StimulusItem>> set =
      protocols::ProtocolStimuli(p, o);
  if (!set.ok()) {
    *error = set.status().message();
    return false;
  }
  *items = std::move(set).value();
  std::set<std::string> builtins;
  for (const protocols::StimulusItem& item : *items) {
    if (item.spec.texture.rfind("builtin:", 0) == 0) {
      builtins.insert(item.spec.texture);
    }
  }
  for (const std::string& name : builtins) {
    if (!stimuli::LoadTexture(name, {}, error)) return false;
  }
  return true;
}

int64_t SetPixels(const std::vector<protocols::StimulusItem>& items) {
  int64_t pixels = 0;
  for (const protocols::StimulusItem& item : items) {
    pixels += int64_t(item.spec.width_px) * item.spec.height_px;
  }
  return pixels;
}

protocols::GenerateOptions BenchGenerateOptions(const std::string& out_dir) {
  protocols::GenerateOptions o;
  o.out_dir = out_dir;
  o.generator = {{"source", "bench"}};
  return o;
}

}  // namespace relief::bench
