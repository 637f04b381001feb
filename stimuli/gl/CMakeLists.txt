# relief::stimuli_gl: the OpenGL 3.3 core backend of the stimulus renderer
# (libepoxy; offscreen contexts through EGL, or a hidden GLFW window).

# The shared shading formulas, embedded into the binary at build time from
# the one source the CPU renderer also compiles (docs/GL.md "One formula").
set(relief_formula_in ${PROJECT_SOURCE_DIR}/stimuli/internal/shading_formula.inc)
set(relief_formula_out
    ${PROJECT_BINARY_DIR}/generated/stimuli/gl/shading_formula_glsl.h)
add_custom_command(
  OUTPUT ${relief_formula_out}
  COMMAND ${CMAKE_COMMAND} -DIN=${relief_formula_in}
          -DOUT=${relief_formula_out} -DNAME=kShadingFormulaSource
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_text.cmake
  DEPENDS ${relief_formula_in} ${CMAKE_CURRENT_SOURCE_DIR}/embed_text.cmake
  COMMENT "Embedding stimuli/internal/shading_formula.inc into the GLSL sources"
  VERBATIM)

relief_add_library(relief_stimuli_gl relief::stimuli_gl
  SOURCES
    context.cc
    renderer.cc
    timer.cc
    internal/gl_objects.cc
    internal/mipmap.cc
    internal/shaders.cc
    ${relief_formula_out}
  DEPS
    relief::stimuli
  PRIVATE_DEPS
    PkgConfig::EPOXY
    glfw
    ${CMAKE_DL_LIBS}
)
