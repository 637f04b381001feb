// relief view: the interactive viewer of Figure 2 (docs/GL.md "relief view").
#include <CLI/CLI.hpp>

#include <memory>

#include "command.h"
#include "relief/stimuli/mesh.h"
#include "render_flags.h"
#include "util.h"
#include "viewer.h"

namespace relief::app {

namespace {

struct ViewCommandFlags {
  RenderFlags render;  // the subset the viewer uses
  std::string object = "sphere";
  std::string mesh;
  std::string left = "diffuse";
  std::string right = "2.5d";
  std::string window = "1600x900";
  std::string filter = "mipmap";
  std::string screenshot_dir = ".";
  bool no_vsync = false;
  bool no_panel = false;
};

stimuli::Mode ParseModeFlag(const std::string& name, const std::string& flag) {
  const auto mode = stimuli::ParseMode(name);
  if (!mode || !stimuli::IsShadingModel(*mode)) {
    throw UsageError(flag + " '" + name +
                     "' is not warp, diffuse, blackshot or 2.5d");
  }
  return *mode;
}

int RunView(const ViewCommandFlags& f) {
  ViewerOptions o;
  RenderFlags render = f.render;
  // "mesh" is the viewer's mesh object (--mesh FILE, or the built-in knot);
  // an .obj file as --object is taken as --mesh.
  std::string mesh = f.mesh;
  if (f.object == "mesh") {
    render.object = "plane";
  } else if (stimuli::ParseObject(f.object) == stimuli::ObjectKind::kMesh) {
    if (mesh.empty()) mesh = f.object;
    render.object = "plane";
  } else {
    render.object = f.object;
  }
  o.start = ToRenderOptions(render);  // validates every shared flag
  if (f.object == "mesh" || !mesh.empty()) {
    if (f.object == "mesh" ||
        stimuli::ParseObject(f.object) == stimuli::ObjectKind::kMesh) {
      o.start.scene.object = stimuli::ObjectKind::kMesh;
    }
  }
  if (!mesh.empty()) {
    std::string why;
    if (!stimuli::LoadObjMesh(mesh, &why)) throw UsageError(why);
  }
  o.mesh_path = mesh;
  o.left_mode = ParseModeFlag(f.left, "--left");
  o.right_mode = ParseModeFlag(f.right, "--right");
  ParseSize(f.window, "--window", &o.window_width, &o.window_height);
  if (o.window_width < 320 || o.window_height < 240 || o.window_width > 16384 ||
      o.window_height > 16384) {
    throw UsageError("--window " + f.window +
                     " is not between 320x240 and 16384x16384");
  }
  const auto filter = stimuli::gl::ParseFilter(f.filter);
  if (!filter)
    throw UsageError("--filter '" + f.filter + "' is not nearest or mipmap");
  o.filter = *filter;
  o.screenshot_dir = f.screenshot_dir;
  o.vsync = !f.no_vsync;
  o.show_panel = !f.no_panel;
  o.texture = LoadFlagTexture(render);
  o.texture_source = render.texture;
  return RunViewer(o);
}

}  // namespace

Command AddViewCommand(CLI::App& parent) {
  auto f = std::make_shared<ViewCommandFlags>();
  CLI::App* app = parent.add_subcommand(
      "view",
      "The interactive viewer of Figure 2: an object (plane, cylinder, "
      "sphere, torus, a mesh) in conventional shading on the left and 2.5D "
      "texture mapping on the right, rendered on the GPU; mouse rotation, "
      "light, s, mode, fiducial, roughness, live statistics, fps.");
  RenderFlags& r = f->render;
  app->add_option("--texture", r.texture,
                  "texture: an image file (8/16-bit or float, gray or RGB) or "
                  "a built-in one: " +
                      stimuli::BuiltinTextureList())
      ->capture_default_str();
  app->add_option("--object", f->object,
                  "plane, cylinder, sphere, torus, mesh (--mesh, or the "
                  "built-in knot) or an OBJ file")
      ->capture_default_str();
  app->add_option("--mesh", f->mesh,
                  "OBJ file for the mesh object (default: a built-in knot)");
  app->add_option("--left", f->left, "mode of the left view")
      ->capture_default_str();
  app->add_option("--right", f->right, "mode of the right view")
      ->capture_default_str();
  app->add_option("--s", r.s, "2.5D magnitude s, in [0, 1]")
      ->capture_default_str();
  app->add_option("--theta", r.theta, "light angle from the view axis, degrees")
      ->capture_default_str();
  app->add_option("--phi", r.phi, "light azimuth, degrees (0 = from +x)")
      ->capture_default_str();
  app->add_option("--fiducial", r.fiducial, "median, mean or a value in [0, 1]")
      ->capture_default_str();
  app->add_option("--profile", r.profile, "paper or smooth")
      ->capture_default_str();
  app->add_option("--roughness", r.roughness,
                  "blackshot: Beckmann roughness alpha, in (0, 10]")
      ->capture_default_str();
  app->add_option("--rotate", r.rotate, "object rotation X,Y in degrees");
  app->add_option("--camera", r.camera, "orthographic or perspective")
      ->capture_default_str();
  app->add_option("--fov", r.fov, "perspective field of view, degrees")
      ->capture_default_str();
  app->add_option("--mapping", r.mapping, "orthographic or uv")
      ->capture_default_str();
  app->add_option("--texture-scale", r.texture_scale,
                  "draw the texture this many times larger (> 0)")
      ->capture_default_str();
  app->add_option("--background", r.background, "gray level outside objects")
      ->capture_default_str();
  app->add_option("--filter", f->filter,
                  "texels: mipmap (filtered where a pixel covers more than "
                  "one texel, exact elsewhere) or nearest (as the CPU)")
      ->capture_default_str();
  app->add_option("--window", f->window, "window size WxH")
      ->capture_default_str();
  app->add_option("--screenshot-dir", f->screenshot_dir,
                  "folder for screenshots (P or F12)")
      ->capture_default_str();
  app->add_flag("--no-vsync", f->no_vsync,
                "draw as fast as possible (fps and frame times)");
  app->add_flag("--no-panel", f->no_panel, "start with the panel hidden (U)");
  app->footer(std::string("Keys:\n") + ViewerKeyHelp() +
              "Screenshots: relief-view-NNNN.png (the window), -left.png and "
              "-right.png (each view as rendered) and .txt (the relief render "
              "commands of the same views).\nExit status: 0 after Esc, Q or "
              "closing the window; 2 without a display or OpenGL 3.3.");
  return {app, [f] { return RunView(*f); }};
}

}  // namespace relief::app
