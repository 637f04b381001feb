// End-to-end test helpers shared by the GUI tests (relief view, relief run)
// under Xvfb: a relief process started and ended by the test, and the X
// window it opens.
#ifndef RELIEF_TESTS_E2E_X11_PROCESS_H_
#define RELIEF_TESTS_E2E_X11_PROCESS_H_

#include <sys/types.h>

#include <chrono>
#include <string>
#include <vector>

// Last: Xlib defines macros (None, Bool, Status) that clash with gtest.
#include <X11/Xlib.h>

namespace relief::e2e {

/// A `relief ARGS...` process, stdout and stderr to `log`, ended only by the
/// test (through its own pid; SIGKILL on destruction if still running).
class ReliefProcess {
 public:
  ReliefProcess(const std::vector<std::string>& args, const std::string& log);
  ~ReliefProcess();
  ReliefProcess(const ReliefProcess&) = delete;
  ReliefProcess& operator=(const ReliefProcess&) = delete;

  bool started() const { return pid_ > 0; }
  /// What the process wrote so far.
  std::string Log() const;
  /// Waits until the log holds `text` `count` times.
  bool WaitFor(const std::string& text, int count = 1,
               std::chrono::seconds timeout = std::chrono::seconds(60));
  /// The exit status (128 + signal when killed), or -1 if it did not exit
  /// within `timeout`.
  int Wait(std::chrono::seconds timeout);

 private:
  std::string log_;
  pid_t pid_ = -1;
  bool exited_ = false;
};

/// The viewable top-level window titled `title`, waited for; 0 if none
/// appeared within `timeout`.
Window FindWindow(Display* d, const std::string& title,
                  std::chrono::seconds timeout);

}  // namespace relief::e2e

#endif  // RELIEF_TESTS_E2E_X11_PROCESS_H_
