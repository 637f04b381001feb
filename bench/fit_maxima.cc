// Does every fit reach the maximum? The corpus of
// tests/analysis/max_reference.h (SETS data sets per design) fitted by
// FitPsychometric and compared with the dense-grid reference maximum:
// per design, how many fits stop more than 1e-6 (and 1e-3) short of it and
// by how much at worst. docs/ANALYSIS.md "Reaching the maximum".
//
//   relief_fit_maxima [SETS] [THREADS]     (defaults 200 and 2)
//
// FIT_MAXIMA_DESIGN=protocol-normal keeps one design, FIT_MAXIMA_MODEL=
// tanpower (or independent) one model, FIT_MAXIMA_INDEX=N one data set of
// each design; FIT_MAXIMA_VERBOSE=1 prints every
// short fit with its data.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <thread>

#include "relief/analysis/psychometric_fit.h"
#include "tests/analysis/max_reference.h"

namespace ref = relief::analysis::reference;
using namespace relief::analysis;

namespace {

struct Tally {
  int fits = 0;
  int short6 = 0;  // more than 1e-6 below the reference
  int short3 = 0;  // more than 1e-3 below
  double worst = 0.0;
  int better = 0;  // above the reference by more than 1e-6
};

// The tallies by "design model", shared by the worker threads.
class Tallies {
 public:
  void Record(const std::string& key, double fit, double best) {
    std::lock_guard<std::mutex> lock(mu_);
    Tally& t = tallies_[key];
    ++t.fits;
    const double gap = best - fit;
    if (gap > 1e-6) ++t.short6;
    if (gap > 1e-3) ++t.short3;
    if (gap < -1e-6) ++t.better;
    t.worst = std::max(t.worst, gap);
  }
  std::mutex& mu() { return mu_; }
  const std::map<std::string, Tally>& tallies() const { return tallies_; }

 private:
  std::mutex mu_;
  std::map<std::string, Tally> tallies_;
};

bool Verbose() { return std::getenv("FIT_MAXIMA_VERBOSE") != nullptr; }

// FIT_MAXIMA_VERBOSE: a curve's fit that ended short of the reference.
void PrintShortCurve(const ref::CorpusCase& c, size_t k, const ModelFit& ind,
                     double best, const std::vector<double>& at) {
  const CurveFit& f = ind.curves[k];
  std::printf(
      "%s #%d curve %zu: fit %.9g (t %.6g beta %.6g guess %.4g "
      "lapse %.4g; %s) reference %.9g at",
      c.design.c_str(), c.index, k, f.loglik, f.threshold.value.value_or(-1),
      f.beta.value.value_or(-1), f.guess.value.value_or(-1),
      f.lapse.value.value_or(-1), ind.converged ? "converged" : "not converged",
      best);
  for (double v : at) std::printf(" %.6g", v);
  std::printf("\n   data:");
  for (const BinomialPoint& p : c.curves[k].points) {
    std::printf(" %g:%d/%d", p.x, p.k, p.n);
  }
  std::printf("\n");
}

// FIT_MAXIMA_VERBOSE: a tan-power fit that ended short of the reference.
void PrintShortTanPower(const ref::CorpusCase& c, const ModelFit& tan,
                        double best, const std::vector<double>& at) {
  std::printf("%s #%d tanpower: fit %.9g (kappa %.6g k %.6g; %s",
              c.design.c_str(), c.index, tan.loglik,
              tan.kappa.value.value_or(-1), tan.k.value.value_or(-1),
              tan.converged ? "converged" : "not converged");
  for (const std::string& w : tan.warnings) std::printf("; %s", w.c_str());
  std::printf(") reference %.9g at", best);
  for (double v : at) std::printf(" %.6g", v);
  std::printf("\n   data:");
  for (const CurveData& cd : c.curves) {
    std::printf(" [%g]", cd.theta_deg.value_or(0));
    for (const BinomialPoint& p : cd.points) {
      std::printf(" %g:%d/%d", p.x, p.k, p.n);
    }
  }
  std::printf("\n");
}

// Fits one case and records each fit's log-likelihood against the
// reference maximum.
void CheckCase(const ref::CorpusCase& c, bool want_ind, bool want_tan,
               Tallies* tallies) {
  PsychometricFitOptions o = c.options;
  o.threads = 1;
  const PsychometricSummary s = FitPsychometric(o, c.curves);
  const ref::FitBox box = ref::MakeFitBox(o.family, c.curves);
  const ModelFit* ind = s.Find(ThetaModel::kIndependent);
  for (size_t k = 0; want_ind && ind && k < ind->curves.size(); ++k) {
    std::vector<double> at;
    const double best = ref::CurveMaximum(o, c.curves[k], box, {}, &at);
    tallies->Record(c.design + " independent", ind->curves[k].loglik, best);
    if (Verbose() && best - ind->curves[k].loglik > 1e-6) {
      std::lock_guard<std::mutex> lock(tallies->mu());
      PrintShortCurve(c, k, *ind, best, at);
    }
  }
  const ModelFit* tan = s.Find(ThetaModel::kTanPower);
  if (want_tan && tan && tan->fitted) {
    std::vector<double> at;
    const double best = ref::TanPowerMaximum(o, c.curves, box, {}, &at);
    tallies->Record(c.design + " tanpower", tan->loglik, best);
    if (Verbose() && best - tan->loglik > 1e-6) {
      std::lock_guard<std::mutex> lock(tallies->mu());
      PrintShortTanPower(c, *tan, best, at);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int sets = argc > 1 ? std::atoi(argv[1]) : 200;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  std::vector<ref::CorpusCase> corpus = ref::MakeCorpus(sets, 20240611);
  if (const char* d = std::getenv("FIT_MAXIMA_DESIGN")) {
    std::erase_if(corpus,
                  [d](const ref::CorpusCase& c) { return c.design != d; });
  }
  if (const char* n = std::getenv("FIT_MAXIMA_INDEX")) {
    std::erase_if(corpus, [n](const ref::CorpusCase& c) {
      return c.index != std::atoi(n);
    });
  }
  const char* only = std::getenv("FIT_MAXIMA_MODEL");
  const bool want_ind = !only || std::string(only) == "independent";
  const bool want_tan = !only || std::string(only) == "tanpower";
  Tallies tallies;
  std::atomic<size_t> next{0};
  const auto start = std::chrono::steady_clock::now();
  auto work = [&] {
    for (size_t i = next++; i < corpus.size(); i = next++) {
      CheckCase(corpus[i], want_ind, want_tan, &tallies);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(work);
  for (std::thread& t : pool) t.join();
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  std::printf("%-28s %6s %12s %12s %12s %10s\n", "design model", "fits",
              "short>1e-6", "short>1e-3", "worst", "above_ref");
  for (const auto& [key, t] : tallies.tallies()) {
    std::printf("%-28s %6d %12d %12d %12.3g %10d\n", key.c_str(), t.fits,
                t.short6, t.short3, t.worst, t.better);
  }
  std::printf("(%zu data sets, %.1f s)\n", corpus.size(), secs);
  return 0;
}
