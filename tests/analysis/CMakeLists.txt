# analysis tests
relief_add_test(psychometric_function_test
  SOURCES psychometric_function_test.cc
  LIBS relief::analysis)
relief_add_test(psychometric_fit_test
  SOURCES psychometric_fit_test.cc
  LIBS relief::analysis)
# 500 data sets x 100 bootstrap replicates: the long one, kept in CI.
relief_add_test(bootstrap_coverage_test
  SOURCES bootstrap_coverage_test.cc
  LIBS relief::analysis
  LABELS slow)
relief_add_test(paired_scaling_test
  SOURCES paired_scaling_test.cc
  LIBS relief::analysis)
relief_add_test(analyse_test
  SOURCES analyse_test.cc
  LIBS relief::analysis)
add_dependencies(analyse_test relief)
relief_add_test(analyse_arguments_test
  SOURCES analyse_arguments_test.cc
  LIBS relief::analysis)
relief_add_test(data_input_test
  SOURCES data_input_test.cc
  LIBS relief::analysis)
add_dependencies(data_input_test relief)
relief_add_test(fit_maxima_test
  SOURCES fit_maxima_test.cc
  LIBS relief::analysis)
relief_add_test(intervals_test
  SOURCES intervals_test.cc
  LIBS relief::analysis)
relief_add_test(population_test
  SOURCES population_test.cc
  LIBS relief::analysis)
add_dependencies(population_test relief)
