// relief view: the interactive viewer of the paper's Figure 2. One object at
// a time (plane, cylinder, sphere, torus, a mesh), conventional shading on
// the left and 2.5D texture mapping on the right, both drawn by the GL
// renderer (relief/stimuli_gl/renderer.h) into offscreen targets and shown in a
// GLFW window with a Dear ImGui panel.
#ifndef RELIEF_APP_VIEWER_H_
#define RELIEF_APP_VIEWER_H_

#include <string>

#include "relief/stimuli/renderer.h"
#include "relief/stimuli/texture.h"
#include "relief/stimuli_gl/renderer.h"

namespace relief::app {

struct ViewerOptions {
  stimuli::TexturePtr texture;
  /// How the texture was named (builtin:NAME or a path), for the panel and
  /// the equivalent `relief render` commands.
  std::string texture_source;
  /// Scene and shading to start with; the scene's size is the views' and
  /// its mode is ignored (left_mode and right_mode are used).
  stimuli::RenderOptions start;
  stimuli::Mode left_mode = stimuli::Mode::kDiffuse;
  stimuli::Mode right_mode = stimuli::Mode::k25D;
  /// The mesh of the "mesh" object: an OBJ file, or empty for the built-in
  /// knot (relief/stimuli/builtin_meshes.h).
  std::string mesh_path;
  /// Window size in screen coordinates.
  int window_width = 1600;
  int window_height = 900;
  /// Where screenshots go (P or F12).
  std::string screenshot_dir = ".";
  bool vsync = true;
  stimuli::gl::Filter filter = stimuli::gl::Filter::kMipmap;
  bool show_panel = true;
};

/// The keys, one per line, for --help and the in-window help.
const char* ViewerKeyHelp();

/// Opens the window and runs until Esc or Q is pressed or the window is
/// closed; returns 0. Throws UsageError (exit 2) when no window or OpenGL
/// 3.3 context can be had or the mesh cannot be read, and
/// std::runtime_error for a GL failure.
int RunViewer(const ViewerOptions& options);

}  // namespace relief::app

#endif  // RELIEF_APP_VIEWER_H_
