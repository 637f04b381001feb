// Running programs from the tests (the relief executable above all): start
// a process with its stdout and stderr in files, wait for it, kill it at a
// moment, run it through the shell. Part of relief_test_util, which every
// test folder links.
#ifndef RELIEF_TESTS_STIMULI_PROCESS_H_
#define RELIEF_TESTS_STIMULI_PROCESS_H_

#include <signal.h>
#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace relief::testing {

/// The relief executable of this build tree (RELIEF_BINARY_DIR/relief).
std::string ReliefBinary();

/// How StartProcess and RunProcess start a child.
struct ProcessOptions {
  /// The folder the child runs in; empty: the test's own.
  std::string cwd;
  /// Variables set in the child's environment (name, value), then those
  /// removed from it.
  std::vector<std::pair<std::string, std::string>> set_env;
  std::vector<std::string> unset_env;
  /// Standard input from /dev/null instead of the test's.
  bool null_stdin = false;
  /// RunProcess only: when not negative, `kill_signal` is sent this long
  /// after the start (if the child is still running).
  std::chrono::microseconds kill_after{-1};
  int kill_signal = SIGKILL;
};

/// Starts `argv` (argv[0] a path, or a name looked up in the test's PATH,
/// not in a PATH of `options.set_env`) with its stdout and stderr written
/// to the files `out_path` and `err_path` (created or truncated). Returns
/// the child's pid, to be waited for with WaitForExit (-1 when fork
/// fails); a child that cannot execute argv[0] exits with 127 (126 when it
/// cannot enter `options.cwd`).
pid_t StartProcess(const std::vector<std::string>& argv,
                   const std::string& out_path, const std::string& err_path,
                   const ProcessOptions& options = {});

/// Waits for the child `pid`: its exit status, or -N when signal N ended it.
int WaitForExit(pid_t pid);

/// What a finished process left.
struct ProcessResult {
  int status = -1;  // exit status; -N when signal N ended it
  std::string out;  // stdout
  std::string err;  // stderr
};

/// Runs `argv` to its end (StartProcess, then WaitForExit), its output
/// going through the files stdout.txt and stderr.txt in the folder `dir`
/// (which are left there, replaced by the next run in `dir`).
ProcessResult RunProcess(const std::vector<std::string>& argv,
                         const std::string& dir,
                         const ProcessOptions& options = {});

struct CommandResult {
  int status = -1;  // exit status, or 128 + signal
  std::string out;  // stdout
  std::string err;  // stderr
};
/// Runs the relief binary through the shell with `args` (shell-quoted by
/// the caller); `asan_options` is appended to ASAN_OPTIONS for that process
/// (no effect outside sanitizer builds); `shell_prefix` runs first in the
/// same shell (e.g. "VAR=1 " or limits: see FileSizeLimit).
CommandResult RunRelief(const std::string& args,
                        const std::string& asan_options = "",
                        const std::string& shell_prefix = "");

/// A shell prefix for RunRelief that makes every write past `bytes` (in
/// each file) fail with EFBIG, as a full disk would: `ulimit -f` with
/// SIGXFSZ ignored, so the process sees the error instead of a signal.
/// Needs no privileges.
std::string FileSizeLimit(int64_t bytes);

}  // namespace relief::testing

#endif  // RELIEF_TESTS_STIMULI_PROCESS_H_
