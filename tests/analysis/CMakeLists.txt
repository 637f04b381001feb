# analysis tests
relief_add_test(psychometric_fit_test
  SOURCES psychometric_fit_test.cc
  LIBS relief::analysis)
