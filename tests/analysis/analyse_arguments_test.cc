// analysis::MakeAnalysisOptions: the one place where relief analyse's flags
// (command line and Python module) become AnalysisOptions.
#include "relief/analysis/analyse_arguments.h"

#include <gtest/gtest.h>

namespace relief::analysis {
namespace {

std::string Refusal(const AnalyseArguments& a) {
  const Result<AnalysisOptions> o = MakeAnalysisOptions(a);
  EXPECT_FALSE(o.ok());
  if (o.ok()) return "";
  EXPECT_EQ(o.status().code(), StatusCode::kInvalidInput);
  return o.status().message();
}

TEST(MakeAnalysisOptions, DefaultsAreTheCommandsDefaults) {
  AnalyseArguments a;
  a.inputs = {"t.tsv"};
  a.out = "o";
  const Result<AnalysisOptions> o = MakeAnalysisOptions(a);
  ASSERT_TRUE(o.ok()) << o.status().message();
  EXPECT_EQ(o->inputs, a.inputs);
  EXPECT_EQ(o->out_dir, "o");
  EXPECT_FALSE(o->family.has_value());  // the input kind's default
  EXPECT_FALSE(o->guess.has_value());
  EXPECT_FALSE(o->lapse.has_value());
  EXPECT_EQ(o->fit.models, (std::vector<ThetaModel>{ThetaModel::kIndependent,
                                                    ThetaModel::kShared,
                                                    ThetaModel::kTanPower}));
  EXPECT_FALSE(o->population.has_value());
  EXPECT_TRUE(o->fit.profile);
  EXPECT_EQ(o->fit.bootstrap, 0);
  EXPECT_EQ(o->input.limits.max_file_bytes, int64_t{16} << 20);
  EXPECT_FALSE(o->psychometric_given);
  EXPECT_FALSE(o->scaling_given);
}

TEST(MakeAnalysisOptions, ParsesEveryWord) {
  AnalyseArguments a;
  a.family = "logistic";
  a.lapse = "free";
  a.lapse_bounds = {0.0, 0.1};
  a.guess = "0.25";
  a.models = {"tanpower", "hierarchical"};
  a.random_effects = "independent";
  a.quadrature_points = 9;
  a.intervals = "wald";
  a.bootstrap = 50;
  a.bootstrap_kind = "nonparametric";
  a.max_input_mib = 2;
  a.given = {"--family", "--lapse", "--lapse-bounds", "--model"};
  const Result<AnalysisOptions> o = MakeAnalysisOptions(a);
  ASSERT_TRUE(o.ok()) << o.status().message();
  EXPECT_EQ(o->family, Family::kLogistic);
  ASSERT_TRUE(o->lapse.has_value());
  EXPECT_TRUE(o->lapse->free);
  EXPECT_EQ(o->lapse->upper, 0.1);
  ASSERT_TRUE(o->guess.has_value());
  EXPECT_FALSE(o->guess->free);
  EXPECT_EQ(o->guess->value, 0.25);
  EXPECT_EQ(o->fit.models, std::vector<ThetaModel>{ThetaModel::kTanPower});
  ASSERT_TRUE(o->population.has_value());
  EXPECT_EQ(o->population->random_effects, RandomEffectsForm::kIndependent);
  EXPECT_EQ(o->population->quadrature_points, 9);
  EXPECT_FALSE(o->fit.profile);
  EXPECT_EQ(o->fit.bootstrap_kind, BootstrapKind::kNonparametric);
  EXPECT_EQ(o->input.limits.max_file_bytes, int64_t{2} << 20);
  EXPECT_TRUE(o->psychometric_given);
}

TEST(MakeAnalysisOptions, RefusesWithOneLineNamingTheFlag) {
  AnalyseArguments a;
  a.family = "probit";
  EXPECT_EQ(Refusal(a), "--family: unknown family 'probit'");
  a = AnalyseArguments();
  a.guess = "often";
  EXPECT_EQ(Refusal(a), "--guess: 'often' is neither a number nor 'free'");
  a = AnalyseArguments();
  a.given = {"--lapse-bounds"};
  EXPECT_EQ(Refusal(a), "--lapse-bounds does nothing without --lapse free");
  a = AnalyseArguments();
  a.lapse = "free";
  a.lapse_bounds = {0.1, 0.05};
  EXPECT_EQ(Refusal(a), "--lapse-bounds 0.1,0.05: LOWER must not exceed UPPER");
  a = AnalyseArguments();
  a.given = {"--seed"};
  EXPECT_EQ(Refusal(a), "--seed does nothing without --bootstrap N (N > 0)");
  a = AnalyseArguments();
  a.models = {"cubic"};
  EXPECT_EQ(Refusal(a), "--model: unknown model 'cubic'");
  a = AnalyseArguments();
  a.population_spread = "observer";
  EXPECT_EQ(Refusal(a),
            "--random-effects, --population-spread and --quadrature-points "
            "belong to the population model: add --model hierarchical");
  a = AnalyseArguments();
  a.bootstrap = -1;
  EXPECT_EQ(Refusal(a), "--bootstrap: -1 is outside [0, 1000000]");
  a = AnalyseArguments();
  a.max_input_mib = 0;
  EXPECT_EQ(Refusal(a), "--max-input-mib: 0 is outside [1, 1024]");
  a = AnalyseArguments();
  a.scaling = {"elo"};
  EXPECT_EQ(Refusal(a), "--scaling: unknown method 'elo'");
  a = AnalyseArguments();
  a.intervals = "exact";
  EXPECT_EQ(Refusal(a), "--intervals: expected profile or wald");
}

}  // namespace
}  // namespace relief::analysis
