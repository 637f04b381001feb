# Numerical stress tests (SPEC §7, docs/PERFORMANCE.md "Numerical stress"):
# finite and in range everywhere, float against double. Thorough but fast
# (seconds); no wall-clock assertions.
relief_add_test(stress_test
  SOURCES
    analysis_stress_test.cc
    gl_stress_test.cc
    shading_stress_test.cc
  LIBS relief::stimuli relief::analysis
)

# The run-time-against-error study end to end on small fields (the study's
# numbers are for docs/PERFORMANCE.md; this checks that the table and the
# plot are complete).
if(RELIEF_BUILD_BENCH)
  relief_add_test(tradeoff_smoke_test
    SOURCES tradeoff_smoke_test.cc
    LIBS relief::stimuli
  )
  target_compile_definitions(tradeoff_smoke_test PRIVATE
    RELIEF_TRADEOFF="$<TARGET_FILE:relief_tradeoff>")
  add_dependencies(tradeoff_smoke_test relief_tradeoff)
endif()
