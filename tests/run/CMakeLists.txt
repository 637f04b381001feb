if(NOT RELIEF_WITH_GL)  # built without the GL and window parts
  return()
endif()
# Tests of relief run, the experiment runner: its display-free arithmetic,
# and the runner end to end under Xvfb (keys sent with xdotool).
relief_add_test(run_presentation_test
  SOURCES presentation_test.cc
  LIBS relief_presentation
  LABELS run
)

# Images encoded for a display (relief stimuli --encode), decoded with their
# PNG tags, against the luminance DisplayTransfer shows.
relief_add_test(run_image_encoding_test
  SOURCES image_encoding_run_test.cc
  LIBS relief_presentation relief_test_util PkgConfig::DEFLATE
  LABELS run
)

# The display transfer on the GPU (the runner's display program) against
# the CPU over every 8-bit level; offscreen, llvmpipe here.
relief_add_test(run_display_transfer_gl_test
  SOURCES display_transfer_gl_test.cc
  LIBS relief_display PkgConfig::EPOXY
  LABELS run gl
)

relief_add_test(run_e2e_test
  SOURCES run_e2e_test.cc
  LIBS relief::protocols relief_presentation nlohmann_json::nlohmann_json
       relief_e2e_test_util relief_test_util
  XVFB
  LABELS run gl
  TIMEOUT 300
)
add_dependencies(run_e2e_test relief)

# As the GL tests: llvmpipe under ASan needs the frame-pointer unwinder
# (tests/gl/CMakeLists.txt).
if(RELIEF_SANITIZE)
  foreach(test run_e2e_test run_display_transfer_gl_test)
    set_property(TEST ${test} APPEND PROPERTY ENVIRONMENT
      "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:fast_unwind_on_malloc=1")
  endforeach()
endif()
