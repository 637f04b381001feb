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
