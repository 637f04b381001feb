relief_add_library(relief_analysis relief::analysis
  SOURCES
    psychometric_function.cc
    psychometric_fit.cc
    internal/mle.cc
    internal/intervals.cc
    internal/psy_model.cc
    prior.cc
    internal/replicates.cc
    paired_scaling.cc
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
    tomlplusplus::tomlplusplus
    OpenSSL::Crypto
)
