relief_add_test(base_test
  SOURCES
    bids_test.cc
    file_test.cc
    format_test.cc
    status_test.cc
    text_test.cc
  LIBS relief::base
)
