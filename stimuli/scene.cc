#include "relief/stimuli/scene.h"

#include <cmath>

#include "relief/base/check.h"
#include "relief/base/format.h"
#include "relief/base/text.h"

namespace relief::stimuli {

std::string_view ObjectName(ObjectKind kind) {
  switch (kind) {
    case ObjectKind::kPlane:
      return "plane";
    case ObjectKind::kCylinder:
      return "cylinder";
    case ObjectKind::kSphere:
      return "sphere";
    case ObjectKind::kTorus:
      return "torus";
    case ObjectKind::kMesh:
      return "mesh";
  }
  return "plane";
}

std::optional<ObjectKind> ParseObject(std::string_view name) {
  for (ObjectKind k : {ObjectKind::kPlane, ObjectKind::kCylinder,
                       ObjectKind::kSphere, ObjectKind::kTorus}) {
    if (ObjectName(k) == name) return k;
  }
  if (name.size() > 4) {
    std::string ext(name.substr(name.size() - 4));
    for (char& c : ext) c = static_cast<char>(std::tolower(c));
    if (ext == ".obj") return ObjectKind::kMesh;
  }
  return std::nullopt;
}

std::optional<CameraKind> ParseCamera(std::string_view name) {
  if (name == "orthographic" || name == "ortho") {
    return CameraKind::kOrthographic;
  }
  if (name == "perspective") return CameraKind::kPerspective;
  return std::nullopt;
}

std::optional<Mapping> ParseMapping(std::string_view name) {
  if (name == "orthographic" || name == "ortho") return Mapping::kOrthographic;
  if (name == "uv") return Mapping::kUv;
  return std::nullopt;
}

namespace {
bool Finite(double v, const char* name, std::string* why) {
  if (std::isfinite(v)) return true;
  *why = std::string(name) + " = " + ::relief::FormatShortest(v) +
         " is not a finite number";
  return false;
}
}  // namespace

bool SceneOptions::IsValid(std::string* why) const {
  why = ReasonSink(why);
  if (!Finite(theta_deg, "theta", why) || !Finite(phi_deg, "phi", why) ||
      !Finite(fov_deg, "fov", why) ||
      !Finite(texture_scale, "texture scale", why) ||
      !Finite(offset_x, "offset x", why) ||
      !Finite(offset_y, "offset y", why) ||
      !Finite(rotate_x_deg, "rotate x", why) ||
      !Finite(rotate_y_deg, "rotate y", why) ||
      !Finite(background, "background", why)) {
    return false;
  }
  if (theta_deg < 0.0 || theta_deg > 180.0) {
    *why = "theta = " + ::relief::FormatShortest(theta_deg) +
           " degrees is outside [0, 180]";
    return false;
  }
  if (width < 0 || height < 0 || (width == 0) != (height == 0) ||
      width > 16384 || height > 16384) {
    *why = "size " + std::to_string(width) + "x" + std::to_string(height) +
           " is not between 1x1 and 16384x16384";
    return false;
  }
  if (!(fov_deg > 0.0 && fov_deg < 170.0)) {
    *why = "fov = " + ::relief::FormatShortest(fov_deg) +
           " degrees is outside (0, 170)";
    return false;
  }
  if (!(texture_scale > 0.0 && texture_scale <= 1e6)) {
    *why = "texture scale = " + ::relief::FormatShortest(texture_scale) +
           " is outside (0, 1e6]";
    return false;
  }
  if (std::abs(offset_x) > 1e9 || std::abs(offset_y) > 1e9) {
    *why = "texture offset beyond 1e9 texels";
    return false;
  }
  if (!(background >= 0.0 && background <= 1.0)) {
    *why = "background = " + ::relief::FormatShortest(background) +
           " is outside [0, 1]";
    return false;
  }
  if (supersample < 1 || supersample > 16) {
    *why =
        "supersample = " + std::to_string(supersample) + " is outside [1, 16]";
    return false;
  }
  if (object == ObjectKind::kMesh && mesh_path.empty()) {
    *why = "mesh object without an OBJ file";
    return false;
  }
  return true;
}

bool SceneOptions::IsPlaneContract() const {
  return object == ObjectKind::kPlane && width == 0 && height == 0 &&
         camera == CameraKind::kOrthographic &&
         mapping == Mapping::kOrthographic && texture_scale == 1.0 &&
         offset_x == std::floor(offset_x) && offset_y == std::floor(offset_y) &&
         rotate_x_deg == 0.0 && rotate_y_deg == 0.0;
}

namespace {
// cos and sin of an angle in degrees, exact at multiples of 90 degrees (so
// that theta = 90 gives cos theta = 0, not 6e-17).
void CosSinDeg(double deg, double* c, double* s) {
  const double r = std::fmod(deg, 360.0);
  const double quarter = r / 90.0;
  if (quarter == std::floor(quarter)) {
    const int q = (static_cast<int>(quarter) % 4 + 4) % 4;
    static const double kCos[] = {1, 0, -1, 0};
    static const double kSin[] = {0, 1, 0, -1};
    *c = kCos[q];
    *s = kSin[q];
    return;
  }
  const double rad = r * M_PI / 180.0;
  *c = std::cos(rad);
  *s = std::sin(rad);
}
}  // namespace

glm::dvec3 LightDirection(double theta_deg, double phi_deg) {
  double ct, st, cp, sp;
  CosSinDeg(theta_deg, &ct, &st);
  CosSinDeg(phi_deg, &cp, &sp);
  return {st * cp, st * sp, ct};
}

}  // namespace relief::stimuli
