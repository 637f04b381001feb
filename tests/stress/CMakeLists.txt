# Numerical stress tests (docs/PERFORMANCE.md "Targets" and "Numerical
# stress"):
# finite and in range everywhere, float against double. Thorough but fast
# (seconds); no wall-clock assertions.
relief_add_test(stress_test
  SOURCES
    analysis_stress_test.cc
    shading_stress_test.cc
  LIBS relief::stimuli relief::analysis
)

# The GL renderer against the CPU renderer on the plane contract over the
# same cases, to 1/255 (docs/PERFORMANCE.md "Targets"). Under Xvfb like
# the other GL tests that need a display (the context is EGL surfaceless
# when it can be, Mesa's llvmpipe without a GPU); see tests/gl/CMakeLists.txt
# for the ASan unwinder setting that llvmpipe's JIT needs.
if(RELIEF_WITH_GL)
relief_add_test(gl_stress_test
  SOURCES gl_stress_test.cc
  LIBS relief::stimuli_gl relief_gl_test_util
  XVFB
  LABELS gl
)
if(RELIEF_SANITIZE)
  set_property(TEST gl_stress_test APPEND PROPERTY ENVIRONMENT
    "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:fast_unwind_on_malloc=1")
endif()
endif()  # RELIEF_WITH_GL

# The run-time-against-error study end to end on small fields (the study's
# numbers are for docs/PERFORMANCE.md; this checks that the table and the
# plot are complete).
if(RELIEF_BUILD_BENCH)
  relief_add_test(tradeoff_smoke_test
    SOURCES tradeoff_smoke_test.cc
    LIBS relief::stimuli relief_test_util
  )
  target_compile_definitions(tradeoff_smoke_test PRIVATE
    RELIEF_TRADEOFF="$<TARGET_FILE:relief_tradeoff>")
  add_dependencies(tradeoff_smoke_test relief_tradeoff)
endif()
