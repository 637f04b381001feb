relief_add_library(relief_analysis relief::analysis
  SOURCES
    psychometric_function.cc
)
