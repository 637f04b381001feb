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
# The GL side (docs/GL.md): relief view and relief render --backend gl.
target_sources(relief PRIVATE cmd_view.cc viewer.cc)
target_link_libraries(relief PRIVATE relief::stimuli_gl glfw PkgConfig::EPOXY PkgConfig::IMGUI)
# relief run, the experiment runner (protocols/README.md "Running an
# experiment"). Its display-free arithmetic
# (display transfer, frame timing, key names) is a library of its own, so
# that tests link it without the window.
add_library(relief_presentation STATIC presentation.cc)
target_include_directories(relief_presentation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(relief_presentation PUBLIC relief::protocols
                      PRIVATE glfw nlohmann_json::nlohmann_json)
relief_set_warnings(relief_presentation)
# The window of relief run, relief view and relief display-test, and the
# runner's display program: its fragment shader embeds the display
# transfer's shared source (stimuli/include/relief/stimuli/
# display_transfer.inc), which presentation.cc compiles as C++.
set(relief_display_in
    ${PROJECT_SOURCE_DIR}/stimuli/include/relief/stimuli/display_transfer.inc)
set(relief_display_out
    ${PROJECT_BINARY_DIR}/generated/app/display_transfer_glsl.h)
add_custom_command(
  OUTPUT ${relief_display_out}
  COMMAND ${CMAKE_COMMAND} -DIN=${relief_display_in}
          -DOUT=${relief_display_out} -DNAME=kDisplayTransferSource
          -DNAMESPACE=relief::app
          -P ${PROJECT_SOURCE_DIR}/stimuli/gl/embed_text.cmake
  DEPENDS ${relief_display_in} ${PROJECT_SOURCE_DIR}/stimuli/gl/embed_text.cmake
  COMMENT "Embedding display_transfer.inc into the display program"
  VERBATIM)
add_library(relief_display STATIC window.cc display_program.cc
            x11_readback.cc ${relief_display_out})
target_include_directories(relief_display
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(relief_display
  PUBLIC relief_presentation relief::stimuli_gl PkgConfig::EPOXY
  PRIVATE glfw PkgConfig::IMGUI PkgConfig::X11)
relief_set_warnings(relief_display)
target_sources(relief PRIVATE cmd_run.cc runner.cc cmd_display_test.cc)
target_link_libraries(relief PRIVATE relief_presentation relief_display)
else()
  # Without GL: relief view and relief run say why they are missing, and
  # --backend gl is refused (backend.cc).
  target_sources(relief PRIVATE without_gl.cc)
endif()
# relief check-timing reads frame records only: no window needed.
target_sources(relief PRIVATE cmd_check_timing.cc)
target_compile_definitions(relief PRIVATE RELIEF_WITH_GL=$<BOOL:${RELIEF_WITH_GL}>)
