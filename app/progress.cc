#include "progress.h"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace relief::app {

namespace {

int TerminalWidth() {
  winsize ws{};
  if (::ioctl(STDERR_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0) {
    return ws.ws_col;
  }
  return 80;
}

std::string Duration(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  char buf[32];
  if (s >= 3600) {
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60,
                  s % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%ld:%02ld", s / 60, s % 60);
  }
  return buf;
}

}  // namespace

ProgressBar::ProgressBar(std::string label) : label_(std::move(label)) {
  const char* term = std::getenv("TERM");
  active_ = ::isatty(STDERR_FILENO) == 1 &&
            !(term != nullptr && std::strcmp(term, "dumb") == 0);
}

ProgressBar::~ProgressBar() { Finish(); }

std::string ProgressBar::Line(const std::string& label, int done, int total,
                              double elapsed_s, int width) {
  char counts[96];
  std::string tail;
  std::snprintf(counts, sizeof counts, " %d/%d", done, total);
  tail = counts;
  if (done > 0 && elapsed_s > 0) {
    const double rate = done / elapsed_s;
    char buf[64];
    std::snprintf(buf, sizeof buf, rate >= 10 ? " %.0f/s" : " %.1f/s", rate);
    tail += buf;
    if (done < total) {
      tail.push_back(' ');
      tail.append(Duration((total - done) / rate));
      tail.append(" left");
    }
  }
  const int bar = std::clamp(
      width - 4 - static_cast<int>(label.size() + tail.size()), 0, 40);
  std::string line = label;
  if (bar >= 5) {
    const int filled =
        total > 0 ? static_cast<int>(static_cast<long long>(bar) * done / total)
                  : bar;
    line.append(" [");
    line.append(static_cast<size_t>(filled), '#');
    line.append(static_cast<size_t>(bar - filled), '.');
    line.push_back(']');
  }
  line += tail;
  return line;
}

void ProgressBar::Update(int done, int total, double elapsed_s) {
  if (!active_) return;
  if (done < total && last_draw_s_ >= 0 && elapsed_s - last_draw_s_ < 0.1) {
    return;
  }
  last_draw_s_ = elapsed_s;
  const int width = TerminalWidth();
  const std::string line = Line(label_, done, total, elapsed_s, width);
  std::fprintf(stderr, "\r%s\x1b[K", line.c_str());
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressBar::Finish() {
  if (active_ && drawn_) {
    std::fprintf(stderr, "\r\x1b[K");
    std::fflush(stderr);
  }
  drawn_ = false;
}

}  // namespace relief::app
