#include "viewer.h"

#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "command.h"
#include "relief/base/format.h"
#include "relief/stimuli/builtin_meshes.h"
#include "relief/stimuli/image_io.h"
#include "relief/stimuli/mesh.h"
#include "relief/stimuli/statistics.h"
#include "relief/stimuli_gl/context.h"
#include "relief/stimuli_gl/timer.h"
#include "util.h"
#include "window.h"

namespace relief::app {

const char* ViewerKeyHelp() {
  return "  left drag         rotate the object\n"
         "  right drag        move the light (shift + left drag too)\n"
         "  scroll            s up or down\n"
         "  1 2 3 4 5         plane, cylinder, sphere, torus, mesh\n"
         "  M / shift+M       next mode on the left / on the right\n"
         "  [ ]               s down / up by 0.01 (with shift 0.05)\n"
         "  up / down         light angle theta -5 / +5 degrees\n"
         "  left / right      light azimuth phi -15 / +15 degrees\n"
         "  W S A D           rotate about x / about y by 5 degrees\n"
         "  F                 texel filter: mipmap / nearest\n"
         "  space             turn the object continuously\n"
         "  R                 reset the view\n"
         "  U or tab          hide / show the panel\n"
         "  V                 vsync on / off\n"
         "  P or F12          screenshot (PNG, each view, the commands)\n"
         "  H or F1           this help\n"
         "  Esc or Q          quit\n";
}

namespace {

namespace gl = stimuli::gl;
using stimuli::Mode;
using stimuli::ObjectKind;

constexpr ObjectKind kObjects[] = {ObjectKind::kPlane, ObjectKind::kCylinder,
                                   ObjectKind::kSphere, ObjectKind::kTorus,
                                   ObjectKind::kMesh};
const char* const kObjectNames[] = {"plane", "cylinder", "sphere", "torus",
                                    "mesh"};
const char* const kMappingNames[] = {"orthographic", "uv"};
const char* const kCameraNames[] = {"orthographic", "perspective"};
const char* const kFilterNames[] = {"nearest", "mipmap"};

// A combo box's choices: stimuli's values, labelled by stimuli's name
// functions (the one vocabulary of modes, profiles and fiducials); the UI
// state keeps the index.
template <typename T, size_t N>
class Choices {
 public:
  template <typename NameOf>
  Choices(const T (&values)[N], NameOf name_of) {
    for (size_t i = 0; i < N; ++i) {
      values_[i] = values[i];
      names_[i] = std::string(name_of(values[i]));
      labels_[i] = names_[i].c_str();
    }
  }
  Choices(const Choices&) = delete;  // labels_ point into names_
  Choices& operator=(const Choices&) = delete;

  int count() const { return static_cast<int>(N); }
  const char* const* labels() const { return labels_.data(); }
  const char* label(int i) const { return labels_[Clamp(i)]; }
  T value(int i) const { return values_[Clamp(i)]; }
  /// The index of `v`, or `fallback` if it is not a choice.
  int index(T v, int fallback) const {
    for (size_t i = 0; i < N; ++i) {
      if (values_[i] == v) return static_cast<int>(i);
    }
    return fallback;
  }

 private:
  static size_t Clamp(int i) {
    return static_cast<size_t>(std::clamp(i, 0, static_cast<int>(N) - 1));
  }
  std::array<T, N> values_{};
  std::array<std::string, N> names_;
  std::array<const char*, N> labels_{};
};

const Choices<Mode, 4>& ModeChoices() {
  static const auto* choices =
      new Choices<Mode, 4>(stimuli::kShadingModes, stimuli::ModeName);
  return *choices;
}

const Choices<stimuli::Profile, 2>& ProfileChoices() {
  static constexpr stimuli::Profile kProfiles[] = {stimuli::Profile::kPaper,
                                                   stimuli::Profile::kSmooth};
  static const auto* choices =
      new Choices<stimuli::Profile, 2>(kProfiles, stimuli::ProfileName);
  return *choices;
}

using FiducialKind = stimuli::Fiducial::Kind;
const Choices<FiducialKind, 3>& FiducialChoices() {
  static constexpr FiducialKind kKinds[] = {
      FiducialKind::kMedian, FiducialKind::kMean, FiducialKind::kValue};
  static const auto* choices =
      new Choices<FiducialKind, 3>(kKinds, [](FiducialKind kind) {
        return kind == FiducialKind::kValue
                   ? std::string("value")
                   : stimuli::FiducialName(stimuli::Fiducial{kind, 0});
      });
  return *choices;
}

// Everything the user can change; a change makes the statistics stale.
struct ViewState {
  int object = 2;
  double rotate_x = 0, rotate_y = 0;
  double theta = 40, phi = 0;
  int left_mode = 1, right_mode = 3;
  double s = 0.09;
  int profile = 0;
  int fiducial = 0;
  double fiducial_value = 0.5;
  double roughness = stimuli::kDefaultRoughness;
  int mapping = 0;
  int camera = 0;
  double fov = 30;
  double texture_scale = 1;
  double background = 0.5;
  int filter = 1;
  bool operator==(const ViewState&) const = default;
};

// Statistics of one view's object pixels (docs/STIMULI.md "Statistics").
struct ViewStats {
  bool valid = false;
  stimuli::ImageStatistics stats;
  std::array<float, 64> histogram{};
};

// The shortest text that reads back as `v`.
std::string Num(double v) { return FormatShortest(v); }

// Drains glGetError; false and `error` when an error was pending.
bool CheckGl(std::string* error) {
  GLenum code = glGetError();
  if (code == GL_NO_ERROR) return true;
  char buf[64];
  std::snprintf(buf, sizeof buf, "OpenGL error 0x%04x while drawing the window",
                code);
  while (glGetError() != GL_NO_ERROR) {
  }
  *error = buf;
  return false;
}

class Viewer {
 public:
  explicit Viewer(const ViewerOptions& options) : options_(options) {}
  ~Viewer() { Shutdown(); }
  Viewer(const Viewer&) = delete;
  Viewer& operator=(const Viewer&) = delete;

  int Run();

 private:
  struct Rect {
    int x = 0, y = 0, w = 0, h = 0;  // framebuffer pixels, y down
    bool Contains(double px, double py) const {
      return px >= x && py >= y && px < x + w && py < y + h;
    }
  };

  void Open();
  void Shutdown();
  void ResetState();
  void Layout(int fb_w, int fb_h);
  stimuli::RenderOptions OptionsFor(int side) const;
  gl::GlRenderOptions GlOptions() const;
  void DrawViews();
  void UpdateStatistics(bool force);
  void DrawPanel();
  void DrawHelp();
  void DrawStats();
  void DrawLabels();
  void TakeScreenshot(int fb_w, int fb_h);
  std::string CpuCommand(int side, const std::string& out) const;
  bool LoadTexture(const std::string& source);
  void SetLightFromCursor(double x, double y);

  static Viewer* From(GLFWwindow* w) {
    return static_cast<Viewer*>(glfwGetWindowUserPointer(w));
  }
  static void OnKey(GLFWwindow* w, int key, int scancode, int action, int mods);
  static void OnMouseButton(GLFWwindow* w, int button, int action, int mods);
  static void OnCursor(GLFWwindow* w, double x, double y);
  static void OnScroll(GLFWwindow* w, double dx, double dy);

  ViewerOptions options_;
  // The window first: the GL objects below are destroyed before it.
  std::unique_ptr<Window> window_;
  std::unique_ptr<gl::GlRenderer> renderer_;
  std::unique_ptr<gl::GlTarget> targets_[2];
  std::unique_ptr<gl::GpuTimer> timer_;
  std::shared_ptr<const stimuli::Mesh> mesh_;
  std::string mesh_name_;

  ViewState state_;
  ViewState stats_state_;
  bool stats_stale_ = true;
  double stats_time_ = -1;
  ViewStats stats_[2];
  stimuli::TexturePtr texture_;
  std::string texture_source_;
  char texture_input_[512] = {};
  std::string message_;

  Rect views_[2];
  int panel_width_ = 0;
  int stats_height_ = 0;
  bool show_panel_ = true;
  bool show_help_ = false;
  bool auto_rotate_ = false;
  bool vsync_ = true;
  bool screenshot_requested_ = false;
  std::string last_screenshot_;
  std::string gl_renderer_;

  // Dragging: 0 none, 1 rotate, 2 light.
  int drag_ = 0;
  int drag_view_ = 0;
  double drag_x_ = 0, drag_y_ = 0;
  double cursor_scale_ = 1;  // framebuffer pixels per screen coordinate

  // Timing.
  double last_frame_ = 0;
  double frame_ms_ = 0;
  double gpu_ms_ = -1;
  int64_t frames_ = 0;
};

void Viewer::ResetState() {
  const stimuli::RenderOptions& o = options_.start;
  ViewState s;
  for (int i = 0; i < 5; ++i) {
    if (kObjects[i] == o.scene.object) s.object = i;
  }
  s.rotate_x = o.scene.rotate_x_deg;
  s.rotate_y = o.scene.rotate_y_deg;
  s.theta = o.scene.theta_deg;
  s.phi = o.scene.phi_deg;
  s.left_mode = ModeChoices().index(options_.left_mode, 1);
  s.right_mode = ModeChoices().index(options_.right_mode, 1);
  s.s = o.shading.s;
  s.profile = ProfileChoices().index(o.shading.profile, 0);
  s.fiducial = FiducialChoices().index(o.shading.fiducial.kind, 0);
  s.fiducial_value = o.shading.fiducial.value;
  s.roughness = o.shading.roughness;
  s.mapping = o.scene.mapping == stimuli::Mapping::kUv;
  s.camera = o.scene.camera == stimuli::CameraKind::kPerspective;
  s.fov = o.scene.fov_deg;
  s.texture_scale = o.scene.texture_scale;
  s.background = o.scene.background;
  s.filter = options_.filter == gl::Filter::kMipmap;
  state_ = s;
}

void Viewer::Open() {
  WindowOptions wo;
  wo.title = "relief view";
  wo.width = options_.window_width;
  wo.height = options_.window_height;
  wo.resizable = true;
  wo.swap_interval = vsync_ ? 1 : 0;
  Result<std::unique_ptr<Window>> opened = Window::Open(wo);
  if (!opened.ok()) throw UsageError(opened.status().message());
  window_ = std::move(*opened);
  GLFWwindow* w = window_->handle();
  glfwSetWindowUserPointer(w, this);
  std::string why;
  renderer_ = gl::GlRenderer::Create(&why);
  if (!renderer_) throw UsageError("no OpenGL 3.3 context: " + why);
  timer_ = gl::GpuTimer::Create(4, &why);  // optional: no GPU times without
  gl_renderer_ = reinterpret_cast<const char*>(glGetString(GL_RENDERER));

  // Ours first: the ImGui backend calls the callbacks it replaces.
  glfwSetKeyCallback(w, OnKey);
  glfwSetMouseButtonCallback(w, OnMouseButton);
  glfwSetCursorPosCallback(w, OnCursor);
  glfwSetScrollCallback(w, OnScroll);
  if (const Status s = window_->InitImGui(); !s.ok()) {
    throw std::runtime_error(s.message());
  }
}

// GL objects before their context, the window last.
void Viewer::Shutdown() {
  timer_.reset();
  targets_[0].reset();
  targets_[1].reset();
  renderer_.reset();
  window_.reset();
}

void Viewer::Layout(int fb_w, int fb_h) {
  panel_width_ = show_panel_ ? std::min(400, fb_w / 3) : 0;
  stats_height_ = show_panel_ ? std::min(160, fb_h / 4) : 0;
  const int margin = 8;
  const int avail_w = fb_w - panel_width_ - 3 * margin;
  // Room for the labels above the views and the statistics below.
  const int avail_h = fb_h - 2 * margin - 24 - stats_height_;
  const int side = std::max(16, std::min(avail_w / 2, avail_h));
  const int top = margin + 24 + std::max(0, (avail_h - side) / 2);
  const int left =
      panel_width_ + margin + std::max(0, (avail_w - 2 * side) / 2);
  views_[0] = {left, top, side, side};
  views_[1] = {left + side + margin, top, side, side};
}

stimuli::RenderOptions Viewer::OptionsFor(int side) const {
  const ViewState& s = state_;
  stimuli::RenderOptions o = options_.start;
  stimuli::SceneOptions& sc = o.scene;
  sc.object = kObjects[s.object];
  sc.mesh_path = mesh_name_;
  sc.width = views_[side].w;
  sc.height = views_[side].h;
  sc.rotate_x_deg = s.rotate_x;
  sc.rotate_y_deg = s.rotate_y;
  sc.theta_deg = std::clamp(s.theta, 0.0, 180.0);
  sc.phi_deg = s.phi;
  sc.mapping =
      s.mapping ? stimuli::Mapping::kUv : stimuli::Mapping::kOrthographic;
  sc.camera = s.camera ? stimuli::CameraKind::kPerspective
                       : stimuli::CameraKind::kOrthographic;
  sc.fov_deg = s.fov;
  sc.texture_scale = s.texture_scale;
  sc.background = s.background;
  sc.supersample = 1;
  o.shading.mode = ModeChoices().value(side == 0 ? s.left_mode : s.right_mode);
  o.shading.s = std::clamp(s.s, 0.0, 1.0);
  o.shading.profile = ProfileChoices().value(s.profile);
  o.shading.fiducial.kind = FiducialChoices().value(s.fiducial);
  o.shading.fiducial.value = s.fiducial_value;
  o.shading.roughness = s.roughness;
  return o;
}

gl::GlRenderOptions Viewer::GlOptions() const {
  gl::GlRenderOptions g;
  g.filter = state_.filter ? gl::Filter::kMipmap : gl::Filter::kNearest;
  g.mesh = mesh_;
  return g;
}

void Viewer::DrawViews() {
  std::string why;
  for (int side = 0; side < 2; ++side) {
    const Rect& r = views_[side];
    if (!targets_[side] || targets_[side]->width() != r.w ||
        targets_[side]->height() != r.h) {
      targets_[side].reset();
      targets_[side] =
          gl::GlTarget::Create(r.w, r.h, gl::TargetFormat::kFloat32, &why);
      if (!targets_[side]) throw std::runtime_error(why);
      stats_stale_ = true;
    }
  }
  if (timer_) timer_->Begin();
  for (int side = 0; side < 2; ++side) {
    if (!renderer_->Draw(texture_, OptionsFor(side), GlOptions(),
                         targets_[side].get(), &why)) {
      if (timer_) timer_->End();
      throw std::runtime_error(why);
    }
  }
  if (timer_) {
    timer_->End();
    if (const auto t = timer_->Poll()) gpu_ms_ = *t * 1e3;
  }
}

void Viewer::UpdateStatistics(bool force) {
  const double now = glfwGetTime();
  if (!(state_ == stats_state_)) stats_stale_ = true;
  if (!stats_stale_ && !force) return;
  // While the view changes, at most four times a second.
  if (!force && stats_time_ >= 0 && now - stats_time_ < 0.25) return;
  std::vector<float> rgba;
  std::string why;
  for (int side = 0; side < 2; ++side) {
    if (!targets_[side] || !targets_[side]->ReadRgba(&rgba, &why)) continue;
    const size_t n = rgba.size() / 4;
    std::vector<float> gray(n);
    std::vector<uint8_t> mask(n);
    for (size_t i = 0; i < n; ++i) {
      const float* p = &rgba[4 * i];
      gray[i] = texture_->is_color() ? float(stimuli::Luma709(p[0], p[1], p[2]))
                                     : p[0];
      mask[i] = p[3] > 0.5f;
    }
    ViewStats& v = stats_[side];
    v.stats = stimuli::ComputeStatistics(gray, mask, {});
    v.valid = v.stats.pixels > 0;
    // 64 bins scaled to the tallest but the darkest, which (attached
    // shadow) would flatten the rest; it is clipped at the top.
    int64_t peak = 1;
    std::array<int64_t, 64> bins{};
    for (int k = 0; k < 256; ++k) bins[k / 4] += v.stats.histogram[k];
    for (int k = 1; k < 64; ++k) peak = std::max(peak, bins[k]);
    for (int k = 0; k < 64; ++k) {
      v.histogram[k] = std::min(1.0f, float(bins[k]) / peak);
    }
  }
  stats_state_ = state_;
  stats_stale_ = false;
  stats_time_ = now;
}

bool Viewer::LoadTexture(const std::string& source) {
  std::string why;
  stimuli::TextureLoadOptions load;
  load.decode_srgb = false;
  stimuli::TexturePtr t = stimuli::LoadTexture(source, load, &why);
  if (!t) {
    message_ = why;
    return false;
  }
  texture_ = t;
  texture_source_ = source;
  message_.clear();
  stats_stale_ = true;
  return true;
}

std::string Viewer::CpuCommand(int side, const std::string& out) const {
  const stimuli::RenderOptions o = OptionsFor(side);
  const stimuli::SceneOptions& sc = o.scene;
  std::string object = sc.object == ObjectKind::kMesh
                           ? mesh_name_
                           : std::string(stimuli::ObjectName(sc.object));
  std::string cmd =
      "relief render --texture '" + texture_source_ + "' --object '" + object +
      "' --mode " + std::string(stimuli::ModeName(o.shading.mode)) + " --s " +
      Num(o.shading.s) + " --theta " + Num(sc.theta_deg) + " --phi " +
      Num(sc.phi_deg) + " --size " + std::to_string(sc.width) + "x" +
      std::to_string(sc.height) + " --rotate " + Num(sc.rotate_x_deg) + "," +
      Num(sc.rotate_y_deg) + " --fiducial " +
      stimuli::FiducialName(o.shading.fiducial) + " --profile " +
      std::string(stimuli::ProfileName(o.shading.profile)) + " --roughness " +
      Num(o.shading.roughness) + " --camera " + kCameraNames[state_.camera] +
      " --fov " + Num(sc.fov_deg) + " --mapping " +
      kMappingNames[state_.mapping] + " --texture-scale " +
      Num(sc.texture_scale) + " --background " + Num(sc.background);
  if (sc.offset_x != 0 || sc.offset_y != 0) {
    cmd += " --offset " + Num(sc.offset_x) + "," + Num(sc.offset_y);
  }
  return cmd + " --out '" + out + "'";
}

void Viewer::TakeScreenshot(int fb_w, int fb_h) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(options_.screenshot_dir, ec);
  std::string base;
  for (int i = 1; i < 100000; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "relief-view-%04d", i);
    base = (fs::path(options_.screenshot_dir) / name).string();
    if (!fs::exists(base + ".png", ec)) break;
  }
  std::string why;
  // The window as shown (default framebuffer, back buffer before the swap).
  std::vector<uint8_t> rgb(size_t(fb_w) * fb_h * 3);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  glReadBuffer(GL_BACK);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, fb_w, fb_h, GL_RGB, GL_UNSIGNED_BYTE, rgb.data());
  std::vector<float> pixels(rgb.size());
  for (int y = 0; y < fb_h; ++y) {
    const uint8_t* src = &rgb[size_t(fb_h - 1 - y) * fb_w * 3];
    float* dst = &pixels[size_t(y) * fb_w * 3];
    for (int i = 0; i < fb_w * 3; ++i) dst[i] = src[i] / 255.0f;
  }
  if (!stimuli::WriteImage(base + ".png", fb_w, fb_h, 3, pixels.data(),
                           stimuli::SampleFormat::kUInt8, &why)) {
    message_ = why;
    return;
  }
  // Each view exactly as rendered, in the texture's sample format, as
  // `relief render --backend gl` would write it.
  std::string text =
      "# relief view screenshot " + base +
      ".png\n# GL renderer: " + gl_renderer_ +
      "\n# texel filter: " + kFilterNames[state_.filter] +
      (state_.filter ? " (the CPU renderer takes the nearest texel: the two "
                       "agree wherever no pixel covers more than one texel)"
                     : " (as the CPU renderer)") +
      "\n# The same views on the CPU:\n";
  if (kObjects[state_.object] == ObjectKind::kMesh &&
      options_.mesh_path.empty()) {
    // The built-in knot as a file, so that the commands below can read it.
    if (stimuli::WriteObjMesh(*mesh_, base + "-knot.obj", &why)) {
      text += "# (the built-in knot written to " + base + "-knot.obj)\n";
    }
  }
  std::vector<float> rgba;
  const int nch = texture_->is_color() ? 3 : 1;
  for (int side = 0; side < 2; ++side) {
    const char* which = side == 0 ? "-left" : "-right";
    if (!targets_[side]->ReadRgba(&rgba, &why)) continue;
    const int w = targets_[side]->width(), h = targets_[side]->height();
    std::vector<float> view(size_t(w) * h * nch);
    for (size_t i = 0; i < size_t(w) * h; ++i) {
      for (int c = 0; c < nch; ++c) view[i * nch + c] = rgba[4 * i + c];
    }
    const std::string path = base + which + ".png";
    stimuli::WriteImage(path, w, h, nch, view.data(), texture_->format(), &why);
    std::string cmd = CpuCommand(side, base + which + "-cpu.png");
    if (kObjects[state_.object] == ObjectKind::kMesh &&
        options_.mesh_path.empty()) {
      const std::string from = "'" + mesh_name_ + "'";
      cmd.replace(cmd.find(from), from.size(), "'" + base + "-knot.obj'");
    }
    text += cmd + "\n";
  }
  try {
    WriteFileAtomic(base + ".txt", text);
  } catch (const UsageError& e) {
    message_ = e.what();
  }
  last_screenshot_ = base + ".png";
  std::printf("relief view: wrote %s (and %s-left.png, %s-right.png, %s.txt)\n",
              last_screenshot_.c_str(), base.c_str(), base.c_str(),
              base.c_str());
  std::fflush(stdout);
}

void Viewer::SetLightFromCursor(double x, double y) {
  const Rect& r = views_[drag_view_];
  const double half = 0.5 * r.w;
  const double dx = (x - (r.x + half)) / half;
  const double dy = ((r.y + half) - y) / half;
  state_.theta = std::clamp(90.0 * std::hypot(dx, dy), 0.0, 180.0);
  if (dx != 0 || dy != 0) state_.phi = std::atan2(dy, dx) * 180.0 / M_PI;
}

void Viewer::OnKey(GLFWwindow* w, int key, int /*scancode*/, int action,
                   int mods) {
  Viewer* v = From(w);
  if (v == nullptr || action == GLFW_RELEASE) return;
  if (ImGui::GetCurrentContext() && ImGui::GetIO().WantCaptureKeyboard) return;
  ViewState& s = v->state_;
  const bool shift = (mods & GLFW_MOD_SHIFT) != 0;
  switch (key) {
    case GLFW_KEY_ESCAPE:
    case GLFW_KEY_Q:
      glfwSetWindowShouldClose(w, GLFW_TRUE);
      break;
    case GLFW_KEY_H:
    case GLFW_KEY_F1:
      v->show_help_ = !v->show_help_;
      break;
    case GLFW_KEY_P:
    case GLFW_KEY_F12:
      v->screenshot_requested_ = true;
      break;
    case GLFW_KEY_1:
    case GLFW_KEY_2:
    case GLFW_KEY_3:
    case GLFW_KEY_4:
    case GLFW_KEY_5:
      s.object = key - GLFW_KEY_1;
      break;
    case GLFW_KEY_M:
      if (shift) {
        s.right_mode = (s.right_mode + 1) % ModeChoices().count();
      } else {
        s.left_mode = (s.left_mode + 1) % ModeChoices().count();
      }
      break;
    case GLFW_KEY_LEFT_BRACKET:
    case GLFW_KEY_RIGHT_BRACKET: {
      // Steps of 0.01 land on hundredths (0.11, not 0.10999999999999999).
      const double step =
          (shift ? 5 : 1) * (key == GLFW_KEY_LEFT_BRACKET ? -1 : 1);
      s.s = std::clamp(std::round(s.s * 100 + step) / 100, 0.0, 1.0);
      break;
    }
    case GLFW_KEY_UP:
      s.theta = std::max(0.0, s.theta - 5);
      break;
    case GLFW_KEY_DOWN:
      s.theta = std::min(180.0, s.theta + 5);
      break;
    case GLFW_KEY_LEFT:
      s.phi -= 15;
      break;
    case GLFW_KEY_RIGHT:
      s.phi += 15;
      break;
    case GLFW_KEY_W:
      s.rotate_x -= 5;
      break;
    case GLFW_KEY_S:
      s.rotate_x += 5;
      break;
    case GLFW_KEY_A:
      s.rotate_y -= 5;
      break;
    case GLFW_KEY_D:
      s.rotate_y += 5;
      break;
    case GLFW_KEY_F:
      s.filter = 1 - s.filter;
      break;
    case GLFW_KEY_SPACE:
      v->auto_rotate_ = !v->auto_rotate_;
      break;
    case GLFW_KEY_R:
      v->ResetState();
      v->auto_rotate_ = false;
      break;
    case GLFW_KEY_U:
    case GLFW_KEY_TAB:
      v->show_panel_ = !v->show_panel_;
      break;
    case GLFW_KEY_V:
      v->vsync_ = !v->vsync_;
      glfwSwapInterval(v->vsync_ ? 1 : 0);
      break;
    default:
      break;
  }
  s.phi = std::remainder(s.phi, 360.0);
}

void Viewer::OnMouseButton(GLFWwindow* w, int button, int action, int mods) {
  Viewer* v = From(w);
  if (v == nullptr) return;
  if (action == GLFW_RELEASE) {
    v->drag_ = 0;
    return;
  }
  if (ImGui::GetCurrentContext() && ImGui::GetIO().WantCaptureMouse) return;
  double x, y;
  glfwGetCursorPos(w, &x, &y);
  x *= v->cursor_scale_;
  y *= v->cursor_scale_;
  for (int side = 0; side < 2; ++side) {
    if (!v->views_[side].Contains(x, y)) continue;
    v->drag_view_ = side;
    v->drag_x_ = x;
    v->drag_y_ = y;
    const bool light =
        button == GLFW_MOUSE_BUTTON_RIGHT ||
        (button == GLFW_MOUSE_BUTTON_LEFT && (mods & GLFW_MOD_SHIFT) != 0);
    if (light) {
      v->drag_ = 2;
      v->SetLightFromCursor(x, y);
    } else if (button == GLFW_MOUSE_BUTTON_LEFT) {
      v->drag_ = 1;
    }
  }
}

void Viewer::OnCursor(GLFWwindow* w, double x, double y) {
  Viewer* v = From(w);
  if (v == nullptr || v->drag_ == 0) return;
  x *= v->cursor_scale_;
  y *= v->cursor_scale_;
  if (v->drag_ == 1) {
    const double degrees_per_pixel = 180.0 / std::max(64, v->views_[0].w);
    v->state_.rotate_y += (x - v->drag_x_) * degrees_per_pixel;
    v->state_.rotate_x += (y - v->drag_y_) * degrees_per_pixel;
    v->state_.rotate_x = std::remainder(v->state_.rotate_x, 360.0);
    v->state_.rotate_y = std::remainder(v->state_.rotate_y, 360.0);
  } else {
    v->SetLightFromCursor(x, y);
  }
  v->drag_x_ = x;
  v->drag_y_ = y;
}

void Viewer::OnScroll(GLFWwindow* w, double /*dx*/, double dy) {
  Viewer* v = From(w);
  if (v == nullptr) return;
  if (ImGui::GetCurrentContext() && ImGui::GetIO().WantCaptureMouse) return;
  v->state_.s = std::clamp(std::round(v->state_.s * 100 + dy) / 100, 0.0, 1.0);
}

// One float slider bound to a double.
bool SliderDouble(const char* label, double* v, float lo, float hi,
                  const char* format, ImGuiSliderFlags flags = 0) {
  float f = float(*v);
  if (!ImGui::SliderFloat(label, &f, lo, hi, format, flags)) return false;
  *v = f;
  return true;
}

void Viewer::DrawPanel() {
  if (!show_panel_) return;
  const ImGuiIO& io = ImGui::GetIO();
  const float scale = float(1.0 / cursor_scale_);
  ImGui::SetNextWindowPos(ImVec2(0, 0));
  ImGui::SetNextWindowSize(ImVec2(panel_width_ * scale, io.DisplaySize.y));
  ImGui::Begin("relief view", nullptr,
               ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                   ImGuiWindowFlags_NoCollapse);
  ViewState& s = state_;
  ImGui::Text("%.1f fps, frame %.2f ms",
              frame_ms_ > 0 ? 1000.0 / frame_ms_ : 0.0, frame_ms_);
  if (gpu_ms_ >= 0) {
    ImGui::Text("GPU: both views %.3f ms", gpu_ms_);
  } else {
    ImGui::TextUnformatted("GPU: no timer queries");
  }
  ImGui::TextWrapped("%s", gl_renderer_.c_str());
  if (ImGui::Checkbox("vsync", &vsync_)) glfwSwapInterval(vsync_ ? 1 : 0);
  ImGui::SameLine();
  if (ImGui::Button("screenshot (P)")) screenshot_requested_ = true;
  ImGui::SameLine();
  if (ImGui::Button("help (H)")) show_help_ = !show_help_;

  if (ImGui::CollapsingHeader("Object and texture",
                              ImGuiTreeNodeFlags_DefaultOpen)) {
    ImGui::Combo("object", &s.object, kObjectNames, 5);
    if (kObjects[s.object] == ObjectKind::kMesh) {
      ImGui::TextWrapped("mesh: %s", mesh_name_.c_str());
    }
    ImGui::TextWrapped("texture: %s (%dx%d%s)", texture_source_.c_str(),
                       texture_->width(), texture_->height(),
                       texture_->is_color() ? ", colour" : "");
    const std::vector<std::string> builtins = stimuli::BuiltinTextureNames();
    for (const std::string& name : builtins) {
      if (ImGui::Button(name.c_str())) LoadTexture("builtin:" + name);
      ImGui::SameLine();
    }
    ImGui::NewLine();
    ImGui::InputText("##path", texture_input_, sizeof texture_input_);
    ImGui::SameLine();
    if (ImGui::Button("load")) LoadTexture(texture_input_);
    if (!message_.empty()) {
      ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", message_.c_str());
    }
  }
  if (ImGui::CollapsingHeader("Shading", ImGuiTreeNodeFlags_DefaultOpen)) {
    const auto& modes = ModeChoices();
    ImGui::Combo("left mode", &s.left_mode, modes.labels(), modes.count());
    ImGui::Combo("right mode", &s.right_mode, modes.labels(), modes.count());
    SliderDouble("s", &s.s, 0.0f, 1.0f, "%.3f");
    ImGui::Combo("profile", &s.profile, ProfileChoices().labels(),
                 ProfileChoices().count());
    const auto& fiducials = FiducialChoices();
    ImGui::Combo("fiducial", &s.fiducial, fiducials.labels(),
                 fiducials.count());
    if (fiducials.value(s.fiducial) == FiducialKind::kValue) {
      SliderDouble("m", &s.fiducial_value, 0, 1, "%.3f");
    }
    SliderDouble("roughness", &s.roughness, 0.01f, 10.0f, "%.3f",
                 ImGuiSliderFlags_Logarithmic);
    ImGui::Combo("texels", &s.filter, kFilterNames, 2);
  }
  if (ImGui::CollapsingHeader("Light and view",
                              ImGuiTreeNodeFlags_DefaultOpen)) {
    SliderDouble("theta", &s.theta, 0, 180, "%.1f deg");
    SliderDouble("phi", &s.phi, -180, 180, "%.1f deg");
    ImGui::TextDisabled("right drag on a view moves the light");
    SliderDouble("rotate x", &s.rotate_x, -180, 180, "%.1f deg");
    SliderDouble("rotate y", &s.rotate_y, -180, 180, "%.1f deg");
    ImGui::Checkbox("turn (space)", &auto_rotate_);
    ImGui::Combo("mapping", &s.mapping, kMappingNames, 2);
    ImGui::Combo("camera", &s.camera, kCameraNames, 2);
    if (s.camera == 1) SliderDouble("fov", &s.fov, 5, 120, "%.0f deg");
    SliderDouble("texture scale", &s.texture_scale, 0.05f, 20.0f, "%.3f",
                 ImGuiSliderFlags_Logarithmic);
    SliderDouble("background", &s.background, 0, 1, "%.3f");
    if (ImGui::Button("reset (R)")) ResetState();
  }
  {
    const double m =
        stimuli::ResolveFiducial(*texture_, OptionsFor(1).shading.fiducial);
    ImGui::Text("texture fiducial m = %.4f", m);
  }
  if (!last_screenshot_.empty()) {
    ImGui::TextWrapped("last screenshot: %s", last_screenshot_.c_str());
  }
  ImGui::End();
}

// Under each view: the image statistics (docs/STIMULI.md "Statistics") of
// its object pixels and their
// histogram.
void Viewer::DrawStats() {
  if (!show_panel_) return;
  const float scale = float(1.0 / cursor_scale_);
  for (int side = 0; side < 2; ++side) {
    const Rect& r = views_[side];
    ImGui::SetNextWindowPos(ImVec2(r.x * scale, (r.y + r.h + 6) * scale));
    ImGui::SetNextWindowSize(ImVec2(r.w * scale, (stats_height_ - 10) * scale));
    ImGui::Begin(side == 0 ? "##stats-left" : "##stats-right", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove |
                     ImGuiWindowFlags_NoSavedSettings);
    const ViewStats& v = stats_[side];
    const stimuli::ImageStatistics& st = v.stats;
    auto f = [](const std::optional<double>& x) {
      char buf[32];
      if (x) {
        std::snprintf(buf, sizeof buf, "%.4f", *x);
      } else {
        std::snprintf(buf, sizeof buf, "n/a");
      }
      return std::string(buf);
    };
    ImGui::Text(
        "%s: p5 %s  p50 %s  p95 %s  contrast %s",
        ModeChoices().label(side == 0 ? state_.left_mode : state_.right_mode),
        f(st.p5).c_str(), f(st.p50).c_str(), f(st.p95).c_str(),
        f(st.contrast).c_str());
    ImGui::Text("mean %s  sd %s  blackshot %s  bimodality %s  (%lld px)",
                f(st.mean).c_str(), f(st.sd).c_str(), f(st.blackshot).c_str(),
                f(st.bimodality).c_str(), static_cast<long long>(st.pixels));
    const ImVec2 avail = ImGui::GetContentRegionAvail();
    ImGui::PlotHistogram("##histogram", v.histogram.data(), 64, 0,
                         "gray levels of the object (first bin clipped)", 0.0f,
                         1.0f, ImVec2(avail.x, std::max(20.0f, avail.y)));
    ImGui::End();
  }
}

void Viewer::DrawHelp() {
  if (!show_help_) return;
  const ImGuiIO& io = ImGui::GetIO();
  ImGui::SetNextWindowPos(
      ImVec2(io.DisplaySize.x * 0.5f, io.DisplaySize.y * 0.5f),
      ImGuiCond_Always, ImVec2(0.5f, 0.5f));
  ImGui::Begin("Keys", &show_help_,
               ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoCollapse);
  ImGui::TextUnformatted(ViewerKeyHelp());
  ImGui::End();
}

void Viewer::DrawLabels() {
  ImDrawList* list = ImGui::GetForegroundDrawList();
  const float scale = float(1.0 / cursor_scale_);
  for (int side = 0; side < 2; ++side) {
    const stimuli::RenderOptions o = OptionsFor(side);
    char label[160];
    if (o.shading.mode == Mode::k25D) {
      std::snprintf(label, sizeof label, "2.5d, s = %.3f (%s, m %s)",
                    o.shading.s, ProfileChoices().label(state_.profile),
                    FiducialChoices().label(state_.fiducial));
    } else {
      std::snprintf(label, sizeof label, "%s",
                    std::string(stimuli::ModeName(o.shading.mode)).c_str());
    }
    char light[96];
    std::snprintf(light, sizeof light, "   theta %.1f, phi %.1f",
                  o.scene.theta_deg, o.scene.phi_deg);
    list->AddText(ImVec2(views_[side].x * scale, (views_[side].y - 22) * scale),
                  IM_COL32(230, 230, 230, 255),
                  (std::string(label) + (side == 0 ? light : "")).c_str());
  }
}

int Viewer::Run() {
  ResetState();
  show_panel_ = options_.show_panel;
  vsync_ = options_.vsync;
  texture_ = options_.texture;
  texture_source_ = options_.texture_source;
  std::snprintf(texture_input_, sizeof texture_input_, "%s",
                texture_source_.c_str());
  std::string why;
  if (options_.mesh_path.empty()) {
    mesh_ = stimuli::BuiltinMesh("knot", &why);
    mesh_name_ = "builtin:knot";
  } else {
    mesh_ = stimuli::LoadObjMesh(options_.mesh_path, &why);
    mesh_name_ = options_.mesh_path;
  }
  if (!mesh_) throw UsageError(why);
  Open();
  std::printf(
      "relief view: %s; press H for the keys, P for a screenshot, "
      "Esc or Q to quit\n",
      gl_renderer_.c_str());
  std::fflush(stdout);
  last_frame_ = glfwGetTime();
  GLFWwindow* const w = window_->handle();
  while (!window_->ShouldClose()) {
    glfwPollEvents();
    int fb_w = 0, fb_h = 0, win_w = 0, win_h = 0;
    window_->FramebufferSize(&fb_w, &fb_h);
    glfwGetWindowSize(w, &win_w, &win_h);
    if (fb_w <= 0 || fb_h <= 0) {  // minimised
      glfwWaitEventsTimeout(0.1);
      continue;
    }
    cursor_scale_ = win_w > 0 ? double(fb_w) / win_w : 1.0;
    const double now = glfwGetTime();
    const double dt = now - last_frame_;
    last_frame_ = now;
    frame_ms_ = frames_ == 0 ? dt * 1e3 : 0.9 * frame_ms_ + 0.1 * dt * 1e3;
    ++frames_;
    if (auto_rotate_) {
      state_.rotate_y = std::remainder(state_.rotate_y + 30.0 * dt, 360.0);
    }

    Layout(fb_w, fb_h);
    DrawViews();
    UpdateStatistics(false);

    window_->NewImGuiFrame();
    DrawPanel();
    DrawStats();
    DrawHelp();
    DrawLabels();

    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glViewport(0, 0, fb_w, fb_h);
    glDisable(GL_SCISSOR_TEST);
    glClearColor(0.11f, 0.11f, 0.12f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    for (int side = 0; side < 2; ++side) {
      const Rect& r = views_[side];
      glBindFramebuffer(GL_READ_FRAMEBUFFER, targets_[side]->framebuffer());
      glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
      const int y0 = fb_h - (r.y + r.h);  // GL's window rows run upward
      glBlitFramebuffer(0, 0, r.w, r.h, r.x, y0, r.x + r.w, y0 + r.h,
                        GL_COLOR_BUFFER_BIT, GL_NEAREST);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    window_->RenderImGui();
    if (!CheckGl(&why)) throw std::runtime_error(why);
    if (screenshot_requested_) {
      screenshot_requested_ = false;
      TakeScreenshot(fb_w, fb_h);
    }
    glfwSwapBuffers(w);
  }
  Shutdown();
  return 0;
}

}  // namespace

int RunViewer(const ViewerOptions& options) {
  Viewer viewer(options);
  return viewer.Run();
}

}  // namespace relief::app
