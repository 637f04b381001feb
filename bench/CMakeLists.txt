# Google Benchmark executables (names contain "bench") and the studies of
# docs/PERFORMANCE.md.
add_executable(relief_render_bench render_bench.cc)
target_link_libraries(relief_render_bench PRIVATE relief::stimuli
                                                  benchmark::benchmark)
relief_set_warnings(relief_render_bench)

add_executable(analysis_bench analysis_bench.cc)
target_link_libraries(analysis_bench PRIVATE relief::analysis
                                             benchmark::benchmark)
relief_set_warnings(analysis_bench)

add_executable(relief_reference_bench reference_bench.cc)
target_link_libraries(relief_reference_bench PRIVATE relief::stimuli
                                                     benchmark::benchmark)
relief_set_warnings(relief_reference_bench)

# relief stimuli throughput: first run against rerun (docs/PERFORMANCE.md).
add_executable(relief_stimuli_bench stimuli_bench.cc)
target_link_libraries(relief_stimuli_bench PRIVATE relief::protocols
                                                   benchmark::benchmark)
target_compile_definitions(relief_stimuli_bench PRIVATE
  RELIEF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
relief_set_warnings(relief_stimuli_bench)

# GL frame time, diffuse against 2.5d (issue 4; docs/PERFORMANCE.md).
add_executable(relief_gl_frame_bench gl_frame_bench.cc)
target_link_libraries(relief_gl_frame_bench PRIVATE relief::stimuli_gl
                                                    PkgConfig::EPOXY
                                                    benchmark::benchmark)
relief_set_warnings(relief_gl_frame_bench)

# The run-time-against-error study (docs/PERFORMANCE.md).
add_executable(relief_tradeoff tradeoff.cc tradeoff_errors.cc tradeoff_plot.cc)
target_link_libraries(relief_tradeoff PRIVATE relief::stimuli CLI11::CLI11
                                              PkgConfig::PLPLOT plplot)
relief_set_warnings(relief_tradeoff)

# Every cost ratio of SPEC §7 in one run (docs/PERFORMANCE.md "Cost
# ratios"); the GL and `relief stimuli` cases are added in cost_gl.cc and
# cost_stimuli.cc.
add_executable(relief_cost_bench cost_bench.cc cost_gl.cc cost_stimuli.cc)
target_link_libraries(relief_cost_bench PRIVATE relief::stimuli
                                                relief::analysis
                                                benchmark::benchmark)
relief_set_warnings(relief_cost_bench)
