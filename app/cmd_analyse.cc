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
#include "relief/base/format.h"

namespace relief::app {
namespace {

namespace an = relief::analysis;

struct AnalyseFlags {
  std::vector<std::string> inputs;
  std::string out;
  std::string input_kind = "auto";
  std::string x = "s";
  std::vector<std::string> by;
  std::string family;  // empty: the input kind's default
  std::string guess;   // empty: the input kind's default
  std::string lapse;
  std::vector<double> guess_bounds = {0.0, 0.5};
  std::vector<double> lapse_bounds = {0.0, 0.06};
  std::vector<std::string> models = {"independent", "shared", "tanpower"};
  std::string overdispersion = "none";
  std::string prior = "none";
  std::string intervals = "profile";
  int bootstrap = 0;
  std::string bootstrap_kind = "parametric";
  std::uint64_t seed = 1;
  int threads = 0;
  double ci = 0.95;
  std::vector<double> criteria;
  std::vector<std::string> scaling = {"bradley-terry", "thurstone"};
  bool no_plots = false;
  // Input column mapping and limits (docs/ANALYSIS.md, "Inputs").
  std::string response;  // COL[=VALUE]
  std::string correct;
  std::string observer;
  std::string theta = "theta_deg";
  int max_input_mib = 16;
  // The population model (--model hierarchical); empty / -1: not given.
  std::string random_effects;
  std::string population_spread;
  int quadrature_points = -1;
};

// The input mapping flags into the reader's options.
void ApplyInputFlags(const AnalyseFlags& f, an::InputOptions* input) {
  if (!f.response.empty()) {
    const Status s = an::ParseResponseMapping(f.response, input);
    if (!s.ok()) throw UsageError(s.message());
  }
  input->correct_column = f.correct;
  input->observer_column = f.observer;
  input->theta_column = f.theta;
  input->limits.max_file_bytes = int64_t{f.max_input_mib} << 20;
}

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

double ParseValue(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size()) {
    throw UsageError(flag + ": '" + text + "' is neither a number nor 'free'");
  }
  return v;
}

std::optional<an::RateOption> Rate(const std::string& flag,
                                   const std::string& text,
                                   const std::vector<double>& bounds,
                                   bool bounds_given) {
  if (bounds.size() != 2) {
    throw UsageError(flag + "-bounds takes two values: LOWER,UPPER");
  }
  if (bounds_given && text != "free") {
    throw UsageError(flag + "-bounds does nothing without " + flag + " free");
  }
  if (!(bounds[0] <= bounds[1])) {
    throw UsageError(flag + "-bounds " + FormatShortest(bounds[0]) + "," +
                     FormatShortest(bounds[1]) +
                     ": LOWER must not exceed UPPER");
  }
  if (text.empty()) return std::nullopt;
  an::RateOption r;
  r.lower = bounds[0];
  r.upper = bounds[1];
  if (text == "free") {
    r.free = true;
    r.value = bounds[0];
  } else {
    r.value = ParseValue(flag, text);
  }
  return r;
}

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

int Run(const AnalyseFlags& f, const CLI::App& app) {
  auto given = [&](const char* name) { return app.count(name) > 0; };
  an::AnalysisOptions o;
  o.inputs = f.inputs;
  o.out_dir = f.out;
  const auto kind = an::ParseInputKind(f.input_kind);
  if (!kind)
    throw UsageError("--input-kind: unknown kind '" + f.input_kind + "'");
  o.input.kind = *kind;
  o.input.x_column = f.x;
  o.input.by = f.by;
  ApplyInputFlags(f, &o.input);
  if (!f.family.empty()) {
    const auto family = an::ParseFamily(f.family);
    if (!family) {
      throw UsageError("--family: unknown family '" + f.family + "'");
    }
    o.family = *family;
  }
  o.guess = Rate("--guess", f.guess, f.guess_bounds, given("--guess-bounds"));
  o.lapse = Rate("--lapse", f.lapse, f.lapse_bounds, given("--lapse-bounds"));
  o.fit.models.clear();
  for (const std::string& m : f.models) {
    if (m == "hierarchical" || m == "population") {
      o.population = an::PopulationOptions();
      continue;
    }
    if (m == "all") {
      o.fit.models = {an::ThetaModel::kIndependent, an::ThetaModel::kShared,
                      an::ThetaModel::kTanPower};
      continue;
    }
    const auto model = an::ParseThetaModel(m);
    if (!model) throw UsageError("--model: unknown model '" + m + "'");
    o.fit.models.push_back(*model);
  }
  // The population model: its flags, and the independent fits it plots
  // beside it when it is the only model asked for.
  if (o.population) {
    if (o.fit.models.empty()) o.fit.models = {an::ThetaModel::kIndependent};
    if (!f.random_effects.empty()) {
      const auto form = an::ParseRandomEffectsForm(f.random_effects);
      if (!form) {
        throw UsageError(
            "--random-effects: expected correlated or "
            "independent, not '" +
            f.random_effects + "'");
      }
      o.population->random_effects = *form;
    }
    if (!f.population_spread.empty()) {
      const auto spread = an::ParsePopulationSpread(f.population_spread);
      if (!spread) {
        throw UsageError(
            "--population-spread: expected observer or shared, "
            "not '" +
            f.population_spread + "'");
      }
      o.population->spread = *spread;
    }
    if (f.quadrature_points != -1) {
      o.population->quadrature_points = f.quadrature_points;
    }
  } else if (!f.random_effects.empty() || !f.population_spread.empty() ||
             f.quadrature_points != -1) {
    throw UsageError(
        "--random-effects, --population-spread and --quadrature-points "
        "belong to the population model: add --model hierarchical");
  }
  if (f.overdispersion != "none" && f.overdispersion != "beta-binomial") {
    throw UsageError("--overdispersion: expected none or beta-binomial");
  }
  o.fit.beta_binomial = f.overdispersion == "beta-binomial";
  const Result<an::PriorOptions> prior = an::ParsePriorOption(f.prior);
  if (!prior.ok()) throw UsageError("--prior: " + prior.status().message());
  o.fit.prior = *prior;
  if (f.intervals != "profile" && f.intervals != "wald") {
    throw UsageError("--intervals: expected profile or wald");
  }
  o.fit.profile = f.intervals == "profile";
  if (f.bootstrap == 0) {
    for (const char* flag : {"--seed", "--bootstrap-kind", "--threads"}) {
      if (given(flag)) {
        throw UsageError(std::string(flag) +
                         " does nothing without --bootstrap N (N > 0)");
      }
    }
  }
  const auto bkind = an::ParseBootstrapKind(f.bootstrap_kind);
  if (!bkind) {
    throw UsageError("--bootstrap-kind: expected parametric or nonparametric");
  }
  o.fit.bootstrap = f.bootstrap;
  o.fit.bootstrap_kind = *bkind;
  o.fit.seed = f.seed;
  o.fit.threads = f.threads;
  o.fit.ci_level = f.ci;
  o.fit.criteria = f.criteria;
  o.scaling.clear();
  for (const std::string& s : f.scaling) {
    const auto method = an::ParseScalingMethod(s);
    if (!method) throw UsageError("--scaling: unknown method '" + s + "'");
    o.scaling.push_back(*method);
  }
  o.scaling_given = given("--scaling");
  for (const char* flag :
       {"--family", "--model", "--prior", "--guess", "--lapse",
        "--guess-bounds", "--lapse-bounds", "--overdispersion", "--criterion",
        "--bootstrap-kind", "--intervals"}) {
    o.psychometric_given = o.psychometric_given || given(flag);
  }
  o.plots = !f.no_plots;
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

}  // namespace

Command AddAnalyseCommand(CLI::App& parent) {
  auto flags = std::make_shared<AnalyseFlags>();
  Command command;
  CLI::App* app = parent.add_subcommand(
      "analyse",
      "Psychometric fits across s and illumination angle (maximum likelihood "
      "or, with --prior, maximum a posteriori), profile-likelihood and "
      "bootstrap intervals, paired-comparison scaling, plots and a "
      "self-contained report (docs/ANALYSIS.md). Ctrl-C stops a long run and "
      "writes the estimates computed so far (exit 130).");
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
  app->add_option("--scaling", flags->scaling,
                  "paired comparisons: thurstone, bradley-terry "
                  "(comma-separated)")
      ->delimiter(',')
      ->capture_default_str();
  app->add_flag("--no-plots", flags->no_plots, "write no plots");
  app->add_option("--random-effects", flags->random_effects,
                  "population model: correlated (bivariate normal log kappa "
                  "and k, the default) or independent");
  app->add_option("--population-spread", flags->population_spread,
                  "population model: shared (one spread, the default) or "
                  "observer (each its own)");
  app->add_option("--quadrature-points", flags->quadrature_points,
                  "population model: Gauss-Hermite nodes per random effect, "
                  "3 to 25 (default 7)");
  command.app = app;
  command.run = [flags, app]() { return Run(*flags, *app); };
  return command;
}

}  // namespace relief::app
