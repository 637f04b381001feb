// [factors] and the texture and mesh files they name
// (schema_parser.h).
#include "schema_parser.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "relief/stimuli/mesh.h"
#include "relief/stimuli/texture.h"

namespace relief::protocols::internal {

using stimuli::Mode;

namespace {

bool EndsWithObj(const std::string& s) {
  if (s.size() < 4) return false;
  std::string tail = s.substr(s.size() - 4);
  std::transform(tail.begin(), tail.end(), tail.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return tail == ".obj";
}

}  // namespace

void SchemaParser::CheckAsset(TableReader& t, const std::string& element_key,
                              int line, const std::string& name, bool is_mesh) {
  const std::string key = t.KeyPath(element_key);
  if (name.empty()) {
    sink_->Add(line, key, "must not be empty");
    return;
  }
  if (!is_mesh && name.rfind("builtin:", 0) == 0) {
    std::vector<std::string> known;
    for (const std::string& n : stimuli::BuiltinTextureNames()) {
      known.push_back("builtin:" + n);
    }
    if (std::find(known.begin(), known.end(), name) == known.end()) {
      sink_->Add(line, key,
                 "unknown built-in texture " + Quote(name) +
                     " (built in: " + JoinQuoted(known) + ")");
    }
    return;
  }
  if (is_mesh) {
    const auto& known = BuiltinObjects();
    if (std::find(known.begin(), known.end(), name) != known.end()) return;
    if (!EndsWithObj(name)) {
      sink_->Add(line, key,
                 "unknown object " + Quote(name) + " (" + JoinQuoted(known) +
                     ", or the path of an .obj mesh)");
      return;
    }
  }
  namespace fs = std::filesystem;
  fs::path path(name);
  if (path.is_relative()) path = fs::path(p_->directory) / path;
  const std::string absolute = path.lexically_normal().string();
  if (!options_.require_assets) return;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) {
    sink_->Add(line, key,
               std::string(is_mesh ? "mesh" : "texture") +
                   " file not found: " + absolute);
    return;
  }
  if (!fs::is_regular_file(status)) {
    sink_->Add(line, key, "not a regular file: " + absolute);
    return;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    sink_->Add(line, key, "cannot read " + absolute);
    return;
  }
  if (is_mesh) {
    // Read now, within the mesh reader's limits (cached for the render):
    // a run must not find out at its first trial.
    std::string why;
    if (!stimuli::LoadObjMesh(absolute, &why)) {
      sink_->Add(line, key, why);
      return;
    }
  }
  if (options_.check_asset) {
    const std::string problem = options_.check_asset(absolute, is_mesh);
    if (!problem.empty()) sink_->Add(line, key, problem);
  }
}

void SchemaParser::CheckAssets(TableReader& t, const std::string& key,
                               const std::vector<std::string>& names,
                               bool is_mesh) {
  const toml::node* node = t.Node(key);
  for (size_t i = 0; i < names.size(); ++i) {
    int line = t.LineOf(key);
    std::string element_key = key;
    if (const auto* array = node->as_array()) {
      line = internal::LineOf(*array->get(i));
      element_key = key + "[" + std::to_string(i) + "]";
    }
    CheckAsset(t, element_key, line, names[i], is_mesh);
  }
}

void SchemaParser::ReadFactors(TableReader& t) {
  FactorLevels& f = p_->factors;
  if (type_ == DesignType::kPaired && p_->paired_modes.empty()) {
    t.Accept("s");  // [paired] was invalid; s cannot be judged
  } else if (type_ == DesignType::kStaircase) {
    t.Forbid("s", "staircase designs set s adaptively (staircase.start)");
  } else if (type_ && !UsesFactorS()) {
    t.Forbid("s", "no interval of this design is rendered in '2.5d'");
  } else if (type_) {
    if (auto v = t.NumberList("s", Range{0, 1}, true, 1, 1000, true)) {
      f.s = *v;
    } else if (t.present() && !t.Has("s")) {
      t.Missing("s");
    }
  } else {
    t.Accept("s");
  }
  if (auto v = t.NumberList("theta_deg", Range{0, 90}, true, 1, 1000, true)) {
    f.theta_deg = *v;
  } else if (t.present() && !t.Has("theta_deg")) {
    t.Missing("theta_deg");
  }
  f.phi_deg = {0};
  if (auto v = t.NumberList("phi_deg", Range{-360, 360}, true, 1, 1000, true)) {
    f.phi_deg = *v;
  }
  if (auto v = t.StringList("object", true, 1, 100, true)) {
    f.object = *v;
    CheckAssets(t, "object", f.object, true);
    if (UsesPhysical()) {
      for (const std::string& o : f.object) {
        if (o != "plane") {
          t.Error("object",
                  "the physical reference is rendered on planes "
                  "only, got " +
                      Quote(o));
          break;
        }
      }
    }
  } else if (t.present() && !t.Has("object")) {
    t.Missing("object");
  }
  if (auto v = t.StringList("texture", true, 1, 100, true)) {
    f.texture = *v;
    CheckAssets(t, "texture", f.texture, false);
  } else if (t.present() && !t.Has("texture")) {
    t.Missing("texture");
  }
  t.Finish();
}

}  // namespace relief::protocols::internal
