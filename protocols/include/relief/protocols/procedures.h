// Adaptive procedures on s: transformed up/down staircases (Levitt 1971)
// and QUEST (Watson & Pelli 1983).
//
// A procedure is an object with Next() and AddResponse() and no hidden
// state elsewhere: Next() proposes the level of its next
// trial or says, as a value, that it has ended; AddResponse() records the
// outcome of a trial run at a level. Its guess rate is a member. Replaying
// the same (level, response) sequence into a fresh procedure reproduces its
// state exactly, which is how a resumed session restores its staircases.
//
// "Correct" here is "chose the test" (the 2½D stimulus looked rougher), so
// a staircase lowers s after `down` consecutive test choices and raises it
// after `up` consecutive reference choices.
#ifndef RELIEF_PROTOCOLS_PROCEDURES_H_
#define RELIEF_PROTOCOLS_PROCEDURES_H_

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "relief/analysis/psychometric_function.h"
#include "relief/protocols/protocol.h"

namespace relief::protocols {

/// Why a procedure ended (or kRunning).
enum class ProcedureEnd { kRunning, kMaxTrials, kReversals, kPrecision };
std::string_view ProcedureEndName(ProcedureEnd end);

class AdaptiveProcedure {
 public:
  virtual ~AdaptiveProcedure() = default;
  /// The level (s, in [min, max]) of the next trial; nullopt once ended.
  virtual std::optional<double> Next() const = 0;
  /// Records a trial run at `level` (normally the value Next() returned)
  /// whose observer chose the test (true) or the reference (false).
  /// Ignored once the procedure has ended.
  virtual void AddResponse(double level, bool chose_test) = 0;
  virtual ProcedureEnd end() const = 0;
  /// Responses recorded.
  virtual int trials() const = 0;
  /// The guess rate of the 2AFC decision the procedure models.
  virtual double guess_rate() const = 0;
};

/// A transformed up/down staircase.
class UpDownStaircase : public AdaptiveProcedure {
 public:
  struct Options {
    double start = 0.1;  // first level, within [min, max]
    double min = 0;      // levels are clamped to [min, max]
    double max = 1;
    int up = 1;    // consecutive reference choices before a step up
    int down = 3;  // consecutive test choices before a step down
    /// Step after r reversals: step_sizes[min(r, size - 1)] (> 0). Linear
    /// steps add s; "log" steps multiply by 10^step; "db" by 10^(step/20).
    std::vector<double> step_sizes = {0.02};
    StepType step_type = StepType::kLinear;
    int max_trials = 50;    // ends after this many responses (>= 1)
    int min_trials = 0;     // the reversal rule waits for this many
    int max_reversals = 0;  // ends after this many reversals (0: no rule)
    double guess_rate = 0.5;
    bool IsValid(std::string* why) const;
  };

  /// Aborts with the reason when `options` is not valid (a programmer error:
  /// protocols are validated before they get here).
  explicit UpDownStaircase(const Options& options);

  std::optional<double> Next() const override;
  void AddResponse(double level, bool chose_test) override;
  ProcedureEnd end() const override;
  int trials() const override { return trials_; }
  double guess_rate() const override { return options_.guess_rate; }

  int reversals() const { return static_cast<int>(reversal_levels_.size()); }
  /// Levels at which the direction changed (the level before the step).
  const std::vector<double>& reversal_levels() const {
    return reversal_levels_;
  }
  /// The current level (what Next() returns while running).
  double level() const { return level_; }

 private:
  Options options_;
  double level_;
  int trials_ = 0;
  int run_test_ = 0;       // consecutive test choices
  int run_reference_ = 0;  // consecutive reference choices
  int direction_ = 0;      // last step: -1 down, +1 up, 0 none yet
  std::vector<double> reversal_levels_;
};

/// QUEST: a Bayesian procedure over a grid of candidate thresholds, with
/// the psychometric function Ψ of docs/ANALYSIS.md "Models" (analysis::Psi)
/// as its likelihood and
/// `threshold` the x where F = 0.5.
class QuestProcedure : public AdaptiveProcedure {
 public:
  struct Options {
    double prior_mean = 0.1;  // threshold prior (normal, truncated to grid)
    double prior_sd = 0.2;    // > 0
    double min = 0;           // grid range and level range, [0, 1]
    double max = 1;
    int grid_points = 401;  // midpoints of grid_points equal cells
    analysis::Family family = analysis::Family::kWeibull;
    double beta = 3.5;
    double lapse = 0.01;
    double guess_rate = 0.5;
    QuestPlacement placement = QuestPlacement::kMean;
    int max_trials = 40;
    int min_trials = 0;
    double stop_sd = 0;  // ends when the posterior SD < stop_sd (0: never)
    bool IsValid(std::string* why) const;
  };

  explicit QuestProcedure(const Options& options);

  std::optional<double> Next() const override;
  void AddResponse(double level, bool chose_test) override;
  ProcedureEnd end() const override;
  int trials() const override { return trials_; }
  double guess_rate() const override { return options_.guess_rate; }

  double posterior_mean() const;
  double posterior_mode() const;
  double posterior_sd() const;
  const std::vector<double>& grid() const { return grid_; }

 private:
  std::vector<double> Posterior() const;  // normalised weights

  Options options_;
  std::vector<double> grid_;
  std::vector<double> log_posterior_;
  int trials_ = 0;
};

/// The procedure of one staircase of a valid staircase protocol.
std::unique_ptr<AdaptiveProcedure> MakeProcedure(const Protocol& protocol,
                                                 double start);

}  // namespace relief::protocols

#endif  // RELIEF_PROTOCOLS_PROCEDURES_H_
