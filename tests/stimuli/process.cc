#include "tests/stimuli/process.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

extern char** environ;

namespace relief::testing {

namespace {

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The test's environment with `options`' changes, as "NAME=VALUE" entries.
std::vector<std::string> ChildEnvironment(const ProcessOptions& options) {
  auto changed = [&](const std::string& entry) {
    const std::string name = entry.substr(0, entry.find('='));
    for (const auto& [n, v] : options.set_env) {
      if (n == name) return true;
    }
    return std::find(options.unset_env.begin(), options.unset_env.end(),
                     name) != options.unset_env.end();
  };
  std::vector<std::string> env;
  for (char** e = environ; *e != nullptr; ++e) {
    if (!changed(*e)) env.push_back(*e);
  }
  for (const auto& [name, value] : options.set_env) {
    if (std::find(options.unset_env.begin(), options.unset_env.end(), name) ==
        options.unset_env.end()) {
      env.push_back(name + "=" + value);
    }
  }
  return env;
}

std::vector<char*> Pointers(std::vector<std::string>& strings) {
  std::vector<char*> p;
  for (std::string& s : strings) p.push_back(s.data());
  p.push_back(nullptr);
  return p;
}

}  // namespace

std::string ReliefBinary() {
  return std::string(RELIEF_BINARY_DIR) + "/relief";
}

pid_t StartProcess(const std::vector<std::string>& argv,
                   const std::string& out_path, const std::string& err_path,
                   const ProcessOptions& options) {
  // Everything the child needs is made before fork: between fork and exec
  // it only calls async-signal-safe functions (other threads of the test
  // may hold the allocator's lock).
  std::vector<std::string> args = argv;
  std::vector<std::string> env = ChildEnvironment(options);
  std::vector<char*> arg_pointers = Pointers(args);
  std::vector<char*> env_pointers = Pointers(env);
  const pid_t pid = fork();
  if (pid == 0) {
    // The output files are named relative to the test's folder.
    const int out = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (!options.cwd.empty() && chdir(options.cwd.c_str()) != 0) _exit(126);
    if (options.null_stdin) {
      const int in = open("/dev/null", O_RDONLY);
      dup2(in, 0);
    }
    dup2(out, 1);
    dup2(err, 2);
    execvpe(arg_pointers[0], arg_pointers.data(), env_pointers.data());
    _exit(127);
  }
  return pid;
}

int WaitForExit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

ProcessResult RunProcess(const std::vector<std::string>& argv,
                         const std::string& dir,
                         const ProcessOptions& options) {
  const std::string out_path = dir + "/stdout.txt";
  const std::string err_path = dir + "/stderr.txt";
  const pid_t pid = StartProcess(argv, out_path, err_path, options);
  ProcessResult result;
  if (pid < 0) {
    result.err = "fork failed";
    return result;
  }
  if (options.kill_after.count() >= 0) {
    std::this_thread::sleep_for(options.kill_after);
    kill(pid, options.kill_signal);
  }
  result.status = WaitForExit(pid);
  result.out = ReadAll(out_path);
  result.err = ReadAll(err_path);
  return result;
}

std::string FileSizeLimit(int64_t bytes) {
  // POSIX sh counts ulimit -f in 512-byte blocks.
  return "trap '' XFSZ; ulimit -f " + std::to_string(bytes / 512) + "; ";
}

CommandResult RunRelief(const std::string& args,
                        const std::string& asan_options,
                        const std::string& shell_prefix) {
  static int counter = 0;
  const std::string base = std::filesystem::temp_directory_path() /
                           ("relief-cmd-" + std::to_string(::getpid()) + "-" +
                            std::to_string(counter++));
  std::string env;
  if (!asan_options.empty()) {
    const char* current = std::getenv("ASAN_OPTIONS");
    env = "ASAN_OPTIONS='" + std::string(current ? current : "") + ":" +
          asan_options + "' ";
  }
  // The output files are opened before the limit applies.
  const std::string cmd = "{ " + shell_prefix + env +
                          std::string(RELIEF_BINARY_DIR) + "/relief " + args +
                          "; } >" + base + ".out 2>" + base + ".err";
  const int raw = std::system(cmd.c_str());
  CommandResult r;
  if (WIFEXITED(raw)) {
    r.status = WEXITSTATUS(raw);
  } else if (WIFSIGNALED(raw)) {
    r.status = 128 + WTERMSIG(raw);
  }
  r.out = ReadAll(base + ".out");
  r.err = ReadAll(base + ".err");
  std::filesystem::remove(base + ".out");
  std::filesystem::remove(base + ".err");
  return r;
}

}  // namespace relief::testing
