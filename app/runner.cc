#include "runner.h"

#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "command.h"
#include "presentation.h"
#include "relief/protocols/stimulus_render.h"
#include "relief/stimuli_gl/context.h"
#include "relief/stimuli_gl/renderer.h"

namespace relief::app {

const char* RunnerKeyHelp() {
  return "  the protocol's response keys   answer a trial ([response] keys;\n"
         "                                 default left/right, 1/2 when\n"
         "                                 sequential)\n"
         "  any other key (space)          continue from the instructions,\n"
         "                                 a break or the end screen\n"
         "  Esc (the pause key)            pause: R resumes (an interrupted\n"
         "                                 trial is shown again), Q saves\n"
         "                                 and quits (resume with --resume)\n"
         "  closing the window             save and quit\n";
}

namespace {

namespace gl = stimuli::gl;
using protocols::Event;
using protocols::EventKind;
using protocols::Trial;

constexpr char kTitle[] = "relief run";

// How many swaps are timed at the start to measure the refresh rate.
constexpr int kRefreshSwaps = 40;

constexpr char kVertexShader[] = R"(#version 330 core
uniform vec4 u_rect;  // x, y (top-left, pixels from the top), w, h
uniform vec2 u_size;  // framebuffer size
void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1));
  vec2 p = u_rect.xy + corner * u_rect.zw;
  gl_Position = vec4(2.0 * p.x / u_size.x - 1.0, 1.0 - 2.0 * p.y / u_size.y,
                     0.0, 1.0);
}
)";

// The display transfer of app/presentation.h (DisplayTransfer::Map and
// Quantize), per channel.
constexpr char kFragmentShader[] = R"(#version 330 core
uniform int u_textured;      // 0: the constant u_value; 1: u_image
uniform float u_value;
uniform sampler2D u_image;   // R (gray) or RGB, rows top-down
uniform int u_gray;
uniform vec4 u_rect;
uniform vec2 u_size;
uniform int u_kind;          // 0 identity, 1 gamma, 2 calibration
uniform float u_gamma;
uniform int u_table_n;
uniform float u_table_d[256];  // digital values, 0..255
uniform float u_table_l[256];  // cd/m2
uniform int u_dither_bits;     // 0 off, 9..16
out vec4 colour;

float Map(float v) {
  v = clamp(v, 0.0, 1.0);
  if (u_kind == 1) return pow(v, 1.0 / u_gamma);
  if (u_kind == 2) {
    float lo = u_table_l[0], hi = u_table_l[u_table_n - 1];
    float want = lo + v * (hi - lo);
    int i = 1;
    while (i + 1 < u_table_n && u_table_l[i] < want) ++i;
    float f = clamp((want - u_table_l[i - 1]) / (u_table_l[i] - u_table_l[i - 1]),
                    0.0, 1.0);
    return (u_table_d[i - 1] + f * (u_table_d[i] - u_table_d[i - 1])) / 255.0;
  }
  return v;
}

float Bayer(ivec2 p) {
  int m[16] = int[16](0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5);
  return (float(m[(p.y & 3) * 4 + (p.x & 3)]) + 0.5) / 16.0;
}

float Quantize(float d, ivec2 p) {
  if (u_dither_bits == 0) return d;
  float levels = float((1 << u_dither_bits) - 1);
  float fine = floor(d * levels + 0.5) / levels;
  return clamp(floor(fine * 255.0 + Bayer(p)), 0.0, 255.0) / 255.0;
}

void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  // Window pixel (x, y from the top), as the CPU's Quantize sees it.
  ivec2 q = ivec2(p.x, int(u_size.y) - 1 - p.y);
  vec3 v = vec3(u_value);
  if (u_textured == 1) {
    ivec2 t = q - ivec2(u_rect.xy);
    vec4 s = texelFetch(u_image, t, 0);
    v = u_gray == 1 ? s.rrr : s.rgb;
  }
  colour = vec4(Quantize(Map(v.r), q), Quantize(Map(v.g), q),
                Quantize(Map(v.b), q), 1.0);
}
)";

// Drains glGetError; throws on a pending error.
void CheckGl(const char* what) {
  const GLenum code = glGetError();
  if (code == GL_NO_ERROR) return;
  while (glGetError() != GL_NO_ERROR) {
  }
  char buf[96];
  std::snprintf(buf, sizeof buf, "OpenGL error 0x%04x while %s", code, what);
  throw std::runtime_error(buf);
}

GLuint Compile(GLenum type, const char* source) {
  const GLuint shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    glGetShaderInfoLog(shader, sizeof log, nullptr, log);
    glDeleteShader(shader);
    throw std::runtime_error(std::string("runner shader: ") + log);
  }
  return shader;
}

// The window's GL renderer as a StimulusRenderer backend: the window's
// context is current on the one thread that renders (not owned).
class WindowBackend : public protocols::ImageBackend {
 public:
  explicit WindowBackend(gl::GlRenderer* renderer) : renderer_(renderer) {}
  bool Render(const stimuli::TexturePtr& texture,
              const stimuli::RenderOptions& options,
              stimuli::RenderResult* result, std::string* error) override {
    const gl::GlRenderOptions gl_options;
    if (!renderer_->CheckInput(texture, options, gl_options, error)) {
      return false;
    }
    return renderer_->Render(texture, options, gl_options, result, error);
  }

 private:
  gl::GlRenderer* renderer_;
};

// A stimulus ready to draw: its texture and what was measured.
struct Shown {
  GLuint texture = 0;
  int width = 0, height = 0;
  bool gray = true;
  std::optional<double> contrast;
};

struct Rect {
  float x = 0, y = 0, w = 0, h = 0;  // framebuffer pixels, y from the top
};

// What a frame shows.
struct Scene {
  enum class Kind { kBlank, kFixation, kStimuli, kText };
  Kind kind = Kind::kBlank;
  const Shown* stimuli[2] = {nullptr, nullptr};
  Rect rects[2];
  int count = 0;
  // kText
  std::string title;
  std::string text;
  std::string footer;
  int done = 0, planned = 0;
  bool progress = false;
};

struct KeyPress {
  int key = 0;
  double time = 0;  // glfwGetTime()
};

// The runner is also the image-computable observer's eye: it measures the
// stimuli it shows (rendered once each, by the GL renderer).
class Runner : public protocols::StimulusMeasure {
 public:
  Runner(const protocols::Protocol& protocol, const RunnerOptions& options)
      : protocol_(protocol),
        options_(options),
        transfer_(DisplayTransfer::FromDisplay(protocol.display)) {}
  ~Runner() { Shutdown(); }
  Runner(const Runner&) = delete;
  Runner& operator=(const Runner&) = delete;

  int Run();

  std::optional<double> Contrast(const protocols::StimulusSpec& spec) override {
    return Prepare(spec).contrast;
  }

 private:
  enum class Outcome { kDone, kRepeat, kQuit };
  enum class Poll { kNone, kPause, kClose };

  void Open();
  void Shutdown();
  void MeasureRefresh();
  void MakeProgram();
  double Swap();
  void Draw(const Scene& scene);
  void DrawText(const Scene& scene);
  double ShowFrame(const Scene& scene);
  Poll PollInput(double since);
  bool Pause(int done, int planned);  // true: quit
  Outcome Screen(const Event& e);
  Outcome PresentTrial(const Trial& trial, int done, int planned);
  const Shown& Prepare(const protocols::StimulusSpec& spec);
  void Layout(int interval, Scene* scene) const;
  int Wait(int frames) const;
  bool Simulated() const { return options_.model.has_value(); }
  bool Realtime() const { return !options_.model || options_.model->realtime; }
  std::optional<int> ResponseInterval(const std::optional<int> codes[2],
                                      double since, double* time);

  static void OnKey(GLFWwindow* w, int key, int scancode, int action, int mods);

  const protocols::Protocol& protocol_;
  RunnerOptions options_;
  DisplayTransfer transfer_;
  GLFWwindow* window_ = nullptr;
  bool glfw_ = false;
  bool imgui_ = false;
  int fb_w_ = 0, fb_h_ = 0;
  std::unique_ptr<gl::GlRenderer> renderer_;
  std::unique_ptr<protocols::StimulusRenderer> stimulus_renderer_;
  std::unordered_map<std::string, Shown> cache_;
  std::unique_ptr<protocols::SimulatedObserver> observer_;
  std::unique_ptr<protocols::Session> session_;
  GLuint program_ = 0, vao_ = 0;
  std::string gl_renderer_;
  std::string screen_;

  double refresh_hz_ = 60;
  double period_ = 1.0 / 60;
  bool paced_ = false;     // vsync not in effect: swaps paced by sleeping
  double last_swap_ = -1;  // glfwGetTime() after the last swap
  double run_start_ = 0;
  int dropped_ = 0;  // in the trial being shown
  bool count_drops_ = false;
  bool warned_fit_ = false;
  std::deque<KeyPress> keys_;
  std::optional<int> pause_key_;
};

void Runner::OnKey(GLFWwindow* w, int key, int /*scancode*/, int action,
                   int /*mods*/) {
  if (action != GLFW_PRESS) return;
  auto* r = static_cast<Runner*>(glfwGetWindowUserPointer(w));
  if (r == nullptr) return;
  r->keys_.push_back({key, glfwGetTime()});
}

void Runner::Open() {
  if (!glfwInit()) {
    const char* description = nullptr;
    glfwGetError(&description);
    throw UsageError(std::string("cannot open a window (") +
                     (description ? description : "GLFW failed") +
                     "): run it on a display, under xvfb-run, or use "
                     "relief simulate");
  }
  glfw_ = true;
  int count = 0;
  GLFWmonitor** monitors = glfwGetMonitors(&count);
  const int index = options_.monitor.value_or(protocol_.display.screen);
  if (monitors == nullptr || count == 0) {
    throw UsageError(
        "no monitor found: run it on a display, under xvfb-run, or use "
        "relief simulate");
  }
  if (index < 0 || index >= count) {
    throw UsageError(
        (options_.monitor ? "--monitor " : "display.screen = ") +
        std::to_string(index) + ": there " +
        (count == 1 ? "is 1 monitor"
                    : "are " + std::to_string(count) + " monitors") +
        " (0" + (count > 1 ? "-" + std::to_string(count - 1) : "") + ")");
  }
  GLFWmonitor* monitor = monitors[index];
  const GLFWvidmode* mode = glfwGetVideoMode(monitor);
  if (mode == nullptr)
    throw UsageError("monitor " + std::to_string(index) +
                     " reports no video mode");
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_SRGB_CAPABLE, GLFW_FALSE);
  glfwWindowHint(GLFW_DOUBLEBUFFER, GLFW_TRUE);
  int width = mode->width, height = mode->height;
  if (options_.windowed) {
    width =
        std::min(mode->width, protocol_.display.screen_width_px.value_or(1280));
    height = std::min(mode->height,
                      protocol_.display.screen_height_px.value_or(800));
    glfwWindowHint(GLFW_RESIZABLE, GLFW_FALSE);
    window_ = glfwCreateWindow(width, height, kTitle, nullptr, nullptr);
  } else {
    glfwWindowHint(GLFW_RED_BITS, mode->redBits);
    glfwWindowHint(GLFW_GREEN_BITS, mode->greenBits);
    glfwWindowHint(GLFW_BLUE_BITS, mode->blueBits);
    glfwWindowHint(GLFW_REFRESH_RATE, mode->refreshRate);
    window_ = glfwCreateWindow(width, height, kTitle, monitor, nullptr);
  }
  if (window_ == nullptr) {
    const char* description = nullptr;
    glfwGetError(&description);
    throw UsageError(std::string("no OpenGL 3.3 window (") +
                     (description ? description : "GLFW failed") +
                     "): run it on a display, under xvfb-run, or use "
                     "relief simulate");
  }
  glfwMakeContextCurrent(window_);
  gl::KeepGlDriverLoaded();
  glfwSwapInterval(1);
  glfwSetInputMode(window_, GLFW_CURSOR, GLFW_CURSOR_HIDDEN);
  glfwSetWindowUserPointer(window_, this);
  std::string why;
  renderer_ = gl::GlRenderer::Create(&why);
  if (!renderer_) throw UsageError("no OpenGL 3.3 context: " + why);
  gl_renderer_ = gl::CurrentGlRenderer() + ", OpenGL " + gl::CurrentGlVersion();
  const char* name = glfwGetMonitorName(monitor);
  glfwGetFramebufferSize(window_, &fb_w_, &fb_h_);
  char screen[256];
  std::snprintf(screen, sizeof screen,
                "monitor %d (%s), %dx%d, nominal %d Hz, %s, framebuffer %dx%d",
                index, name ? name : "unnamed", mode->width, mode->height,
                mode->refreshRate,
                options_.windowed ? "windowed" : "full screen", fb_w_, fb_h_);
  screen_ = screen;

  gl::GlRenderer* raw = renderer_.get();
  protocols::StimulusRendererOptions ro;
  ro.backend = [raw] { return std::make_unique<WindowBackend>(raw); };
  stimulus_renderer_ = std::make_unique<protocols::StimulusRenderer>(ro);

  // Ours first: the ImGui backend calls the callbacks it replaces.
  glfwSetKeyCallback(window_, OnKey);
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;
  ImFontConfig font;
  font.SizePixels = std::clamp(float(fb_h_) / 36.0f, 13.0f, 48.0f);
  io.Fonts->AddFontDefault(&font);
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForOpenGL(window_, true);
  ImGui_ImplOpenGL3_Init("#version 330 core");
  imgui_ = true;
  MakeProgram();
}

void Runner::MakeProgram() {
  const GLuint vs = Compile(GL_VERTEX_SHADER, kVertexShader);
  const GLuint fs = Compile(GL_FRAGMENT_SHADER, kFragmentShader);
  program_ = glCreateProgram();
  glAttachShader(program_, vs);
  glAttachShader(program_, fs);
  glLinkProgram(program_);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(program_, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    glGetProgramInfoLog(program_, sizeof log, nullptr, log);
    throw std::runtime_error(std::string("runner program: ") + log);
  }
  glGenVertexArrays(1, &vao_);
  glUseProgram(program_);
  auto loc = [&](const char* n) { return glGetUniformLocation(program_, n); };
  glUniform1i(loc("u_image"), 0);
  glUniform1i(loc("u_kind"), static_cast<int>(transfer_.kind()));
  glUniform1f(loc("u_gamma"), static_cast<float>(transfer_.gamma()));
  glUniform1i(loc("u_dither_bits"), transfer_.dither_bits());
  const auto& table = protocol_.display.calibration;
  if (transfer_.kind() == DisplayTransfer::Kind::kCalibration) {
    std::vector<float> d, l;
    for (const auto& [value, cd] : table) {
      d.push_back(float(value));
      l.push_back(float(cd));
    }
    glUniform1i(loc("u_table_n"), int(d.size()));
    glUniform1fv(loc("u_table_d"), GLsizei(d.size()), d.data());
    glUniform1fv(loc("u_table_l"), GLsizei(l.size()), l.data());
  } else {
    glUniform1i(loc("u_table_n"), 2);
  }
  glUseProgram(0);
  CheckGl("making the runner's program");
}

void Runner::Shutdown() {
  if (window_ != nullptr) glfwMakeContextCurrent(window_);
  if (imgui_) {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    imgui_ = false;
  }
  if (window_ != nullptr) {
    for (auto& [hash, shown] : cache_) glDeleteTextures(1, &shown.texture);
    cache_.clear();
    if (program_) glDeleteProgram(program_);
    if (vao_) glDeleteVertexArrays(1, &vao_);
    program_ = vao_ = 0;
  }
  stimulus_renderer_.reset();
  renderer_.reset();
  if (window_ != nullptr) {
    glfwDestroyWindow(window_);
    window_ = nullptr;
  }
  if (glfw_) {
    glfwTerminate();
    glfw_ = false;
  }
}

// Swaps and timestamps the frame; counts the frames it missed; paces the
// swaps at the nominal rate where vsync does not.
double Runner::Swap() {
  glfwSwapBuffers(window_);
  // Wait for the swap to complete, so that the time is the flip's.
  glFinish();
  double now = glfwGetTime();
  if (paced_ && last_swap_ >= 0) {
    const double due = last_swap_ + period_;
    if (now < due) {
      std::this_thread::sleep_for(std::chrono::duration<double>(due - now));
      now = glfwGetTime();
    }
  }
  if (count_drops_ && last_swap_ >= 0) {
    dropped_ += DroppedFrames(now - last_swap_, period_);
  }
  last_swap_ = now;
  glfwPollEvents();
  return now;
}

void Runner::MeasureRefresh() {
  Scene blank;
  std::vector<double> times;
  for (int i = 0; i < kRefreshSwaps; ++i) {
    Draw(blank);
    times.push_back(Swap());
  }
  const std::optional<double> median = MedianSwapInterval(times);
  const double hz = median ? 1.0 / *median : 0.0;
  if (PlausibleRefreshHz(hz)) {
    refresh_hz_ = hz;
    std::printf("relief run: refresh rate %.3f Hz (median of %d swaps)\n", hz,
                kRefreshSwaps - 1);
  } else {
    refresh_hz_ = protocol_.display.refresh_hz;
    paced_ = true;
    std::printf(
        "relief run: vsync is not in effect (swaps at %.0f Hz): frames are "
        "paced at the protocol's display.refresh_hz = %g Hz by sleeping; "
        "timing is approximate\n",
        hz, refresh_hz_);
  }
  period_ = 1.0 / refresh_hz_;
  std::fflush(stdout);
}

void Runner::Draw(const Scene& scene) {
  glfwGetFramebufferSize(window_, &fb_w_, &fb_h_);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glViewport(0, 0, fb_w_, fb_h_);
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_BLEND);
  glDisable(GL_DEPTH_TEST);
  glUseProgram(program_);
  glBindVertexArray(vao_);
  auto loc = [&](const char* n) { return glGetUniformLocation(program_, n); };
  glUniform2f(loc("u_size"), float(fb_w_), float(fb_h_));
  auto fill = [&](Rect r, double value) {
    glUniform1i(loc("u_textured"), 0);
    glUniform1f(loc("u_value"), float(value));
    glUniform4f(loc("u_rect"), r.x, r.y, r.w, r.h);
    glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
  };
  const double background = protocol_.display.background;
  fill({0, 0, float(fb_w_), float(fb_h_)}, background);
  const float cx = std::floor(fb_w_ * 0.5f), cy = std::floor(fb_h_ * 0.5f);
  if (scene.kind == Scene::Kind::kFixation) {
    const float arm = std::max(8.0f, std::round(fb_h_ / 60.0f));
    const float thick = std::max(2.0f, std::round(arm / 5));
    fill({cx - arm, cy - thick / 2, 2 * arm, thick}, 0.0);
    fill({cx - thick / 2, cy - arm, thick, 2 * arm}, 0.0);
  } else if (scene.kind == Scene::Kind::kStimuli) {
    glActiveTexture(GL_TEXTURE0);
    glUniform1i(loc("u_textured"), 1);
    for (int i = 0; i < scene.count; ++i) {
      const Shown& s = *scene.stimuli[i];
      glBindTexture(GL_TEXTURE_2D, s.texture);
      glUniform1i(loc("u_gray"), s.gray ? 1 : 0);
      const Rect& r = scene.rects[i];
      glUniform4f(loc("u_rect"), r.x, r.y, r.w, r.h);
      glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    }
    glBindTexture(GL_TEXTURE_2D, 0);
  }
  glBindVertexArray(0);
  glUseProgram(0);
  if (scene.kind == Scene::Kind::kText) DrawText(scene);
  CheckGl("drawing a frame");
}

void Runner::DrawText(const Scene& scene) {
  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
  const ImGuiIO& io = ImGui::GetIO();
  const ImVec2 size(io.DisplaySize.x * 0.6f, 0);
  ImGui::SetNextWindowPos(
      ImVec2(io.DisplaySize.x * 0.5f, io.DisplaySize.y * 0.5f),
      ImGuiCond_Always, ImVec2(0.5f, 0.5f));
  ImGui::SetNextWindowSize(size);
  ImGui::Begin(
      "##screen", nullptr,
      ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove |
          ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_AlwaysAutoResize |
          ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav);
  if (!scene.title.empty()) {
    ImGui::TextColored(ImVec4(1.0f, 0.85f, 0.4f, 1.0f), "%s",
                       scene.title.c_str());
    ImGui::Separator();
    ImGui::Spacing();
  }
  ImGui::PushTextWrapPos(0.0f);
  ImGui::TextUnformatted(scene.text.c_str());
  ImGui::PopTextWrapPos();
  if (scene.progress && scene.planned > 0) {
    ImGui::Spacing();
    char label[64];
    std::snprintf(label, sizeof label, "%d of %d trials", scene.done,
                  scene.planned);
    ImGui::ProgressBar(float(scene.done) / float(scene.planned),
                       ImVec2(-1.0f, 0.0f), label);
  }
  if (!scene.footer.empty()) {
    ImGui::Spacing();
    ImGui::Separator();
    ImGui::TextDisabled("%s", scene.footer.c_str());
  }
  ImGui::End();
  ImGui::Render();
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
}

double Runner::ShowFrame(const Scene& scene) {
  Draw(scene);
  return Swap();
}

// Looks at the keys pressed since `since` without taking response keys:
// the pause key or a closed window interrupt.
Runner::Poll Runner::PollInput(double since) {
  if (glfwWindowShouldClose(window_)) return Poll::kClose;
  while (!keys_.empty() && keys_.front().time < since) keys_.pop_front();
  for (auto it = keys_.begin(); it != keys_.end(); ++it) {
    if (pause_key_ && it->key == *pause_key_) {
      keys_.clear();
      return Poll::kPause;
    }
  }
  return Poll::kNone;
}

bool Runner::Pause(int done, int planned) {
  std::printf("relief run: paused after %d of %d trials\n", done, planned);
  std::fflush(stdout);
  Scene scene;
  scene.kind = Scene::Kind::kText;
  scene.title = "Paused";
  scene.text =
      "R: resume (an interrupted trial is shown again)\n"
      "Q: save and quit (continue later with relief run --resume)";
  scene.progress = true;
  scene.done = done;
  scene.planned = planned;
  const double start = ShowFrame(scene);
  keys_.clear();
  count_drops_ = false;
  while (true) {
    if (glfwWindowShouldClose(window_)) return true;
    while (!keys_.empty()) {
      const KeyPress k = keys_.front();
      keys_.pop_front();
      if (k.time < start) continue;
      if (k.key == GLFW_KEY_Q) return true;
      if (k.key == GLFW_KEY_R) {
        std::printf("relief run: resumed\n");
        std::fflush(stdout);
        return false;
      }
    }
    ShowFrame(scene);
  }
}

Runner::Outcome Runner::Screen(const Event& e) {
  Scene scene;
  scene.kind = Scene::Kind::kText;
  scene.text = e.text;
  if (e.kind == EventKind::kBreak) {
    scene.title = "Break";
    scene.progress = true;
    scene.done = e.trials_done;
    scene.planned = e.trials_planned;
    std::printf("relief run: break after %d of %d trials\n", e.trials_done,
                e.trials_planned);
  } else if (e.kind == EventKind::kFinished) {
    scene.title = "Done";
    std::printf("relief run: end of the session\n");
  } else {
    scene.title = protocol_.experiment.task;
    if (e.trials_done > 0) {
      scene.progress = true;
      scene.done = e.trials_done;
      scene.planned = e.trials_planned;
    }
    std::printf("relief run: instructions\n");
  }
  std::fflush(stdout);
  scene.footer = e.kind == EventKind::kFinished
                     ? "Press any key to close."
                     : "Press space (or any key) to continue.  Esc: pause";
  count_drops_ = false;
  const double start = ShowFrame(scene);
  // A simulated observer reads a screen for a second (one frame with
  // realtime=false).
  const double read_s = Realtime() ? 1.0 : 0.0;
  while (true) {
    const Poll poll = PollInput(start);
    if (poll == Poll::kClose) return Outcome::kQuit;
    if (poll == Poll::kPause && e.kind == EventKind::kFinished) {
      return Outcome::kDone;
    }
    if (poll == Poll::kPause) {
      if (Pause(e.trials_done, e.trials_planned)) return Outcome::kQuit;
      keys_.clear();
      ShowFrame(scene);
      continue;
    }
    if (Simulated() && glfwGetTime() - start >= read_s) return Outcome::kDone;
    if (!Simulated() && !keys_.empty()) {
      keys_.clear();
      return Outcome::kDone;
    }
    ShowFrame(scene);
  }
}

const Shown& Runner::Prepare(const protocols::StimulusSpec& spec) {
  const std::string hash = spec.ContentHash();
  auto it = cache_.find(hash);
  if (it != cache_.end()) return it->second;
  protocols::RenderedStimulus rendered;
  std::string why;
  if (!stimulus_renderer_->Render(spec, &rendered, &why)) {
    throw std::runtime_error("cannot render stimulus " + hash + ": " + why);
  }
  const stimuli::RenderResult& image = rendered.image;
  Shown shown;
  shown.width = image.width;
  shown.height = image.height;
  shown.gray = image.channels == 1;
  shown.contrast = rendered.statistics.contrast;
  glGenTextures(1, &shown.texture);
  glBindTexture(GL_TEXTURE_2D, shown.texture);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, shown.gray ? GL_R32F : GL_RGB32F, image.width,
               image.height, 0, shown.gray ? GL_RED : GL_RGB, GL_FLOAT,
               image.pixels.data());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
  glBindTexture(GL_TEXTURE_2D, 0);
  CheckGl("uploading a stimulus");
  return cache_.emplace(hash, shown).first->second;
}

// Where interval `interval` (-1: both, side by side) goes: centred.
void Runner::Layout(int interval, Scene* scene) const {
  scene->kind = Scene::Kind::kStimuli;
  const float cx = std::floor(fb_w_ * 0.5f), cy = std::floor(fb_h_ * 0.5f);
  if (interval < 0) {
    const float gap = float(protocol_.stimulus.gap_px);
    const Shown& a = *scene->stimuli[0];
    const Shown& b = *scene->stimuli[1];
    const float total = float(a.width) + gap + float(b.width);
    const float left = std::floor(cx - total / 2);
    scene->rects[0] = {left, std::floor(cy - a.height / 2.0f), float(a.width),
                       float(a.height)};
    scene->rects[1] = {left + a.width + gap, std::floor(cy - b.height / 2.0f),
                       float(b.width), float(b.height)};
    scene->count = 2;
  } else {
    const Shown& a = *scene->stimuli[0];
    scene->rects[0] = {std::floor(cx - a.width / 2.0f),
                       std::floor(cy - a.height / 2.0f), float(a.width),
                       float(a.height)};
    scene->count = 1;
  }
}

int Runner::Wait(int frames) const {
  if (frames <= 0) return 0;
  return Realtime() ? frames : 1;
}

// The interval chosen by the first response key pressed at or after
// `since` (its time in *time); keys before `since` are dropped.
std::optional<int> Runner::ResponseInterval(const std::optional<int> codes[2],
                                            double since, double* time) {
  while (!keys_.empty()) {
    const KeyPress k = keys_.front();
    keys_.pop_front();
    if (k.time < since) continue;
    for (int i = 0; i < 2; ++i) {
      if (codes[i] && k.key == *codes[i]) {
        *time = k.time;
        return i;
      }
    }
  }
  return std::nullopt;
}

Runner::Outcome Runner::PresentTrial(const Trial& trial, int done,
                                     int planned) {
  const Shown& first = Prepare(trial.Interval(0));
  const Shown& second = Prepare(trial.Interval(1));
  const Shown& test = Prepare(trial.test);
  const Shown& reference = Prepare(trial.reference);
  std::optional<int> codes[2];
  for (int i = 0; i < 2; ++i) {
    codes[i] = GlfwKeyForName(trial.keys[static_cast<size_t>(i)]);
  }
  const protocols::TrialTiming& timing = trial.timing;
  const bool sequential = trial.layout == protocols::Layout::kSequential;

  // The simulated decision, as relief simulate makes it.
  std::optional<int> simulated_interval;
  double simulated_rt = 0;
  if (Simulated()) {
    const protocols::ObserverModel& model = *options_.model;
    const protocols::SimulatedDecision decision = observer_->Decide(trial);
    const double frame = 1.0 / timing.refresh_hz;
    simulated_rt = model.realtime ? model.response_time_s : frame;
    const double timeout =
        timing.response_timeout_frames <= 0
            ? 0
            : (model.realtime ? timing.response_timeout_frames * frame : frame);
    const bool times_out =
        timing.response_timeout_frames > 0 && simulated_rt > timeout;
    if (!times_out) {
      simulated_interval =
          decision.chose_test ? trial.test_interval : 1 - trial.test_interval;
    }
  }

  Scene fixation;
  fixation.kind = Scene::Kind::kFixation;
  Scene both;
  both.stimuli[0] = &first;
  both.stimuli[1] = &second;
  Layout(-1, &both);
  Scene one[2];
  for (int i = 0; i < 2; ++i) {
    one[i].stimuli[0] = i == 0 ? &first : &second;
    Layout(i, &one[i]);
  }
  const Scene blank;
  if (!warned_fit_) {
    for (const Scene* scene : {&both, &one[0], &one[1]}) {
      if ((scene == &both) == sequential) continue;  // not shown
      for (int i = 0; i < scene->count; ++i) {
        const Rect& r = scene->rects[i];
        if (r.x < 0 || r.y < 0 || r.x + r.w > fb_w_ || r.y + r.h > fb_h_) {
          warned_fit_ = true;
        }
      }
    }
    if (warned_fit_) {
      std::fprintf(stderr,
                   "relief run: warning: the stimuli do not fit the %dx%d "
                   "window and are cut at its edges\n",
                   fb_w_, fb_h_);
    }
  }

  dropped_ = 0;
  count_drops_ = false;
  keys_.clear();
  const double trial_start = glfwGetTime();
  // One frame of the trial: from its first swap on, missed frames count.
  auto frame = [&](const Scene& scene) {
    const double t = ShowFrame(scene);
    count_drops_ = true;
    return t;
  };
  // The pause key or a closed window: kRepeat (resumed; the unrecorded
  // trial is shown again) or kQuit.
  auto interrupted = [&]() -> std::optional<Outcome> {
    const Poll poll = PollInput(trial_start);
    if (poll == Poll::kNone) return std::nullopt;
    count_drops_ = false;
    if (poll == Poll::kClose || Pause(done, planned)) return Outcome::kQuit;
    return Outcome::kRepeat;
  };

  const int fixation_frames = Wait(timing.fixation_frames);
  for (int f = 0; f < fixation_frames; ++f) {
    frame(fixation);
    if (auto o = interrupted()) return *o;
  }
  const int stimulus_frames = Wait(timing.stimulus_frames);  // 0: until key
  double first_onset = 0, last_onset = 0;
  if (sequential) {
    first_onset = frame(one[0]);
    for (int f = 1; f < stimulus_frames; ++f) {
      if (auto o = interrupted()) return *o;
      frame(one[0]);
    }
    const int isi_frames = Wait(timing.isi_frames);
    for (int f = 0; f < isi_frames; ++f) {
      if (auto o = interrupted()) return *o;
      frame(blank);
    }
    if (auto o = interrupted()) return *o;
    last_onset = frame(one[1]);
  } else {
    first_onset = frame(both);
    last_onset = first_onset;
  }
  const Scene& last = sequential ? one[1] : both;

  // The response: keys pressed after the last interval's onset.
  const int timeout_frames = Wait(timing.response_timeout_frames);
  std::optional<int> chosen;
  double response_at = 0;
  int after = 0;  // frames shown since the last onset
  while (true) {
    if (auto o = interrupted()) return *o;
    if (Simulated()) {
      const double now = glfwGetTime();
      const bool due =
          Realtime() ? now - last_onset >= simulated_rt : after >= 1;
      if (simulated_interval && due) {
        chosen = simulated_interval;
        response_at = now;
      }
    } else {
      chosen = ResponseInterval(codes, last_onset, &response_at);
    }
    if (chosen) break;
    if (timeout_frames > 0 && after >= timeout_frames) break;
    const bool showing = stimulus_frames == 0 || after + 1 < stimulus_frames;
    frame(showing ? last : blank);
    ++after;
  }
  count_drops_ = false;

  protocols::Response response;
  if (chosen) {
    response.key = trial.keys[static_cast<size_t>(*chosen)];
    response.response_time_s = std::max(0.0, response_at - last_onset);
  }
  response.onset_s = std::max(0.0, first_onset - run_start_);
  response.dropped_frames = dropped_;
  response.test_contrast = test.contrast;
  response.reference_contrast = reference.contrast;
  const std::string error = session_->Record(response);
  if (!error.empty()) throw std::runtime_error(error);

  // The inter-trial interval; the trial is saved, so a pause here only
  // delays the next one.
  const double iti_start = glfwGetTime();
  const int iti_frames = Wait(timing.iti_frames);
  for (int f = 0; f < iti_frames; ++f) {
    frame(blank);
    const Poll poll = PollInput(iti_start);
    if (poll == Poll::kClose) return Outcome::kQuit;
    if (poll == Poll::kPause && Pause(done + 1, planned)) return Outcome::kQuit;
  }
  count_drops_ = false;
  return Outcome::kDone;
}

int Runner::Run() {
  if (options_.model) {
    protocols::ObserverMake made = protocols::MakeObserver(
        *options_.model, protocol_, options_.observer_index, this);
    if (!made.observer) throw UsageError("--simulate: " + made.error);
    observer_ = std::move(made.observer);
  }
  pause_key_ = GlfwKeyForName(protocol_.response.pause_key);
  Open();
  MeasureRefresh();

  protocols::SessionOptions so = options_.session;
  so.renderer = gl_renderer_ +
                "; relief::stimuli_gl renderer, mapping version " +
                std::to_string(protocols::kStimulusMappingVersion);
  so.screen = screen_ + ", transfer " + transfer_.Description();
  so.refresh_hz = refresh_hz_;
  so.observer_model = options_.model ? options_.model->text : "";
  protocols::SessionOpen open = protocols::Session::Open(protocol_, so);
  if (!open.session) {
    // A folder that cannot be written or a session in use: exit 1.
    if (open.code != StatusCode::kInvalidInput) {
      throw StatusError(Status(open.code, open.error));
    }
    throw UsageError(open.error);
  }
  session_ = std::move(open.session);
  protocols::Session& session = *session_;
  run_start_ = glfwGetTime();
  std::printf("relief run: %s ses-%d run %d, %s\n", so.observer.c_str(),
              session.session_number(), session.run(),
              transfer_.Description().c_str());
  std::fflush(stdout);

  auto summary = [&](const char* status) {
    std::printf(
        "relief run: %s ses-%d run %d: %d trials (%d this run), %s -> %s\n",
        so.observer.c_str(), session.session_number(), session.run(),
        session.trials_done(),
        session.trials_done() - session.trials_replayed(), status,
        session.paths().log_tsv.c_str());
    std::fflush(stdout);
  };
  while (true) {
    const Event e = session.Next();
    Outcome outcome = Outcome::kDone;
    if (e.kind == EventKind::kFinished) {
      if (!e.error.empty()) throw std::runtime_error(e.error);
      summary("completed");
      Screen(e);
      return 0;
    }
    if (e.kind == EventKind::kTrial) {
      outcome = PresentTrial(*e.trial, e.trials_done, e.trials_planned);
    } else {
      outcome = Screen(e);
    }
    if (outcome == Outcome::kQuit) {
      const std::string error = session.Quit();
      if (!error.empty()) throw std::runtime_error(error);
      summary("saved and quit; continue with --resume");
      return 0;
    }
  }
}

}  // namespace

int RunExperiment(const protocols::Protocol& protocol,
                  const RunnerOptions& options) {
  Runner runner(protocol, options);
  return runner.Run();
}

}  // namespace relief::app
