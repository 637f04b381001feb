# Google Benchmark executables (names contain "bench") and the studies of
# docs/PERFORMANCE.md. Benchmarks are white-box, as tests are: they may
# include a library's internal headers ("stimuli/internal/kernels.h").
include_directories(${PROJECT_SOURCE_DIR})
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

# Helpers shared by the `relief stimuli` benchmarks (the example protocols'
# sets, temporary folders) and by the GL ones (one offscreen context,
# frames timed by GPU queries, wall clock and CPU time).
add_library(relief_bench_stimuli STATIC stimuli_bench_util.cc)
target_link_libraries(relief_bench_stimuli PUBLIC relief::protocols)
target_compile_definitions(relief_bench_stimuli PRIVATE
  RELIEF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
relief_set_warnings(relief_bench_stimuli)

if(RELIEF_WITH_GL)  # the GL benchmarks (left unindented)
add_library(relief_bench_gl STATIC gl_bench_util.cc)
target_link_libraries(relief_bench_gl PUBLIC relief::stimuli_gl
                                             PkgConfig::EPOXY)
relief_set_warnings(relief_bench_gl)

# relief stimuli throughput: first run against rerun (docs/PERFORMANCE.md).
add_executable(relief_stimuli_bench stimuli_bench.cc)
target_link_libraries(relief_stimuli_bench PRIVATE relief_bench_stimuli
                                                   benchmark::benchmark)
relief_set_warnings(relief_stimuli_bench)

# GL frame time, diffuse against 2.5d (docs/PERFORMANCE.md "GL frame time").
add_executable(relief_gl_frame_bench gl_frame_bench.cc)
target_link_libraries(relief_gl_frame_bench PRIVATE relief_bench_gl
                                                    benchmark::benchmark)
relief_set_warnings(relief_gl_frame_bench)
endif()

# The run-time-against-error study (docs/PERFORMANCE.md).
add_executable(relief_tradeoff tradeoff.cc tradeoff_errors.cc tradeoff_plot.cc)
target_link_libraries(relief_tradeoff PRIVATE relief::stimuli relief::analysis CLI11::CLI11
                                              PkgConfig::PLPLOT plplot)
relief_set_warnings(relief_tradeoff)

if(RELIEF_WITH_GL)  # its GL cases need relief::stimuli_gl
# Every cost ratio of the targets (docs/PERFORMANCE.md "Targets") in one
# run (docs/PERFORMANCE.md "Cost ratios"); the GL cases are in cost_gl.cc,
# the `relief stimuli` ones in cost_stimuli.cc.
add_executable(relief_cost_bench cost_bench.cc cost_gl.cc cost_stimuli.cc)
target_link_libraries(relief_cost_bench PRIVATE relief::stimuli
                                                relief::analysis
                                                relief_bench_gl
                                                relief_bench_stimuli
                                                benchmark::benchmark)
relief_set_warnings(relief_cost_bench)
endif()

# The C++ side of python_render_bench.py (relief.render against the same
# calls; docs/PERFORMANCE.md "Python").
add_executable(python_render_harness python_render_harness.cc)
target_link_libraries(python_render_harness PRIVATE relief::stimuli)
relief_set_warnings(python_render_harness)

# PNG writing and reading: Relief's codec against OpenImageIO's, per level
# (docs/PERFORMANCE.md "Image files").
add_executable(relief_image_io_bench image_io_bench.cc)
target_link_libraries(relief_image_io_bench PRIVATE relief::stimuli)
relief_set_warnings(relief_image_io_bench)

# The work around the kernels: statistics against the render, the geometry
# pass, first renders (docs/PERFORMANCE.md "Whole jobs"; the whole processes
# are bench/whole_job.py's).
add_executable(relief_end_to_end_bench end_to_end_bench.cc)
target_link_libraries(relief_end_to_end_bench PRIVATE relief::stimuli
                                                      TBB::tbb
                                                      benchmark::benchmark)
relief_set_warnings(relief_end_to_end_bench)

# Does every fit reach the maximum? The fit corpus against a dense-grid
# reference (docs/ANALYSIS.md "Reaching the maximum").
add_executable(relief_fit_maxima fit_maxima.cc)
target_link_libraries(relief_fit_maxima PRIVATE relief::analysis Threads::Threads)
relief_set_warnings(relief_fit_maxima)

# The coverage study: bias, RMSE and interval coverage on simulated
# observers (docs/ANALYSIS.md "Coverage").
add_executable(relief_fit_coverage fit_coverage.cc)
target_link_libraries(relief_fit_coverage PRIVATE relief::analysis Threads::Threads)
relief_set_warnings(relief_fit_coverage)

# Recovery of known truth by the population tan-power model
# (docs/ANALYSIS.md "Population model").
add_executable(relief_population_recovery population_recovery.cc)
target_link_libraries(relief_population_recovery PRIVATE relief::analysis
                                                         CLI11::CLI11 TBB::tbb)
relief_set_warnings(relief_population_recovery)
