// relief analyse INPUT... --out DIR (docs/ANALYSIS.md).
#include <signal.h>
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "app/version.h"
#include "command.h"
#include "progress.h"
#include "relief/analysis/analyse.h"
#include "relief/analysis/analyse_arguments.h"
#include "relief/base/format.h"

namespace relief::app {
namespace {

namespace an = relief::analysis;

// --- SIGINT: the first one asks the analysis to stop and write what it has
// (exit 130); a second one kills as usual.

std::atomic<bool> g_cancel{false};

extern "C" void OnInterrupt(int) { g_cancel.store(true); }

class InterruptHandler {
 public:
  InterruptHandler() {
    struct sigaction action {};
    action.sa_handler = OnInterrupt;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESETHAND;
    sigaction(SIGINT, &action, &old_);
  }
  ~InterruptHandler() { sigaction(SIGINT, &old_, nullptr); }
  InterruptHandler(const InterruptHandler&) = delete;
  InterruptHandler& operator=(const InterruptHandler&) = delete;

 private:
  struct sigaction old_ {};
};

// The command line as typed (from /proc/self/cmdline), arguments with
// spaces or quotes single-quoted.
std::string CommandLine() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::string raw((std::istreambuf_iterator<char>(in)),
                  std::istreambuf_iterator<char>());
  std::string out;
  size_t start = 0;
  while (start < raw.size()) {
    size_t end = raw.find('\0', start);
    if (end == std::string::npos) end = raw.size();
    std::string arg = raw.substr(start, end - start);
    const bool quote =
        arg.empty() || arg.find_first_of(" \t'\"$\\*?") != std::string::npos;
    if (quote) {
      std::string q = "'";
      for (char c : arg)
        q += c == '\'' ? std::string("'\\''") : std::string(1, c);
      arg = q + "'";
    }
    out += (out.empty() ? "" : " ") + arg;
    start = end + 1;
  }
  return out;
}

std::string NowUtc() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

int Run(an::AnalyseArguments f, const CLI::App& app) {
  // Which flags were typed: those that would do nothing are refused.
  for (const CLI::Option* option : app.get_options()) {
    if (option->count() == 0) continue;
    for (const std::string& name : option->get_lnames()) {
      f.given.insert("--" + name);
    }
  }
  Result<an::AnalysisOptions> options = an::MakeAnalysisOptions(f);
  if (!options.ok()) throw UsageError(options.status().message());
  an::AnalysisOptions& o = *options;
  o.provenance.software = std::string("relief ") + kVersion;
  o.provenance.command_line = CommandLine();
  o.provenance.started = NowUtc();
  o.cancel = &g_cancel;
  ProgressBar bar("relief analyse: bootstrap");
  const auto start = std::chrono::steady_clock::now();
  if (bar.active()) {
    o.progress = [&](int64_t done, int64_t total) {
      const double elapsed = std::chrono::duration<double>(
                                 std::chrono::steady_clock::now() - start)
                                 .count();
      bar.Update(static_cast<int>(done), static_cast<int>(total), elapsed);
    };
  }
  an::AnalysisSummary summary;
  Status status;
  {
    InterruptHandler interrupts;
    status = an::RunAnalysis(o, &summary);
  }
  bar.Finish();
  if (status.code() == StatusCode::kCancelled) {
    std::fprintf(stderr, "relief analyse: %s; written to %s\n",
                 status.message().c_str(), o.out_dir.c_str());
    return status.ExitCode();
  }
  if (status.code() == StatusCode::kInvalidInput) {
    throw UsageError(status.message());
  }
  if (!status.ok()) {
    std::fprintf(stderr, "relief analyse: %s\n", status.message().c_str());
    return status.ExitCode();
  }
  std::fputs(summary.BriefReport().c_str(), stdout);
  std::printf("wrote %zu files to %s\n", summary.files_written.size(),
              o.out_dir.c_str());
  return 0;
}

// The flags of `relief analyse` by what they set, in the order --help
// lists them.

// What is read: the inputs, their columns and limits.
void AddDataOptions(CLI::App* app, an::AnalyseArguments* flags) {
  app->add_option("inputs", flags->inputs,
                  "trial logs (files or folders of *_beh.tsv; PsychoPy or "
                  "jsPsych CSV/JSON with --correct or --response), aggregated "
                  "tables (x, n, k) or paired tables (a, b, a_wins, b_wins)")
      ->required();
  app->add_option("--out", flags->out, "output folder")->required();
  app->add_option("--input-kind", flags->input_kind,
                  "auto (from the header), trials, aggregated or paired")
      ->capture_default_str();
  app->add_option("--x", flags->x,
                  "the stimulus-level column of trial data (tables of counts: "
                  "x, or this column)")
      ->capture_default_str();
  app->add_option("--by", flags->by,
                  "condition columns, fitted apart (theta_deg is always one), "
                  "comma-separated; a table of counts must name every extra "
                  "column here")
      ->delimiter(',');
  app->add_option("--response", flags->response,
                  "trial data: COL (1/0, true/false) or COL=VALUE (VALUE "
                  "means the test was chosen) instead of chose_test");
  app->add_option("--correct", flags->correct,
                  "accuracy-coded two-alternative data: the column that says "
                  "the answer was correct (1/0, true/false)");
  app->add_option("--observer", flags->observer,
                  "the observer column (default: participant_id, observer, "
                  "participant or subject, else the file name)");
  app->add_option("--theta", flags->theta,
                  "the illumination-angle column, degrees in [0, 180]")
      ->capture_default_str();
  app->add_option("--max-input-mib", flags->max_input_mib,
                  "the largest input file read, MiB")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
}

// The psychometric model: family, guess and lapse rates, models across
// angle, overdispersion, prior.
void AddModelOptions(CLI::App* app, an::AnalyseArguments* flags) {
  app->add_option("--family", flags->family,
                  "normal, logistic, weibull or gumbel (default: weibull for "
                  "trial logs, normal for tables)");
  app->add_option("--guess", flags->guess,
                  "guess rate: VALUE or free (default: 0.5 for trial logs, 0 "
                  "for tables)");
  app->add_option("--guess-bounds", flags->guess_bounds,
                  "bounds of a free guess rate: LOWER,UPPER (needs --guess "
                  "free)")
      ->delimiter(',')
      ->capture_default_str();
  app->add_option("--lapse", flags->lapse,
                  "lapse rate: VALUE or free (default: free for trial logs, "
                  "0 for tables)");
  app->add_option("--lapse-bounds", flags->lapse_bounds,
                  "bounds of a free lapse rate: LOWER,UPPER (needs --lapse "
                  "free)")
      ->delimiter(',')
      ->capture_default_str();
  app->add_option("--model", flags->models,
                  "models across angle: independent, shared, tanpower or all "
                  "(comma-separated); hierarchical (or population): the "
                  "tan-power law across observers with random effects on "
                  "log kappa and k (alone, it also fits independent)")
      ->delimiter(',')
      ->capture_default_str();
  app->add_option("--overdispersion", flags->overdispersion,
                  "none or beta-binomial")
      ->capture_default_str();
  app->add_option("--prior", flags->prior,
                  "none (maximum likelihood), default (psignifit-style priors "
                  "from the tested levels: maximum a posteriori and posterior "
                  "intervals) or a prior file FILE.toml")
      ->capture_default_str();
}

// Intervals and the bootstrap.
void AddIntervalOptions(CLI::App* app, an::AnalyseArguments* flags) {
  app->add_option("--intervals", flags->intervals,
                  "profile (profile-likelihood, or posterior with a prior, "
                  "for threshold, slope, kappa, k) or wald only")
      ->capture_default_str();
  app->add_option("--bootstrap", flags->bootstrap,
                  "bootstrap replicates (0: none); percentile and BCa "
                  "intervals")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000000));
  app->add_option("--bootstrap-kind", flags->bootstrap_kind,
                  "parametric (from the fitted curves) or nonparametric "
                  "(trials resampled within each condition)")
      ->capture_default_str();
  app->add_option("--seed", flags->seed, "bootstrap seed")
      ->capture_default_str();
  app->add_option("--threads", flags->threads,
                  "bootstrap worker threads (0: all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  app->add_option("--ci", flags->ci, "interval level in (0, 1)")
      ->capture_default_str();
  app->add_option(
         "--criterion", flags->criteria,
         "extra thresholds: x where F = C, comma-separated C in (0, 1)")
      ->delimiter(',');
}

// The population (hierarchical) model.
void AddPopulationOptions(CLI::App* app, an::AnalyseArguments* flags) {
  app->add_option("--random-effects", flags->random_effects,
                  "population model: correlated (bivariate normal log kappa "
                  "and k, the default) or independent");
  app->add_option("--population-spread", flags->population_spread,
                  "population model: shared (one spread, the default) or "
                  "observer (each its own)");
  app->add_option("--quadrature-points", flags->quadrature_points,
                  "population model: Gauss-Hermite nodes per random effect, "
                  "3 to 25 (default 7)");
}

}  // namespace

Command AddAnalyseCommand(CLI::App& parent) {
  auto flags = std::make_shared<an::AnalyseArguments>();
  Command command;
  CLI::App* app = parent.add_subcommand(
      "analyse",
      "Psychometric fits across s and illumination angle (maximum likelihood "
      "or, with --prior, maximum a posteriori), profile-likelihood and "
      "bootstrap intervals, paired-comparison scaling, plots and a "
      "self-contained report (docs/ANALYSIS.md). Ctrl-C stops a long run and "
      "writes the estimates computed so far (exit 130).");
  AddDataOptions(app, flags.get());
  AddModelOptions(app, flags.get());
  AddIntervalOptions(app, flags.get());
  app->add_option("--scaling", flags->scaling,
                  "paired comparisons: thurstone, bradley-terry "
                  "(comma-separated)")
      ->delimiter(',')
      ->capture_default_str();
  app->add_flag_callback(
      "--no-plots", [flags] { flags->plots = false; }, "write no plots");
  AddPopulationOptions(app, flags.get());
  command.app = app;
  command.run = [flags, app]() { return Run(*flags, *app); };
  return command;
}

}  // namespace relief::app
