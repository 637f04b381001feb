if(NOT RELIEF_WITH_GL)  # built without the GL and window parts
  return()
endif()
# Tests of relief::stimuli_gl and of the commands that use it. The GL tests
# run headless on an EGL context (Mesa's surfaceless platform, llvmpipe when
# there is no GPU) and fail, never skip, without one; a second run of the
# same binary under xvfb-run checks the hidden-GLFW-window fallback.
add_library(relief_gl_test_util STATIC gl_test_util.cc)
target_link_libraries(relief_gl_test_util PUBLIC relief::stimuli_gl)
target_include_directories(relief_gl_test_util PUBLIC ${PROJECT_SOURCE_DIR})
relief_set_warnings(relief_gl_test_util)

relief_add_test(gl_mipmap_test
  SOURCES mipmap_test.cc
  LIBS relief::stimuli_gl
  LABELS gl
)

relief_add_test(gl_renderer_test
  SOURCES renderer_test.cc
  LIBS relief::stimuli_gl relief_gl_test_util relief_test_util PkgConfig::EPOXY
  LABELS gl
)

# The same tests on a hidden GLFW window under Xvfb (a subset: contexts,
# the plane contract, objects).
add_test(NAME gl_renderer_glfw_test
         COMMAND xvfb-run -a -s "-screen 0 1280x1024x24"
                 $<TARGET_FILE:gl_renderer_test>
                 --gtest_filter=ContextTest.*:PlaneContractTest.RealTexture*:DrawTest.*)
set_tests_properties(gl_renderer_glfw_test PROPERTIES
  ENVIRONMENT "RELIEF_GL_CONTEXT=glfw;LIBGL_ALWAYS_SOFTWARE=1"
  TIMEOUT 600 LABELS gl)

relief_add_test(gl_cli_test
  SOURCES cli_test.cc
  LIBS relief::stimuli relief_test_util
  LABELS gl
)
add_dependencies(gl_cli_test relief)

# relief view under Xvfb, driven with xdotool (keys, mouse drags), its
# screenshots checked against CPU renders, and its exits.
relief_add_test(gl_view_test
  SOURCES view_e2e_test.cc
  LIBS relief::stimuli relief_test_util relief_e2e_test_util
  XVFB
  LABELS gl
)
add_dependencies(gl_view_test relief)

# Under AddressSanitizer, llvmpipe's JIT registers exception frames with
# libgcc while holding libgcc's unwinder lock and allocating; ASan's slow
# unwinder (fast_unwind_on_malloc=0, as scripts/test.sh sets it) then takes
# the same lock inside malloc and the process deadlocks. The GL tests (and
# the relief processes they start) use the frame-pointer unwinder instead;
# project code keeps full stacks (-fno-omit-frame-pointer).
if(RELIEF_SANITIZE)
  foreach(test gl_renderer_test gl_renderer_glfw_test gl_cli_test gl_view_test)
    set_property(TEST ${test} APPEND PROPERTY ENVIRONMENT
      "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:fast_unwind_on_malloc=1")
  endforeach()
endif()
