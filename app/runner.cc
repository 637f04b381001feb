#include "runner.h"

#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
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
#include "display_program.h"
#include "presentation.h"
#include "relief/base/file.h"
#include "relief/base/format.h"
#include "relief/protocols/frame_record.h"
#include "relief/protocols/stimulus_render.h"
#include "relief/stimuli_gl/gl_objects.h"
#include "relief/stimuli_gl/renderer.h"
#include "window.h"
#include "x11_readback.h"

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
using protocols::FrameContent;
using protocols::Trial;

// Throws the exception the command boundary turns into exit status 1.
void ThrowIfError(const Status& status) {
  if (!status.ok()) throw std::runtime_error(status.message());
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
  gl::GlTexture texture;
  int width = 0, height = 0;
  bool gray = true;
  std::optional<double> contrast;
};

// What a frame shows, and what the frame record says it showed.
struct Scene {
  enum class Kind { kBlank, kFixation, kStimuli, kText };
  Kind kind = Kind::kBlank;
  FrameContent content = FrameContent::kBlank;
  int trial = 0;  // 0: none
  const Shown* stimuli[2] = {nullptr, nullptr};
  PixelRect rects[2];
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

// What the photodiode probe read back after one swap.
struct Probe {
  int level = -1;      // the marker's red value
  uint64_t image = 0;  // FNV-1a of every other pixel's RGB
};

// The runner is also the image-computable observer's eye: it measures the
// stimuli it shows (rendered once each, by the GL renderer).
class Runner : public protocols::StimulusMeasure {
 public:
  Runner(const protocols::Protocol& protocol, const RunnerOptions& options)
      : protocol_(protocol),
        options_(options),
        transfer_(DisplayTransfer::FromDisplay(protocol.display)),
        marker_(options.marker || !options.photodiode_path.empty()) {}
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
  void CheckSync();
  void OpenRecord();
  void FlushRecord();
  void FinishRecord();
  double Swap(const Scene& scene);
  void Draw(const Scene& scene);
  void DrawText(const Scene& scene);
  double ShowFrame(const Scene& scene);
  Probe ReadProbe() const;
  Poll PollInput(double since);
  bool Pause(int done, int planned);  // true: quit
  Outcome Screen(const Event& e);
  Outcome PresentTrial(const Trial& trial, int done, int planned);
  // One trial as it is shown (PresentTrial's phases): where the run stands,
  // its scenes, its response keys, its simulated decision and its onsets.
  struct TrialShow {
    const Trial* trial = nullptr;
    int done = 0, planned = 0;
    bool sequential = false;
    double start = 0;  // glfwGetTime() before its first frame
    Scene fixation, both, one[2], isi, blank, iti;
    std::optional<int> codes[2];
    std::optional<int> simulated_interval;  // none: the answer times out
    double simulated_rt = 0;
    int stimulus_frames = 0;  // 0: shown until a key
    double first_onset = 0, last_onset = 0;
  };
  void SimulateDecision(TrialShow* show);
  void MakeScenes(const Shown& first, const Shown& second,
                  TrialShow* show) const;
  void WarnIfCut(const TrialShow& show);
  double TrialFrame(const Scene& scene);
  std::optional<Outcome> Interrupted(const TrialShow& show);
  std::optional<Outcome> ShowStimuli(TrialShow* show);
  std::optional<Outcome> AwaitResponse(const TrialShow& show,
                                       std::optional<int>* chosen,
                                       double* response_at);
  void RecordResponse(const TrialShow& show, const std::optional<int>& chosen,
                      double response_at, std::optional<double> test_contrast,
                      std::optional<double> reference_contrast);
  Outcome InterTrial(const TrialShow& show);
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
  const bool marker_;
  // The window first: every GL object below is destroyed before it.
  std::unique_ptr<Window> window_;
  std::optional<DisplayProgram> program_;
  std::unique_ptr<gl::GlRenderer> renderer_;
  std::unique_ptr<protocols::StimulusRenderer> stimulus_renderer_;
  std::unordered_map<std::string, Shown> cache_;
  std::unique_ptr<protocols::SimulatedObserver> observer_;
  std::unique_ptr<protocols::Session> session_;
  int fb_w_ = 0, fb_h_ = 0;

  // Timing.
  std::optional<SyncReport> sync_;
  std::string timing_ = "unchecked";
  double refresh_hz_ = 60;
  double period_ = 1.0 / 60;
  bool paced_ = false;     // swaps do not block: paced by sleeping
  double last_swap_ = -1;  // glfwGetTime() after the last swap
  double run_start_ = 0;
  int dropped_ = 0;  // in the trial being shown
  bool count_drops_ = false;
  bool warned_fit_ = false;

  // The per-frame record: this run's frames (numbered once the record is
  // open), what the probe saw, and the trials this run logged.
  std::unique_ptr<protocols::FrameRecordWriter> record_;
  std::vector<protocols::Frame> frames_;
  std::vector<Probe> probes_;
  std::vector<int> logged_;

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
  WindowOptions wo;
  wo.title = "relief run";
  wo.fullscreen = !options_.windowed;
  wo.monitor = options_.monitor.value_or(protocol_.display.screen);
  wo.monitor_name = options_.monitor ? "--monitor" : "display.screen =";
  wo.width = protocol_.display.screen_width_px.value_or(1280);
  wo.height = protocol_.display.screen_height_px.value_or(800);
  wo.hide_cursor = true;
  wo.no_display_hint =
      "run it on a display, under xvfb-run, or use relief simulate";
  Result<std::unique_ptr<Window>> opened = Window::Open(wo);
  if (!opened.ok()) throw UsageError(opened.status().message());
  window_ = std::move(*opened);
  glfwSetWindowUserPointer(window_->handle(), this);
  std::string why;
  renderer_ = gl::GlRenderer::Create(&why);
  if (!renderer_) throw UsageError("no OpenGL 3.3 context: " + why);
  window_->FramebufferSize(&fb_w_, &fb_h_);

  gl::GlRenderer* raw = renderer_.get();
  protocols::StimulusRendererOptions ro;
  ro.backend = [raw] { return std::make_unique<WindowBackend>(raw); };
  stimulus_renderer_ = std::make_unique<protocols::StimulusRenderer>(ro);

  // Ours first: the ImGui backend calls the callbacks it replaces.
  glfwSetKeyCallback(window_->handle(), OnKey);
  ThrowIfError(
      window_->InitImGui(std::clamp(float(fb_h_) / 36.0f, 13.0f, 48.0f)));
  Result<DisplayProgram> program = DisplayProgram::Create(transfer_);
  ThrowIfError(program.status());
  program_.emplace(std::move(*program));
}

// The sync test (or the protocol's rate, trusted), before anything is
// written: a display that fails is refused unless the run may go on with
// approximate timing.
void Runner::CheckSync() {
  const double nominal = window_->monitor().refresh_hz > 0
                             ? window_->monitor().refresh_hz
                             : protocol_.display.refresh_hz;
  if (options_.assume_refresh) {
    refresh_hz_ = protocol_.display.refresh_hz;
    period_ = 1.0 / refresh_hz_;
    timing_ = "unchecked";
    std::printf(
        "relief run: --assume-refresh: no sync test, frames computed at the "
        "protocol's %s Hz (timing = unchecked)\n",
        FormatShortest(refresh_hz_).c_str());
    std::fflush(stdout);
    return;
  }
  period_ = 1.0 / nominal;
  Scene blank;
  blank.content = FrameContent::kSyncTest;
  sync_ = RunSyncTest([&] { return ShowFrame(blank); }, nominal);
  const SyncReport& r = *sync_;
  if (r.passed) {
    refresh_hz_ = *r.measured_hz;
    timing_ = "synchronized";
    std::printf(
        "relief run: sync test passed: refresh %.3f Hz (nominal %s Hz), "
        "interval SD %.3f ms, %d missed, %d swaps in %.3f s\n",
        refresh_hz_, FormatShortest(nominal).c_str(), *r.sd_s * 1e3, r.missed,
        r.intervals, r.seconds);
  } else {
    if (!options_.allow_unsynced && !Simulated()) {
      throw UsageError(
          "the display failed the sync test: " + r.failure +
          "; timing would be approximate (--allow-unsynced runs anyway and "
          "marks every trial so; relief display-test shows every figure)");
    }
    timing_ = "approximate";
    if (!r.blocks) {
      refresh_hz_ = protocol_.display.refresh_hz;
      paced_ = true;
    } else {
      refresh_hz_ = r.measured_hz && PlausibleRefreshHz(*r.measured_hz)
                        ? *r.measured_hz
                        : nominal;
    }
    std::printf(
        "relief run: sync test FAILED (%s); running anyway (%s) with "
        "timing = approximate: frames computed at %.3f Hz%s\n",
        r.failure.c_str(),
        Simulated() ? "a simulated observer" : "--allow-unsynced", refresh_hz_,
        paced_ ? ", swaps paced by sleeping" : "");
  }
  period_ = 1.0 / refresh_hz_;
  std::fflush(stdout);
}

// The record of a new session, or the saved one continued; the frames
// shown before the session opened (the sync test's) come first.
void Runner::OpenRecord() {
  Result<std::unique_ptr<protocols::FrameRecordWriter>> opened =
      protocols::FrameRecordWriter::Open(session_->paths().frames_tsv,
                                         options_.session.resume);
  ThrowIfError(opened.status());
  record_ = std::move(*opened);
  for (protocols::Frame& f : frames_) f.frame = record_->Add(f);
  FlushRecord();
}

void Runner::FlushRecord() {
  if (record_) ThrowIfError(record_->Flush());
}

// The run's frames on disk and summarised in the session file; the
// photodiode's readings written.
void Runner::FinishRecord() {
  if (!record_ || !session_) return;
  FlushRecord();
  const protocols::RunFrameSummary summary =
      protocols::SummarizeRun(frames_, session_->run(), logged_);
  ThrowIfError(
      session_->AnnotateRun("frames", protocols::RunFrameSummaryJson(summary)));
  if (!options_.photodiode_path.empty()) {
    std::string text = "frame\tlevel\timage\n";
    char line[96];
    for (size_t i = 0; i < frames_.size() && i < probes_.size(); ++i) {
      std::snprintf(line, sizeof line, "%lld\t%d\t%016llx\n",
                    static_cast<long long>(frames_[i].frame), probes_[i].level,
                    static_cast<unsigned long long>(probes_[i].image));
      text += line;
    }
    ThrowIfError(WriteFileAtomic(options_.photodiode_path, text));
  }
}

// Swaps, timestamps the frame and records it; counts the refreshes it
// missed; paces the swaps at the nominal rate where they do not block.
double Runner::Swap(const Scene& scene) {
  double now = window_->SwapAndFinish();
  if (paced_ && last_swap_ >= 0) {
    const double due = last_swap_ + period_;
    if (now < due) {
      std::this_thread::sleep_for(std::chrono::duration<double>(due - now));
      now = glfwGetTime();
    }
  }
  const int missed =
      last_swap_ >= 0 ? DroppedFrames(now - last_swap_, period_) : 0;
  if (count_drops_) dropped_ += missed;
  last_swap_ = now;
  protocols::Frame frame;
  frame.run = session_ ? session_->run() : 0;
  frame.time_s = now - run_start_;
  frame.missed = missed;
  frame.trial = scene.trial;
  frame.content = scene.content;
  if (record_) frame.frame = record_->Add(frame);
  frames_.push_back(frame);
  if (!options_.photodiode_path.empty()) probes_.push_back(ReadProbe());
  glfwPollEvents();
  return now;
}

// The picture the display shows after the swap: the X server's (where
// the window is an X11 window), else the GL front buffer. Rows from the
// top.
Probe Runner::ReadProbe() const {
  Probe probe;
  if (fb_w_ <= 0 || fb_h_ <= 0) return probe;
  std::vector<uint8_t> rgb;
  if (!ReadWindowFromX11(window_->handle(), fb_w_, fb_h_, &rgb)) {
    std::vector<uint8_t> rgba(size_t(fb_w_) * size_t(fb_h_) * 4);
    glReadBuffer(GL_FRONT);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, fb_w_, fb_h_, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    glReadBuffer(GL_BACK);
    rgb.resize(size_t(fb_w_) * size_t(fb_h_) * 3);
    for (int y = 0; y < fb_h_; ++y) {
      for (int x = 0; x < fb_w_; ++x) {
        const size_t from = (size_t(fb_h_ - 1 - y) * size_t(fb_w_) + x) * 4;
        const size_t to = (size_t(y) * size_t(fb_w_) + x) * 3;
        for (int c = 0; c < 3; ++c) rgb[to + c] = rgba[from + c];
      }
    }
  }
  const int size = std::max(32, fb_h_ / 27);
  const int m = size / 2;
  if (m < fb_w_ && m < fb_h_) {
    probe.level = rgb[(size_t(m) * size_t(fb_w_) + size_t(m)) * 3];
  }
  uint64_t h = 1469598103934665603ull;
  for (int y = 0; y < fb_h_; ++y) {
    for (int x = y < size ? size : 0; x < fb_w_; ++x) {
      const uint8_t* p = &rgb[(size_t(y) * size_t(fb_w_) + size_t(x)) * 3];
      for (int c = 0; c < 3; ++c) {
        h ^= p[c];
        h *= 1099511628211ull;
      }
    }
  }
  probe.image = h;
  return probe;
}

void Runner::Draw(const Scene& scene) {
  window_->FramebufferSize(&fb_w_, &fb_h_);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  const DisplayProgram& p = *program_;
  p.Begin(fb_w_, fb_h_);
  p.Fill({0, 0, float(fb_w_), float(fb_h_)}, protocol_.display.background);
  const float cx = std::floor(fb_w_ * 0.5f), cy = std::floor(fb_h_ * 0.5f);
  if (scene.kind == Scene::Kind::kFixation) {
    const float arm = std::max(8.0f, std::round(fb_h_ / 60.0f));
    const float thick = std::max(2.0f, std::round(arm / 5));
    p.Fill({cx - arm, cy - thick / 2, 2 * arm, thick}, 0.0);
    p.Fill({cx - thick / 2, cy - arm, thick, 2 * arm}, 0.0);
  } else if (scene.kind == Scene::Kind::kStimuli) {
    for (int i = 0; i < scene.count; ++i) {
      const Shown& s = *scene.stimuli[i];
      p.Image(scene.rects[i], s.texture.get(), s.gray);
    }
  }
  p.End();
  if (scene.kind == Scene::Kind::kText) DrawText(scene);
  if (marker_) {
    const float size = float(std::max(32, fb_h_ / 27));
    p.Begin(fb_w_, fb_h_);
    p.FillLevel({0, 0, size, size}, MarkerLevel(scene.content, scene.trial));
    p.End();
  }
  std::string error;
  if (!gl::CheckGlError("drawing a frame", &error)) {
    throw std::runtime_error(error);
  }
}

void Runner::DrawText(const Scene& scene) {
  window_->NewImGuiFrame();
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
  window_->RenderImGui();
}

double Runner::ShowFrame(const Scene& scene) {
  Draw(scene);
  return Swap(scene);
}

// Looks at the keys pressed since `since` without taking response keys:
// the pause key or a closed window interrupt.
Runner::Poll Runner::PollInput(double since) {
  if (window_->ShouldClose()) return Poll::kClose;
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
  FlushRecord();
  Scene scene;
  scene.kind = Scene::Kind::kText;
  scene.content = FrameContent::kPause;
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
    if (window_->ShouldClose()) return true;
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
  FlushRecord();
  Scene scene;
  scene.kind = Scene::Kind::kText;
  scene.text = e.text;
  if (e.kind == EventKind::kBreak) {
    scene.content = FrameContent::kBreak;
    scene.title = "Break";
    scene.progress = true;
    scene.done = e.trials_done;
    scene.planned = e.trials_planned;
    std::printf("relief run: break after %d of %d trials\n", e.trials_done,
                e.trials_planned);
  } else if (e.kind == EventKind::kFinished) {
    scene.content = FrameContent::kEnd;
    scene.title = "Done";
    std::printf("relief run: end of the session\n");
  } else {
    scene.content = FrameContent::kInstructions;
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
  const Result<protocols::RenderedStimulus> rendered =
      stimulus_renderer_->Render(spec);
  if (!rendered.ok()) {
    throw std::runtime_error("cannot render stimulus " + hash + ": " +
                             rendered.status().message());
  }
  const stimuli::RenderResult& image = rendered->image;
  Shown shown;
  shown.width = image.width;
  shown.height = image.height;
  shown.gray = image.channels == 1;
  shown.contrast = rendered->statistics.contrast;
  shown.texture = gl::MakeTexture();
  glBindTexture(GL_TEXTURE_2D, shown.texture.get());
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, shown.gray ? GL_R32F : GL_RGB32F, image.width,
               image.height, 0, shown.gray ? GL_RED : GL_RGB, GL_FLOAT,
               image.pixels.data());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
  glBindTexture(GL_TEXTURE_2D, 0);
  if (std::string why; !gl::CheckGlError("uploading a stimulus", &why)) {
    throw std::runtime_error(why);
  }
  return cache_.emplace(hash, std::move(shown)).first->second;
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
  if (options_.model)
    return protocols::SimulatedWaitFrames(*options_.model, frames);
  return std::max(frames, 0);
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
  TrialShow show;
  show.trial = &trial;
  show.done = done;
  show.planned = planned;
  show.sequential = trial.layout == protocols::Layout::kSequential;
  const Shown& first = Prepare(trial.Interval(0));
  const Shown& second = Prepare(trial.Interval(1));
  const Shown& test = Prepare(trial.test);
  const Shown& reference = Prepare(trial.reference);
  for (int i = 0; i < 2; ++i) {
    show.codes[i] = GlfwKeyForName(trial.keys[static_cast<size_t>(i)]);
  }
  if (Simulated()) SimulateDecision(&show);
  MakeScenes(first, second, &show);
  if (!warned_fit_) WarnIfCut(show);

  dropped_ = 0;
  count_drops_ = false;
  keys_.clear();
  show.start = glfwGetTime();
  if (const std::optional<Outcome> o = ShowStimuli(&show)) return *o;
  std::optional<int> chosen;
  double response_at = 0;
  if (const std::optional<Outcome> o =
          AwaitResponse(show, &chosen, &response_at)) {
    return *o;
  }
  count_drops_ = false;
  RecordResponse(show, chosen, response_at, test.contrast, reference.contrast);
  return InterTrial(show);
}

// The simulated decision, as relief simulate makes it.
void Runner::SimulateDecision(TrialShow* show) {
  const Trial& trial = *show->trial;
  const protocols::SimulatedDecision decision = observer_->Decide(trial);
  const protocols::SimulatedResponseTiming answer =
      protocols::SimulatedResponse(*options_.model, trial.timing);
  show->simulated_rt = answer.response_time_s;
  if (!answer.times_out) {
    show->simulated_interval =
        decision.chose_test ? trial.test_interval : 1 - trial.test_interval;
  }
}

void Runner::MakeScenes(const Shown& first, const Shown& second,
                        TrialShow* show) const {
  auto tagged = [&](FrameContent content) {
    Scene scene;
    scene.content = content;
    scene.trial = show->trial->number;
    return scene;
  };
  show->fixation = tagged(FrameContent::kFixation);
  show->fixation.kind = Scene::Kind::kFixation;
  show->both = tagged(FrameContent::kSideBySide);
  show->both.stimuli[0] = &first;
  show->both.stimuli[1] = &second;
  Layout(-1, &show->both);
  show->one[0] = tagged(FrameContent::kInterval1);
  show->one[1] = tagged(FrameContent::kInterval2);
  for (int i = 0; i < 2; ++i) {
    show->one[i].stimuli[0] = i == 0 ? &first : &second;
    Layout(i, &show->one[i]);
  }
  show->isi = tagged(FrameContent::kIsi);
  show->blank = tagged(FrameContent::kBlank);
  show->iti = tagged(FrameContent::kIti);
}

// Warns (once per run) when a shown scene's stimuli do not fit the window.
void Runner::WarnIfCut(const TrialShow& show) {
  for (const Scene* scene : {&show.both, &show.one[0], &show.one[1]}) {
    if ((scene == &show.both) == show.sequential) continue;  // not shown
    for (int i = 0; i < scene->count; ++i) {
      const PixelRect& r = scene->rects[i];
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

// One frame of the trial: from its first swap on, missed frames count.
double Runner::TrialFrame(const Scene& scene) {
  const double t = ShowFrame(scene);
  count_drops_ = true;
  return t;
}

// The pause key or a closed window: kRepeat (resumed; the unrecorded trial
// is shown again) or kQuit.
std::optional<Runner::Outcome> Runner::Interrupted(const TrialShow& show) {
  const Poll poll = PollInput(show.start);
  if (poll == Poll::kNone) return std::nullopt;
  count_drops_ = false;
  if (poll == Poll::kClose || Pause(show.done, show.planned)) {
    return Outcome::kQuit;
  }
  return Outcome::kRepeat;
}

// The fixation, then both intervals (side by side: one frame of the two);
// sets the stimulus frames and the onsets.
std::optional<Runner::Outcome> Runner::ShowStimuli(TrialShow* show) {
  const protocols::TrialTiming& timing = show->trial->timing;
  const int fixation_frames = Wait(timing.fixation_frames);
  for (int f = 0; f < fixation_frames; ++f) {
    TrialFrame(show->fixation);
    if (auto o = Interrupted(*show)) return *o;
  }
  show->stimulus_frames = Wait(timing.stimulus_frames);  // 0: until key
  if (!show->sequential) {
    show->first_onset = TrialFrame(show->both);
    show->last_onset = show->first_onset;
    return std::nullopt;
  }
  show->first_onset = TrialFrame(show->one[0]);
  for (int f = 1; f < show->stimulus_frames; ++f) {
    if (auto o = Interrupted(*show)) return *o;
    TrialFrame(show->one[0]);
  }
  const int isi_frames = Wait(timing.isi_frames);
  for (int f = 0; f < isi_frames; ++f) {
    if (auto o = Interrupted(*show)) return *o;
    TrialFrame(show->isi);
  }
  if (auto o = Interrupted(*show)) return *o;
  show->last_onset = TrialFrame(show->one[1]);
  return std::nullopt;
}

// The response: keys pressed after the last interval's onset (or the
// simulated one), until one is chosen or the response times out.
std::optional<Runner::Outcome> Runner::AwaitResponse(const TrialShow& show,
                                                     std::optional<int>* chosen,
                                                     double* response_at) {
  const Scene& last = show.sequential ? show.one[1] : show.both;
  const int timeout_frames = Wait(show.trial->timing.response_timeout_frames);
  int after = 0;  // frames shown since the last onset
  while (true) {
    if (auto o = Interrupted(show)) return *o;
    if (Simulated()) {
      const double now = glfwGetTime();
      const bool due =
          Realtime() ? now - show.last_onset >= show.simulated_rt : after >= 1;
      if (show.simulated_interval && due) {
        *chosen = show.simulated_interval;
        *response_at = now;
      }
    } else {
      *chosen = ResponseInterval(show.codes, show.last_onset, response_at);
    }
    if (*chosen) break;
    if (timeout_frames > 0 && after >= timeout_frames) break;
    const bool showing =
        show.stimulus_frames == 0 || after + 1 < show.stimulus_frames;
    TrialFrame(showing ? last : show.blank);
    ++after;
  }
  return std::nullopt;
}

// Logs the trial (after its frames reach the disk); throws on a write
// error.
void Runner::RecordResponse(const TrialShow& show,
                            const std::optional<int>& chosen,
                            double response_at,
                            std::optional<double> test_contrast,
                            std::optional<double> reference_contrast) {
  const Trial& trial = *show.trial;
  protocols::Response response;
  if (chosen) {
    response.key = trial.keys[static_cast<size_t>(*chosen)];
    response.response_time_s = std::max(0.0, response_at - show.last_onset);
  }
  response.onset_s = show.first_onset - run_start_;
  response.dropped_frames = dropped_;
  response.test_contrast = test_contrast;
  response.reference_contrast = reference_contrast;
  // The trial's frames reach the disk before its log line.
  FlushRecord();
  const std::string error = session_->Record(response);
  if (!error.empty()) throw std::runtime_error(error);
  logged_.push_back(trial.number);
}

// The inter-trial interval; the trial is saved, so a pause here only delays
// the next one.
Runner::Outcome Runner::InterTrial(const TrialShow& show) {
  const double iti_start = glfwGetTime();
  const int iti_frames = Wait(show.trial->timing.iti_frames);
  for (int f = 0; f < iti_frames; ++f) {
    TrialFrame(show.iti);
    const Poll poll = PollInput(iti_start);
    if (poll == Poll::kClose) return Outcome::kQuit;
    if (poll == Poll::kPause && Pause(show.done + 1, show.planned)) {
      return Outcome::kQuit;
    }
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
  run_start_ = glfwGetTime();
  CheckSync();

  protocols::SessionOptions so = options_.session;
  so.renderer = window_->gl_description() +
                "; relief::stimuli_gl renderer, mapping version " +
                std::to_string(protocols::kStimulusMappingVersion);
  so.screen = window_->Describe() + ", transfer " + transfer_.Description();
  so.refresh_hz = refresh_hz_;
  so.timing = timing_;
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
  for (protocols::Frame& f : frames_) f.run = session.run();
  OpenRecord();
  if (sync_) ThrowIfError(session.AnnotateRun("sync_test", sync_->Json()));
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
      FinishRecord();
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
      FinishRecord();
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
