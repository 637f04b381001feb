#include "window.h"

#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <algorithm>
#include <cstdio>
#include <string_view>

#include "relief/stimuli_gl/context.h"

namespace relief::app {

namespace {

std::string GlfwError(const char* fallback) {
  const char* description = nullptr;
  glfwGetError(&description);
  return description ? description : fallback;
}

}  // namespace

Result<std::unique_ptr<Window>> Window::Open(const WindowOptions& options) {
  std::string hint;
  if (!options.no_display_hint.empty()) {
    hint.append(": ").append(options.no_display_hint);
  }
  // Messages built by appending (GCC 12 warns, wrongly, about "..." + str).
  auto message = [&hint](std::string_view head, const std::string& why) {
    std::string m(head);
    m.append(" (").append(why).append(")").append(hint);
    return m;
  };
  std::unique_ptr<Window> w(new Window());
  if (const Status s = stimuli::gl::AcquireGlfw(); !s.ok()) {
    return Status::InvalidInput(message("cannot open a window", s.message()));
  }
  w->glfw_ = true;
  int count = 0;
  GLFWmonitor** monitors = glfwGetMonitors(&count);
  if (monitors == nullptr || count == 0) {
    return Status::InvalidInput(std::string("no monitor found").append(hint));
  }
  const int index = options.monitor;
  if (index < 0 || index >= count) {
    std::string m = options.monitor_name;
    m.append(" ").append(std::to_string(index)).append(": there ");
    if (count == 1) {
      m.append("is 1 monitor (0)");
    } else {
      m.append("are ").append(std::to_string(count)).append(" monitors (0-");
      m.append(std::to_string(count - 1)).append(")");
    }
    return Status::InvalidInput(m);
  }
  GLFWmonitor* monitor = monitors[index];
  const GLFWvidmode* mode = glfwGetVideoMode(monitor);
  if (mode == nullptr) {
    return Status::InvalidInput("monitor " + std::to_string(index) +
                                " reports no video mode");
  }
  const char* name = glfwGetMonitorName(monitor);
  w->monitor_ = {index,       count,        name ? name : "unnamed",
                 mode->width, mode->height, mode->refreshRate};
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_SRGB_CAPABLE, GLFW_FALSE);
  glfwWindowHint(GLFW_DOUBLEBUFFER, GLFW_TRUE);
  glfwWindowHint(GLFW_RESIZABLE, options.resizable ? GLFW_TRUE : GLFW_FALSE);
  w->fullscreen_ = options.fullscreen;
  if (options.fullscreen) {
    glfwWindowHint(GLFW_RED_BITS, mode->redBits);
    glfwWindowHint(GLFW_GREEN_BITS, mode->greenBits);
    glfwWindowHint(GLFW_BLUE_BITS, mode->blueBits);
    glfwWindowHint(GLFW_REFRESH_RATE, mode->refreshRate);
    w->window_ = glfwCreateWindow(mode->width, mode->height,
                                  options.title.c_str(), monitor, nullptr);
  } else {
    w->window_ = glfwCreateWindow(std::min(mode->width, options.width),
                                  std::min(mode->height, options.height),
                                  options.title.c_str(), nullptr, nullptr);
  }
  if (w->window_ == nullptr) {
    return Status::InvalidInput(
        message("no OpenGL 3.3 window", GlfwError("GLFW failed")));
  }
  glfwMakeContextCurrent(w->window_);
  stimuli::gl::KeepGlDriverLoaded();
  glfwSwapInterval(options.swap_interval);
  if (options.hide_cursor) {
    glfwSetInputMode(w->window_, GLFW_CURSOR, GLFW_CURSOR_HIDDEN);
  }
  w->gl_description_ = stimuli::gl::CurrentGlRenderer() + ", OpenGL " +
                       stimuli::gl::CurrentGlVersion();
  return w;
}

Window::~Window() {
  if (window_ != nullptr) glfwMakeContextCurrent(window_);
  if (imgui_) {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
  }
  if (window_ != nullptr) glfwDestroyWindow(window_);
  if (glfw_) stimuli::gl::ReleaseGlfw();
}

std::string Window::Describe() const {
  int fb_w = 0, fb_h = 0;
  FramebufferSize(&fb_w, &fb_h);
  char text[320];
  std::snprintf(text, sizeof text,
                "monitor %d (%s), %dx%d, nominal %d Hz, %s, framebuffer %dx%d",
                monitor_.index, monitor_.name.c_str(), monitor_.width,
                monitor_.height, monitor_.refresh_hz,
                fullscreen_ ? "full screen" : "windowed", fb_w, fb_h);
  return text;
}

void Window::FramebufferSize(int* width, int* height) const {
  glfwGetFramebufferSize(window_, width, height);
}

bool Window::ShouldClose() const { return glfwWindowShouldClose(window_); }

void Window::SetSwapInterval(int interval) { glfwSwapInterval(interval); }

Status Window::InitImGui(float font_px) {
  if (imgui_) return Status::Ok();
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // no imgui.ini in the user's folder
  if (font_px > 0) {
    ImFontConfig font;
    font.SizePixels = font_px;
    io.Fonts->AddFontDefault(&font);
  }
  ImGui::StyleColorsDark();
  if (!ImGui_ImplGlfw_InitForOpenGL(window_, true) ||
      !ImGui_ImplOpenGL3_Init("#version 330 core")) {
    return Status::Internal("Dear ImGui could not start on the window");
  }
  imgui_ = true;
  return Status::Ok();
}

void Window::NewImGuiFrame() {
  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
}

void Window::RenderImGui() {
  ImGui::Render();
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
}

double Window::SwapAndFinish() {
  glfwSwapBuffers(window_);
  glFinish();
  return glfwGetTime();
}

}  // namespace relief::app
