#include "relief/analysis/prior.h"

#include <toml++/toml.h>
#include <cmath>

#include <set>
#include <string_view>

#include "relief/base/file.h"
#include "relief/base/format.h"

namespace relief::analysis {
namespace {

using Shape = ParameterPrior::Shape;

std::string Where(const std::string& path, const toml::node& node,
                  const std::string& key) {
  return path + ":" + std::to_string(node.source().begin.line) + ": " + key;
}

Result<double> Number(const std::string& path, const toml::node& node,
                      const std::string& key) {
  if (const auto v = node.value<double>(); v && std::isfinite(*v)) return *v;
  return Status::InvalidInput(Where(path, node, key) +
                              ": expected a finite number");
}

Result<std::pair<double, double>> Pair(const std::string& path,
                                       const toml::node& node,
                                       const std::string& key) {
  const toml::array* a = node.as_array();
  if (a == nullptr || a->size() != 2) {
    return Status::InvalidInput(Where(path, node, key) +
                                ": expected two numbers [a, b]");
  }
  RELIEF_ASSIGN_OR_RETURN(const double x, Number(path, *a->get(0), key));
  RELIEF_ASSIGN_OR_RETURN(const double y, Number(path, *a->get(1), key));
  return std::pair{x, y};
}

// The table [name] of a prior file once its shape is known: the keys the
// shape needs and those it refuses.
struct ShapeTable {
  const std::string& path;
  const std::string& name;
  const toml::table& t;
  const toml::node& shape;  // the value of 'shape'
  const std::string& s;     // that value as a string

  // "<path>:<line>: <name>.shape", where an error about the shape points.
  std::string AtShape() const { return Where(path, shape, name + ".shape"); }

  Result<const toml::node*> Need(const char* k) const {
    const toml::node* n = t.get(k);
    if (n == nullptr) {
      return Status::InvalidInput(AtShape() + " = \"" + s + "\" needs '" + k +
                                  "'");
    }
    return n;
  }

  Status Refuse(std::initializer_list<const char*> keys) const {
    for (const char* k : keys) {
      if (const toml::node* n = t.get(k)) {
        return Status::InvalidInput(Where(path, *n, name + "." + k) +
                                    ": not used by shape \"" + s + "\"");
      }
    }
    return Status::Ok();
  }
};

// Refuses a key a parameter's table does not know.
Status CheckKeys(const std::string& path, const std::string& name,
                 const toml::table& t) {
  static const std::set<std::string> kKeys = {
      "shape", "range", "falloff", "mean", "sd", "a", "b"};
  for (const auto& [key, node] : t) {
    if (!kKeys.count(std::string(key.str()))) {
      return Status::InvalidInput(
          Where(path, node, name + "." + std::string(key.str())) +
          ": unknown key");
    }
  }
  return Status::Ok();
}

// shape = "window": range = [lo, hi], optional falloff = [below, above]
// (half the range each by default).
Status ReadWindow(const ShapeTable& st, bool rate, ParameterPrior* p) {
  if (rate) {
    return Status::InvalidInput(st.AtShape() +
                                ": rates take \"beta\", \"flat\" or "
                                "\"default\"");
  }
  const std::string& path = st.path;
  const std::string& name = st.name;
  p->shape = Shape::kWindow;
  RELIEF_RETURN_IF_ERROR(st.Refuse({"mean", "sd", "a", "b"}));
  RELIEF_ASSIGN_OR_RETURN(const toml::node* r, st.Need("range"));
  RELIEF_ASSIGN_OR_RETURN(const auto range, Pair(path, *r, name + ".range"));
  if (!(range.first < range.second)) {
    return Status::InvalidInput(Where(path, *r, name + ".range") +
                                ": needs lo < hi");
  }
  p->lo = range.first;
  p->hi = range.second;
  p->fall_lo = p->fall_hi = 0.5 * (p->hi - p->lo);
  if (const toml::node* f = st.t.get("falloff")) {
    RELIEF_ASSIGN_OR_RETURN(const auto fall, Pair(path, *f, name + ".falloff"));
    if (!(fall.first > 0 && fall.second > 0)) {
      return Status::InvalidInput(Where(path, *f, name + ".falloff") +
                                  ": both must be > 0");
    }
    p->fall_lo = fall.first;
    p->fall_hi = fall.second;
  }
  return Status::Ok();
}

// shape = "normal": mean and sd > 0.
Status ReadNormal(const ShapeTable& st, bool rate, ParameterPrior* p) {
  if (rate) {
    return Status::InvalidInput(st.AtShape() +
                                ": rates take \"beta\", \"flat\" or "
                                "\"default\"");
  }
  const std::string& path = st.path;
  const std::string& name = st.name;
  p->shape = Shape::kNormal;
  RELIEF_RETURN_IF_ERROR(st.Refuse({"range", "falloff", "a", "b"}));
  RELIEF_ASSIGN_OR_RETURN(const toml::node* m, st.Need("mean"));
  RELIEF_ASSIGN_OR_RETURN(const toml::node* d, st.Need("sd"));
  RELIEF_ASSIGN_OR_RETURN(p->mean, Number(path, *m, name + ".mean"));
  RELIEF_ASSIGN_OR_RETURN(p->sd, Number(path, *d, name + ".sd"));
  if (!(p->sd > 0)) {
    return Status::InvalidInput(Where(path, *d, name + ".sd") +
                                ": must be > 0");
  }
  return Status::Ok();
}

// shape = "beta" (rates only): a and b, both >= 1.
Status ReadBeta(const ShapeTable& st, bool rate, ParameterPrior* p) {
  if (!rate) {
    return Status::InvalidInput(st.AtShape() +
                                ": \"beta\" is for the rates (lapse, "
                                "guess)");
  }
  const std::string& path = st.path;
  const std::string& name = st.name;
  p->shape = Shape::kBeta;
  RELIEF_RETURN_IF_ERROR(st.Refuse({"range", "falloff", "mean", "sd"}));
  RELIEF_ASSIGN_OR_RETURN(const toml::node* a, st.Need("a"));
  RELIEF_ASSIGN_OR_RETURN(const toml::node* b, st.Need("b"));
  RELIEF_ASSIGN_OR_RETURN(p->a, Number(path, *a, name + ".a"));
  RELIEF_ASSIGN_OR_RETURN(p->b, Number(path, *b, name + ".b"));
  if (!(p->a >= 1 && p->b >= 1)) {
    return Status::InvalidInput(
        Where(path, *a, name + ".a") +
        ": a and b must be >= 1 (a density that is infinite at 0 or 1 "
        "has no maximum a posteriori)");
  }
  return Status::Ok();
}

Status ReadParameter(const std::string& path, const std::string& name,
                     const toml::table& t, bool rate, ParameterPrior* out) {
  RELIEF_RETURN_IF_ERROR(CheckKeys(path, name, t));
  const toml::node* shape = t.get("shape");
  if (shape == nullptr) {
    return Status::InvalidInput(path + ": [" + name + "]: 'shape' missing");
  }
  const std::optional<std::string> s = shape->value<std::string>();
  if (!s) {
    return Status::InvalidInput(Where(path, *shape, name + ".shape") +
                                ": expected a string");
  }
  const ShapeTable st{path, name, t, *shape, *s};
  ParameterPrior p;
  if (*s == "default" || *s == "flat") {
    p.shape = *s == "default" ? Shape::kDefault : Shape::kFlat;
    RELIEF_RETURN_IF_ERROR(
        st.Refuse({"range", "falloff", "mean", "sd", "a", "b"}));
  } else if (*s == "window") {
    RELIEF_RETURN_IF_ERROR(ReadWindow(st, rate, &p));
  } else if (*s == "normal") {
    RELIEF_RETURN_IF_ERROR(ReadNormal(st, rate, &p));
  } else if (*s == "beta") {
    RELIEF_RETURN_IF_ERROR(ReadBeta(st, rate, &p));
  } else {
    return Status::InvalidInput(st.AtShape() + ": unknown shape '" + *s +
                                "' (default, flat, window, normal, beta)");
  }
  *out = p;
  return Status::Ok();
}

}  // namespace

bool PriorOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why) *why = s;
    return false;
  };
  const std::pair<const char*, const ParameterPrior*> all[] = {
      {"threshold", &threshold},
      {"width", &width},
      {"lapse", &lapse},
      {"guess", &guess},
      {"k", &k}};
  for (const auto& [name, p] : all) {
    const bool rate =
        std::string_view(name) == "lapse" || std::string_view(name) == "guess";
    switch (p->shape) {
      case Shape::kDefault:
      case Shape::kFlat:
        break;
      case Shape::kWindow:
        if (rate || !(p->lo < p->hi && p->fall_lo > 0 && p->fall_hi > 0)) {
          return fail(std::string("prior ") + name +
                      ": a window needs lo < hi and positive fall-offs");
        }
        break;
      case Shape::kNormal:
        if (rate || !(p->sd > 0 && std::isfinite(p->mean))) {
          return fail(std::string("prior ") + name + ": normal needs sd > 0");
        }
        break;
      case Shape::kBeta:
        if (!rate || !(p->a >= 1 && p->b >= 1)) {
          return fail(std::string("prior ") + name +
                      ": beta is for rates, with a, b >= 1");
        }
        break;
    }
  }
  return true;
}

PriorOptions DefaultPrior() {
  PriorOptions p;
  p.enabled = true;
  p.source = "default";
  return p;
}

Result<PriorOptions> ReadPriorFile(const std::string& path) {
  // A prior file is a few lines: a small size limit, and no line deep
  // enough (dotted keys, nested arrays) to exhaust the parser's stack.
  constexpr int64_t kMaxPriorFileBytes = 16 << 10;
  RELIEF_ASSIGN_OR_RETURN(const std::string text,
                          ReadFile(path, kMaxPriorFileBytes, "prior"));
  {
    int line = 1, depth = 0;
    for (char c : text) {
      if (c == '\n') {
        ++line;
        depth = 0;
      } else if (c == '.' || c == '[' || c == '{') {
        if (++depth > 64) {
          return Status::InvalidInput(path + ":" + std::to_string(line) +
                                      ": too deeply nested for a prior file");
        }
      }
    }
  }
  toml::table root;
#if TOML_EXCEPTIONS
  try {
    root = toml::parse(text, std::string_view(path));
  } catch (const toml::parse_error& e) {
    return Status::InvalidInput(path + ":" +
                                std::to_string(e.source().begin.line) + ": " +
                                std::string(e.description()));
  }
#else
  toml::parse_result parsed = toml::parse(text, std::string_view(path));
  if (!parsed) {
    const toml::parse_error& e = parsed.error();
    return Status::InvalidInput(path + ":" +
                                std::to_string(e.source().begin.line) + ": " +
                                std::string(e.description()));
  }
  root = std::move(parsed).table();
#endif
  PriorOptions out = DefaultPrior();
  out.source = path;
  for (const auto& [key, node] : root) {
    const std::string name(key.str());
    ParameterPrior* target = name == "threshold" ? &out.threshold
                             : name == "width"   ? &out.width
                             : name == "lapse"   ? &out.lapse
                             : name == "guess"   ? &out.guess
                             : name == "k"       ? &out.k
                                                 : nullptr;
    if (target == nullptr) {
      return Status::InvalidInput(
          Where(path, node, name) +
          ": unknown table (threshold, width, lapse, guess, k)");
    }
    const toml::table* t = node.as_table();
    if (t == nullptr) {
      return Status::InvalidInput(Where(path, node, name) +
                                  ": expected a table [" + name + "]");
    }
    RELIEF_RETURN_IF_ERROR(ReadParameter(
        path, name, *t, name == "lapse" || name == "guess", target));
  }
  return out;
}

Result<PriorOptions> ParsePriorOption(const std::string& text) {
  if (text == "none") return PriorOptions();
  if (text == "default") return DefaultPrior();
  return ReadPriorFile(text);
}

}  // namespace relief::analysis
