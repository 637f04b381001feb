# Google Benchmark executables (names contain "bench") and the studies of
# docs/PERFORMANCE.md.
add_executable(relief_render_bench render_bench.cc)
target_link_libraries(relief_render_bench PRIVATE relief::stimuli
                                                  benchmark::benchmark)
relief_set_warnings(relief_render_bench)

# GL frame time, diffuse against 2.5d (issue 4; docs/PERFORMANCE.md).
add_executable(relief_gl_frame_bench gl_frame_bench.cc)
target_link_libraries(relief_gl_frame_bench PRIVATE relief::stimuli_gl
                                                    PkgConfig::EPOXY
                                                    benchmark::benchmark)
relief_set_warnings(relief_gl_frame_bench)
