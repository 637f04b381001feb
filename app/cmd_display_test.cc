// relief display-test [PROTOCOL]: the sync test relief run does at its
// start, run alone with every figure printed, and a gamma / calibration
// check pattern drawn through the display transfer the protocol asks for
// (docs/GL.md, "The sync test" and "The check pattern").
#include <epoxy/gl.h>
#include <CLI/CLI.hpp>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "command.h"
#include "display_program.h"
#include "presentation.h"
#include "relief/base/format.h"
#include "relief/protocols/protocol.h"
#include "relief/stimuli/image_io.h"
#include "window.h"

namespace relief::app {
namespace {

struct DisplayTestFlags {
  std::string protocol;
  bool windowed = false;
  int monitor = -1;
  double seconds = -1;  // < 0: until a key
  std::string screenshot;
};

// The check pattern's geometry, in framebuffer pixels.
struct Pattern {
  struct Pair {
    PixelRect stripes, solid;
    double linear;
    int on;  // of 4 rows
  };
  std::vector<Pair> pairs;
  std::vector<PixelRect> wedge;  // linear 0, 1/16, ..., 1
  PixelRect ramp;                // raw 8-bit levels 0..255, left to right
  PixelRect text;                // the report
};

Pattern Layout(int w, int h) {
  Pattern p;
  const float margin = std::floor(h * 0.04f);
  const float pair_w = std::floor((w - 4 * margin) / 3);
  const float pair_h = std::floor(h * 0.28f);
  for (int i = 0; i < 3; ++i) {
    const float x = margin + i * (pair_w + margin);
    const float half = std::floor(pair_w / 2);
    Pattern::Pair pair;
    pair.stripes = {x, margin, half, pair_h};
    pair.solid = {x + half, margin, pair_w - half, pair_h};
    pair.on = i + 1;
    pair.linear = (i + 1) / 4.0;
    p.pairs.push_back(pair);
  }
  const float label = std::floor(h * 0.04f);  // room for a line of text
  const float wedge_y = margin * 2 + pair_h + label;
  const float wedge_h = std::floor(h * 0.12f);
  const float step = std::floor((w - 2 * margin) / 17);
  for (int i = 0; i <= 16; ++i) {
    p.wedge.push_back({margin + i * step, wedge_y, step, wedge_h});
  }
  const float ramp_y = wedge_y + wedge_h + label;
  p.ramp = {margin, ramp_y, 17 * step, std::floor(h * 0.06f)};
  p.text = {margin, ramp_y + p.ramp.h + label, float(w) - 2 * margin,
            float(h) - (ramp_y + p.ramp.h + label + margin)};
  return p;
}

void DrawPattern(const DisplayProgram& program, const Pattern& p, int w, int h,
                 double background) {
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  program.Begin(w, h);
  program.Fill({0, 0, float(w), float(h)}, background);
  // Black frames, so that patches at the background's level show.
  auto frame = [&](PixelRect r) {
    const float b = 4;
    program.Fill({r.x - b, r.y - b, r.w + 2 * b, r.h + 2 * b}, 0.0);
  };
  for (const Pattern::Pair& pair : p.pairs) {
    frame({pair.stripes.x, pair.stripes.y, pair.stripes.w + pair.solid.w,
           pair.stripes.h});
  }
  frame({p.wedge.front().x, p.wedge.front().y,
         p.wedge.back().x + p.wedge.back().w - p.wedge.front().x,
         p.wedge.front().h});
  for (const Pattern::Pair& pair : p.pairs) {
    program.Stripes(pair.stripes, 4, pair.on);
    program.Fill(pair.solid, pair.linear);
  }
  for (size_t i = 0; i < p.wedge.size(); ++i) {
    program.Fill(p.wedge[i], double(i) / 16.0);
  }
  const float bar = p.ramp.w / 256.0f;
  for (int level = 0; level < 256; ++level) {
    program.FillLevel({p.ramp.x + level * bar, p.ramp.y, bar + 1, p.ramp.h},
                      level);
  }
  program.End();
}

void DrawLabels(const Window& window, const Pattern& p,
                const DisplayTransfer& transfer, const std::string& report,
                int fb_w) {
  int win_w = 0, win_h = 0;
  glfwGetWindowSize(window.handle(), &win_w, &win_h);
  const float scale = win_w > 0 ? float(win_w) / float(fb_w) : 1.0f;
  ImDrawList* list = ImGui::GetForegroundDrawList();
  const ImU32 ink = IM_COL32(255, 220, 90, 255);
  for (const Pattern::Pair& pair : p.pairs) {
    const int drive = transfer.Quantize(transfer.Map(pair.linear), 0, 0);
    char label[160];
    std::snprintf(label, sizeof label,
                  "stripes %d of 4 rows white | linear %.2f -> %d", pair.on,
                  pair.linear, drive);
    list->AddText(ImVec2(pair.stripes.x * scale,
                         (pair.stripes.y + pair.stripes.h + 6) * scale),
                  ink, label);
  }
  list->AddText(ImVec2(p.wedge.front().x * scale,
                       (p.wedge.front().y + p.wedge.front().h + 6) * scale),
                ink, "linear 0, 1/16, ..., 1 through the transfer");
  list->AddText(ImVec2(p.ramp.x * scale, (p.ramp.y + p.ramp.h + 6) * scale),
                ink, "8-bit levels 0..255 as they are");
  list->AddText(ImVec2(p.text.x * scale, (p.text.y + 14) * scale),
                IM_COL32(235, 235, 235, 255),
                ("transfer: " + transfer.Description() + "\n" + report +
                 "Each pair matches in brightness, seen from afar, when the "
                 "transfer fits the display. Any key closes.")
                    .c_str());
}

Status Screenshot(const std::string& path, int w, int h) {
  std::vector<unsigned char> rgb(size_t(w) * size_t(h) * 3);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  glReadBuffer(GL_BACK);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, rgb.data());
  std::vector<float> pixels(rgb.size());
  for (int y = 0; y < h; ++y) {
    const unsigned char* src = &rgb[size_t(h - 1 - y) * size_t(w) * 3];
    float* dst = &pixels[size_t(y) * size_t(w) * 3];
    for (int i = 0; i < w * 3; ++i) dst[i] = src[i] / 255.0f;
  }
  std::string why;
  if (!stimuli::WriteImage(path, w, h, 3, pixels.data(),
                           stimuli::SampleFormat::kUInt8, &why)) {
    return Status::InvalidInput(why);
  }
  return Status::Ok();
}

int Run(const DisplayTestFlags& flags) {
  protocols::DisplaySettings display;
  display.gamma = 2.2;
  if (!flags.protocol.empty()) {
    protocols::LoadOptions load;
    load.require_assets = false;
    const protocols::LoadResult loaded =
        protocols::LoadProtocol(flags.protocol, load);
    if (!loaded.ok()) {
      throw UsageError(loaded.diagnostics.empty()
                           ? flags.protocol + ": invalid protocol"
                           : loaded.diagnostics.front().ToString());
    }
    display = loaded.protocol->display;
  }
  const DisplayTransfer transfer = DisplayTransfer::FromDisplay(display);
  WindowOptions wo;
  wo.title = "relief display-test";
  wo.fullscreen = !flags.windowed;
  wo.monitor = flags.monitor >= 0 ? flags.monitor : display.screen;
  wo.monitor_name = flags.monitor >= 0 ? "--monitor" : "display.screen =";
  wo.width = display.screen_width_px.value_or(1280);
  wo.height = display.screen_height_px.value_or(800);
  wo.no_display_hint = "run it on a display or under xvfb-run";
  Result<std::unique_ptr<Window>> opened = Window::Open(wo);
  if (!opened.ok()) throw UsageError(opened.status().message());
  std::unique_ptr<Window> window = std::move(*opened);
  bool key = false;
  glfwSetWindowUserPointer(window->handle(), &key);
  glfwSetKeyCallback(
      window->handle(), [](GLFWwindow* w, int, int, int action, int) {
        if (action == GLFW_PRESS) {
          *static_cast<bool*>(glfwGetWindowUserPointer(w)) = true;
        }
      });
  int fb_w = 0, fb_h = 0;
  window->FramebufferSize(&fb_w, &fb_h);
  if (const Status s =
          window->InitImGui(std::clamp(float(fb_h) / 54.0f, 13.0f, 32.0f));
      !s.ok()) {
    throw std::runtime_error(s.message());
  }
  Result<DisplayProgram> program = DisplayProgram::Create(transfer);
  if (!program.ok()) throw std::runtime_error(program.status().message());
  const Pattern pattern = Layout(fb_w, fb_h);

  // The sync test, on the pattern without its labels.
  const double nominal = window->monitor().refresh_hz > 0
                             ? window->monitor().refresh_hz
                             : display.refresh_hz;
  const SyncReport report = RunSyncTest(
      [&] {
        DrawPattern(*program, pattern, fb_w, fb_h, display.background);
        return window->SwapAndFinish();
      },
      nominal);
  std::printf("relief display-test: %s\n", window->Describe().c_str());
  std::printf("relief display-test: %s\n", window->gl_description().c_str());
  std::printf("relief display-test: transfer %s\n",
              transfer.Description().c_str());
  std::fputs(report.Describe().c_str(), stdout);
  std::fflush(stdout);

  // The pattern with its labels, until a key (or --seconds).
  const double start = glfwGetTime();
  bool shot = flags.screenshot.empty();
  while (!window->ShouldClose() && !key) {
    DrawPattern(*program, pattern, fb_w, fb_h, display.background);
    window->NewImGuiFrame();
    DrawLabels(*window, pattern, transfer, report.Describe(), fb_w);
    window->RenderImGui();
    if (!shot) {
      shot = true;
      if (const Status s = Screenshot(flags.screenshot, fb_w, fb_h); !s.ok()) {
        throw UsageError(s.message());
      }
      std::printf("relief display-test: wrote %s\n", flags.screenshot.c_str());
    }
    window->SwapAndFinish();
    glfwPollEvents();
    if (flags.seconds >= 0 && glfwGetTime() - start >= flags.seconds) break;
  }
  if (!report.passed) {
    throw UsageError("the display failed the sync test: " + report.failure);
  }
  return 0;
}

}  // namespace

Command AddDisplayTestCommand(CLI::App& parent) {
  auto flags = std::make_shared<DisplayTestFlags>();
  CLI::App* app = parent.add_subcommand(
      "display-test",
      "Test a display as relief run does before an experiment: the sync test "
      "(swap intervals against the nominal refresh rate, their SD, missed "
      "swaps, whether swaps block at all; every figure printed) and a gamma "
      "/ calibration check pattern through the protocol's display transfer");
  app->add_option("PROTOCOL", flags->protocol,
                  "Protocol whose [display] to use (gamma or calibration "
                  "table, dithering, background, refresh_hz, screen); "
                  "default: gamma 2.2 at 60 Hz nominal");
  app->add_flag("--windowed", flags->windowed,
                "A window (the protocol's screen size, else 1280x800) "
                "instead of full screen");
  app->add_option("--monitor", flags->monitor,
                  "Monitor index, 0 = the primary (default: the protocol's "
                  "display.screen)")
      ->check(CLI::Range(0, 63));
  app->add_option("--seconds", flags->seconds,
                  "Show the pattern this long after the test, then exit "
                  "(default: until a key is pressed)")
      ->check(CLI::Range(0.0, 86400.0));
  app->add_option("--screenshot", flags->screenshot,
                  "Write the pattern with its labels to this PNG");
  app->footer(
      "The sync test's thresholds are in docs/GL.md (\"The sync test\").\n"
      "Exit status: 0 when the display passed; 2 when it failed (one line "
      "naming the figure), for bad input or with no display; 1 for an "
      "internal failure.");
  return {app, [flags] { return Run(*flags); }};
}

}  // namespace relief::app
