// relief check-timing LOG...: a session's per-frame record held against its
// trial log and protocol (relief/protocols/frame_record.h).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "command.h"
#include "relief/protocols/frame_record.h"

namespace relief::app {
namespace {

struct CheckTimingFlags {
  std::vector<std::string> inputs;
};

// The trial logs named or found (recursively, with a frame record beside
// them) under folders.
std::vector<std::string> Logs(const std::vector<std::string>& inputs) {
  namespace fs = std::filesystem;
  std::vector<std::string> logs;
  for (const std::string& input : inputs) {
    std::error_code ec;
    if (!fs::is_directory(input, ec)) {
      logs.push_back(input);
      continue;
    }
    std::vector<std::string> found;
    for (auto it = fs::recursive_directory_iterator(input, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
      const std::string path = it->path().string();
      const std::string tail = "_beh.tsv";
      if (path.size() > tail.size() &&
          path.compare(path.size() - tail.size(), tail.size(), tail) == 0 &&
          fs::exists(path.substr(0, path.size() - tail.size()) + "_frames.tsv",
                     ec)) {
        found.push_back(path);
      }
    }
    if (found.empty()) {
      throw UsageError(input + ": no trial log with a frame record under it");
    }
    std::sort(found.begin(), found.end());
    logs.insert(logs.end(), found.begin(), found.end());
  }
  return logs;
}

int Run(const CheckTimingFlags& flags) {
  int failed = 0;
  std::string first;
  const std::vector<std::string> logs = Logs(flags.inputs);
  for (const std::string& log : logs) {
    const Result<protocols::TimingCheck> check =
        protocols::CheckSessionTiming(log);
    if (!check.ok()) throw UsageError(check.status().message());
    std::printf("%s:\n%s", log.c_str(), check->Report().c_str());
    if (!check->ok()) {
      ++failed;
      if (first.empty()) first = log + ": " + check->problems.front();
    }
  }
  std::fflush(stdout);
  if (failed > 0) {
    throw UsageError(
        std::to_string(failed) + " of " + std::to_string(logs.size()) +
        " frame records do not support their logs; first: " + first);
  }
  return 0;
}

}  // namespace

Command AddCheckTimingCommand(CLI::App& parent) {
  auto flags = std::make_shared<CheckTimingFlags>();
  CLI::App* app = parent.add_subcommand(
      "check-timing",
      "Check relief run's per-frame record (_frames.tsv) against the trial "
      "log and the protocol: the record is whole, each trial's fixation, "
      "intervals, ISI and ITI lasted the frames the protocol asks at the "
      "run's refresh rate, its first stimulus frame is at the logged onset, "
      "and its missed refreshes are the logged dropped_frames");
  app->add_option("LOG", flags->inputs,
                  "Trial logs (*_beh.tsv) or folders searched for those with "
                  "a frame record beside them")
      ->required();
  app->footer(
      "Prints each record's figures per run (frames, measured refresh rate, "
      "interval SD, missed refreshes) and the problems found.\n"
      "Exit status: 0 when every record supports its log; 2 when one does "
      "not (one line naming the first problem) or for bad input; 1 for an "
      "internal failure.");
  return {app, [flags] { return Run(*flags); }};
}

}  // namespace relief::app
