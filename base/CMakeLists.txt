# relief::base — the bottom of the library graph: the Status/Result error
# channel, RELIEF_CHECK, number formatting, text helpers and BIDS labels.
# It depends on nothing but the standard library.
relief_add_library(relief_base relief::base
  SOURCES
    bids.cc
    check.cc
    file.cc
    format.cc
    stage_timer.cc
    status.cc
    text.cc
)
