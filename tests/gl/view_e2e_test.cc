// relief view end to end, as a new user would run it, under Xvfb: the window
// opens on built-in textures, draws textured objects (its screenshot's views
// equal the CPU renders of the same views), responds to keys and mouse
// drags (the screenshot's commands show the changes), and exits with status
// 0 on Q, on Esc and when the window manager closes the window; without a
// display it exits 2 with one line.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "relief/stimuli/image_io.h"
#include "tests/e2e/x11_process.h"
#include "tests/stimuli/test_util.h"

// Last: Xlib defines macros (None, Bool, Status) that clash with gtest.
#include <X11/Xlib.h>

namespace relief {
namespace {

using namespace std::chrono_literals;
using testing::TempDir;

const std::string kRelief = std::string(RELIEF_BINARY_DIR) + "/relief";

int Xdo(Window w, const std::string& args) {
  const std::string cmd =
      "xdotool " + args + " >/dev/null 2>&1";  // the pointer selects focus
  (void)w;
  return std::system(cmd.c_str());
}

bool WaitForFile(const std::string& path, std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (std::filesystem::exists(path)) {
      std::this_thread::sleep_for(500ms);  // the rename is atomic; be safe
      return true;
    }
    std::this_thread::sleep_for(200ms);
  }
  return false;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The standard deviation of an image's values (0 for a blank image).
double Spread(const stimuli::ImageData& img) {
  double sum = 0, sum2 = 0;
  for (double v : img.values) {
    sum += v;
    sum2 += v * v;
  }
  const double n = double(img.values.size());
  return n > 0 ? std::sqrt(std::max(0.0, sum2 / n - (sum / n) * (sum / n))) : 0;
}

// The value of `flag` in the `side`-th "relief render" line of a
// screenshot's .txt file.
std::string FlagOf(const std::string& txt, int side, const std::string& flag) {
  std::istringstream in(txt);
  std::string line;
  int k = 0;
  while (std::getline(in, line)) {
    if (line.rfind("relief render", 0) != 0) continue;
    if (k++ != side) continue;
    const size_t at = line.find(" " + flag + " ");
    if (at == std::string::npos) return "";
    size_t b = at + flag.size() + 2, e = line.find(' ', b);
    std::string v = line.substr(b, e == std::string::npos ? e : e - b);
    if (!v.empty() && v.front() == '\'') v = v.substr(1, v.size() - 2);
    return v;
  }
  return "";
}

class ViewTest : public ::testing::Test {
 protected:
  void SetUp() override {
    display_ = XOpenDisplay(nullptr);
    ASSERT_NE(display_, nullptr) << "no X display: run under xvfb-run";
  }
  void TearDown() override {
    if (display_) XCloseDisplay(display_);
  }
  Display* display_ = nullptr;
};

TEST_F(ViewTest, DrawsRespondsAndQuits) {
  TempDir dir;
  const std::string shots = dir.File("shots");
  // The defaults, as a new user starts it: a 1600 x 900 window whose views
  // (588 pixels for the view's 2 units of height) magnify the 512-texel
  // texture, so that mip-mapping changes nothing there.
  e2e::ReliefProcess view({"view", "--screenshot-dir", shots},
                          dir.File("log.txt"));
  ASSERT_TRUE(view.started());
  const Window w = e2e::FindWindow(display_, "relief view", 90s);
  ASSERT_NE(w, 0u) << ReadText(dir.File("log.txt"));
  const std::string id = std::to_string(w);
  // Keyboard focus follows the pointer on a bare X server.
  Xdo(w, "mousemove --window " + id + " 1100 400");
  std::this_thread::sleep_for(2s);
  Xdo(w, "key p");
  const std::string first = shots + "/relief-view-0001";
  ASSERT_TRUE(WaitForFile(first + ".txt", 60s))
      << ReadText(dir.File("log.txt"));
  ASSERT_TRUE(WaitForFile(first + ".png", 5s));

  // The window draws: not blank, and each view equals the CPU render of the
  // same view.
  stimuli::ImageData window, left, cpu;
  std::string error;
  ASSERT_TRUE(stimuli::ReadImage(first + ".png", {}, &window, &error)) << error;
  EXPECT_EQ(window.width, 1600);
  EXPECT_EQ(window.height, 900);
  EXPECT_GT(Spread(window), 0.05);
  const std::string txt = ReadText(first + ".txt");
  EXPECT_EQ(FlagOf(txt, 0, "--object"), "sphere");
  EXPECT_EQ(FlagOf(txt, 0, "--mode"), "diffuse");
  EXPECT_EQ(FlagOf(txt, 1, "--mode"), "2.5d");
  {
    std::istringstream in(txt);
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("relief render", 0) != 0) continue;
      const auto r =
          testing::RunRelief(line.substr(std::string("relief ").size()));
      ASSERT_EQ(r.status, 0) << line << "\n" << r.err;
    }
  }
  for (const char* side : {"-left", "-right"}) {
    ASSERT_TRUE(stimuli::ReadImage(first + side + ".png", {}, &left, &error))
        << error;
    ASSERT_TRUE(stimuli::ReadImage(first + side + "-cpu.png", {}, &cpu, &error))
        << error;
    ASSERT_EQ(left.values.size(), cpu.values.size());
    EXPECT_GT(Spread(left), 0.05);
    size_t close = 0;
    for (size_t i = 0; i < left.values.size(); ++i) {
      close += std::abs(left.values[i] - cpu.values[i]) * 255 <= 1.0;
    }
    EXPECT_GE(double(close) / left.values.size(), 0.999) << side;
  }

  // Keys and mouse: torus (4), next left mode (M), s up twice (]), a left
  // drag (rotation) and a right drag (light).
  for (const char* key : {"4", "m", "bracketright", "bracketright"}) {
    Xdo(w, std::string("key ") + key);
    std::this_thread::sleep_for(300ms);
  }
  // Left view: x in [408, 996), y in [168, 756) of the 1600 x 900 window.
  Xdo(w, "mousemove --window " + id + " 600 400 mousedown 1");
  for (int i = 1; i <= 5; ++i) {
    Xdo(w, "mousemove --window " + id + " " + std::to_string(600 + 20 * i) +
               " " + std::to_string(400 + 10 * i));
    std::this_thread::sleep_for(200ms);
  }
  Xdo(w, "mouseup 1");
  Xdo(w, "mousemove --window " + id + " 800 300 mousedown 3");
  std::this_thread::sleep_for(300ms);
  Xdo(w, "mousemove --window " + id + " 850 250");
  std::this_thread::sleep_for(300ms);
  Xdo(w, "mouseup 3");
  std::this_thread::sleep_for(1s);
  Xdo(w, "key p");
  const std::string second = shots + "/relief-view-0002";
  ASSERT_TRUE(WaitForFile(second + ".txt", 60s));
  const std::string txt2 = ReadText(second + ".txt");
  EXPECT_EQ(FlagOf(txt2, 0, "--object"), "torus") << txt2;
  EXPECT_EQ(FlagOf(txt2, 0, "--mode"), "blackshot") << txt2;
  EXPECT_EQ(FlagOf(txt2, 1, "--s"), "0.11") << txt2;
  EXPECT_NE(FlagOf(txt2, 0, "--rotate"), "0,0") << txt2;
  EXPECT_NE(FlagOf(txt2, 0, "--theta"), "40") << txt2;
  ASSERT_TRUE(stimuli::ReadImage(second + ".png", {}, &window, &error));
  EXPECT_GT(Spread(window), 0.05);

  Xdo(w, "key q");
  EXPECT_EQ(view.Wait(60s), 0) << ReadText(dir.File("log.txt"));
}

TEST_F(ViewTest, EscapeAndWindowCloseExitCleanly) {
  TempDir dir;
  {
    e2e::ReliefProcess view({"view", "--window", "640x400", "--object", "mesh"},
                            dir.File("log1.txt"));
    const Window w = e2e::FindWindow(display_, "relief view", 90s);
    ASSERT_NE(w, 0u) << ReadText(dir.File("log1.txt"));
    Xdo(w, "mousemove --window " + std::to_string(w) + " 400 200");
    std::this_thread::sleep_for(2s);
    Xdo(w, "key Escape");
    EXPECT_EQ(view.Wait(60s), 0) << ReadText(dir.File("log1.txt"));
  }
  {
    e2e::ReliefProcess view(
        {"view", "--window", "640x400", "--object", "plane"},
        dir.File("log2.txt"));
    const Window w = e2e::FindWindow(display_, "relief view", 90s);
    ASSERT_NE(w, 0u) << ReadText(dir.File("log2.txt"));
    std::this_thread::sleep_for(2s);
    // What a window manager sends when the user closes the window.
    XEvent e{};
    e.xclient.type = ClientMessage;
    e.xclient.window = w;
    e.xclient.message_type = XInternAtom(display_, "WM_PROTOCOLS", False);
    e.xclient.format = 32;
    e.xclient.data.l[0] =
        long(XInternAtom(display_, "WM_DELETE_WINDOW", False));
    e.xclient.data.l[1] = CurrentTime;
    XSendEvent(display_, w, False, NoEventMask, &e);
    XFlush(display_);
    EXPECT_EQ(view.Wait(60s), 0) << ReadText(dir.File("log2.txt"));
  }
}

TEST(ViewNoDisplayTest, ExitsTwoWithOneLine) {
  const std::string cmd =
      "env -u DISPLAY -u WAYLAND_DISPLAY " + kRelief + " view 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[256];
  while (fgets(buf, sizeof buf, p)) out += buf;
  const int status = pclose(p);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2) << out;
  EXPECT_EQ(out.rfind("relief view: cannot open a window", 0), 0u) << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  // Bad flags: one line too.
  const auto r = testing::RunRelief("view --s 3");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  const auto m = testing::RunRelief("view --mesh /nonexistent/x.obj");
  EXPECT_EQ(m.status, 2);
  EXPECT_NE(m.err.find("x.obj"), std::string::npos) << m.err;
}

}  // namespace
}  // namespace relief
