// Scenes (docs/STIMULI.md "Scenes"): one object, a camera, a texture mapping
// and a collimated light.
//
// Right-handed coordinates, camera on +z looking toward -z, image x right
// and y up. The view spans y in [-1, 1] at z = 0 (x in [-aspect, aspect]),
// orthographic by default. Objects (object space, before rotation):
//   plane     z = 0, facing the camera, filling the view
//   cylinder  axis y, radius 0.8, y in [-0.9, 0.9], with caps
//   sphere    radius 0.9
//   torus     axis z, major radius 0.6, minor radius 0.3
//   mesh      an OBJ file, centred and scaled to fit a sphere of radius 0.9
// The light direction is l = (sin theta cos phi, sin theta sin phi,
// cos theta): theta from the view axis, phi the azimuth in the image plane
// (0 = light from the right, +x).
#ifndef RELIEF_STIMULI_SCENE_H_
#define RELIEF_STIMULI_SCENE_H_

#include <optional>
#include <string>
#include <string_view>

#include <glm/vec3.hpp>

namespace relief::stimuli {

enum class ObjectKind { kPlane, kCylinder, kSphere, kTorus, kMesh };
std::string_view ObjectName(ObjectKind kind);
/// "plane", "cylinder", "sphere", "torus", or a path ending in ".obj"
/// (mesh; the path goes to SceneOptions::mesh_path).
std::optional<ObjectKind> ParseObject(std::string_view name);

enum class CameraKind { kOrthographic, kPerspective };
std::optional<CameraKind> ParseCamera(std::string_view name);

/// How texels are found: an orthographic projection of the object along z
/// (object space; Figure 1) or the object's UVs (parametric for the
/// analytic objects, the file's for meshes).
enum class Mapping { kOrthographic, kUv };
std::optional<Mapping> ParseMapping(std::string_view name);

struct SceneOptions {
  ObjectKind object = ObjectKind::kPlane;
  /// OBJ file, for ObjectKind::kMesh.
  std::string mesh_path;
  /// Output size in pixels; 0 x 0 means the default: the texture's size
  /// for the plane (the plane contract), 512 x 512 otherwise.
  int width = 0;
  int height = 0;
  CameraKind camera = CameraKind::kOrthographic;
  /// Vertical field of view of the perspective camera, degrees, in (0, 170).
  double fov_deg = 30.0;
  Mapping mapping = Mapping::kOrthographic;
  /// The texture drawn this many times larger (> 0). At 1, an orthographic
  /// mapping spans the view's height with the texture's height once, so
  /// that a view of the texture's size shows one texel per pixel.
  double texture_scale = 1.0;
  /// Shift of the texture, in texels (x right, y down in file order).
  double offset_x = 0.0;
  double offset_y = 0.0;
  /// Object rotation about the world x axis, then about y, degrees.
  double rotate_x_deg = 0.0;
  double rotate_y_deg = 0.0;
  /// Gray level of pixels outside the object, in [0, 1].
  double background = 0.5;
  /// Light angle from the view axis, degrees in [0, 180], and azimuth.
  double theta_deg = 40.0;
  double phi_deg = 0.0;
  /// Samples per pixel along each axis (1 to 16); N > 1 averages N x N
  /// shaded samples per pixel (a plane at its texture's size stays exact).
  int supersample = 1;

  /// False with a one-line reason naming the value for anything out of
  /// range or non-finite.
  bool IsValid(std::string* why) const;

  /// True when the plane contract (docs/STIMULI.md "Scenes") applies: pixel (x,
  /// y) takes exactly texel (x, y) and theta equals theta_deg everywhere.
  bool IsPlaneContract() const;
};

/// The unit direction to the light for theta, phi in degrees.
glm::dvec3 LightDirection(double theta_deg, double phi_deg);

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_SCENE_H_
