// A one-line progress bar on stderr: count, rate and time left. It draws
// only when stderr is a terminal (and TERM is not "dumb"), so that logs and
// pipes stay quiet.
#ifndef RELIEF_APP_PROGRESS_H_
#define RELIEF_APP_PROGRESS_H_

#include <string>

namespace relief::app {

class ProgressBar {
 public:
  /// `label` starts the line (e.g. "rendering").
  explicit ProgressBar(std::string label);
  /// Finish().
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// Redraws with `done` of `total` after `elapsed_s` seconds (at most 10
  /// times a second, and whenever done reaches total).
  void Update(int done, int total, double elapsed_s);
  /// Clears the line (once).
  void Finish();
  /// Whether it draws at all.
  bool active() const { return active_; }

  /// The line for `done` of `total` after `elapsed_s`, `width` columns:
  /// "LABEL [#####.....] 12/28 5.3/s 0:03 left" (the rate and time left
  /// once something is done). For tests.
  static std::string Line(const std::string& label, int done, int total,
                          double elapsed_s, int width);

 private:
  std::string label_;
  bool active_ = false;
  bool drawn_ = false;
  double last_draw_s_ = -1;
};

}  // namespace relief::app

#endif  // RELIEF_APP_PROGRESS_H_
