relief_add_library(relief_analysis relief::analysis
  SOURCES
    psychometric_function.cc
    psychometric_fit.cc
    internal/mle.cc
    internal/replicates.cc
  PRIVATE_DEPS
    Ceres::ceres
    TBB::tbb
    Boost::headers
)
