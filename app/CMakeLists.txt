configure_file(version.h.in ${PROJECT_BINARY_DIR}/generated/app/version.h @ONLY)

add_executable(relief
  main.cc
  backend.cc
  cmd_analyse.cc
  cmd_protocol.cc
  calibration_fit.cc
  cmd_calibrate.cc
  cmd_figures.cc
  cmd_reference.cc
  cmd_render.cc
  cmd_simulate.cc
  cmd_stats.cc
  figure_plots.cc
  reference_flags.cc
  cmd_stimuli.cc
  progress.cc
  render_flags.cc
  util.cc
)
target_include_directories(relief PRIVATE ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(relief PRIVATE
  relief::analysis
  relief::protocols
  relief::stimuli
  CLI11::CLI11
  nlohmann_json::nlohmann_json
  Ceres::ceres
  PkgConfig::PLPLOT
  PkgConfig::CAIRO
)
set_target_properties(relief PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                        ${PROJECT_BINARY_DIR})
relief_set_warnings(relief)
# The GL and window parts (RELIEF_WITH_GL; left unindented below).
if(RELIEF_WITH_GL)
# Issue 4: relief view and relief render --backend gl.
target_sources(relief PRIVATE cmd_view.cc viewer.cc)
target_link_libraries(relief PRIVATE relief::stimuli_gl glfw PkgConfig::EPOXY PkgConfig::IMGUI)
# Issue 5: relief run, the experiment runner. Its display-free arithmetic
# (display transfer, frame timing, key names) is a library of its own, so
# that tests link it without the window.
add_library(relief_presentation STATIC presentation.cc)
target_include_directories(relief_presentation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(relief_presentation PUBLIC relief::protocols PRIVATE glfw)
relief_set_warnings(relief_presentation)
target_sources(relief PRIVATE cmd_run.cc runner.cc)
target_link_libraries(relief PRIVATE relief_presentation)
else()
  # Without GL: relief view and relief run say why they are missing, and
  # --backend gl is refused (backend.cc).
  target_sources(relief PRIVATE without_gl.cc)
endif()
target_compile_definitions(relief PRIVATE RELIEF_WITH_GL=$<BOOL:${RELIEF_WITH_GL}>)
