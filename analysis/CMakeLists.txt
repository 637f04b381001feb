relief_add_library(relief_analysis relief::analysis
  SOURCES
    psychometric_function.cc
    psychometric_fit.cc
    internal/mle.cc
    internal/replicates.cc
    paired_scaling.cc
    population.cc
    internal/population_likelihood.cc
    internal/population_report.cc
    data_input.cc
    plots.cc
    analyse.cc
    report.cc
  DEPS
    relief::base
  PRIVATE_DEPS
    Ceres::ceres
    TBB::tbb
    Boost::headers
    PkgConfig::PLPLOT
    plplot  # the C library under plplot-c++ (plgDevs)
    nlohmann_json::nlohmann_json
)
