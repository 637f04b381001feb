if(NOT RELIEF_WITH_GL)  # built without the GL and window parts
  return()
endif()
# Helpers of the end-to-end GUI tests (tests/gl, tests/run).
add_library(relief_e2e_test_util STATIC x11_process.cc)
target_link_libraries(relief_e2e_test_util PUBLIC PkgConfig::X11)
target_include_directories(relief_e2e_test_util PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(relief_e2e_test_util PRIVATE
  RELIEF_BINARY_DIR="${PROJECT_BINARY_DIR}")
relief_set_warnings(relief_e2e_test_util)

# Every subcommand under hostile inputs: exit 0, 1 or 2 with one line, a
# memory ceiling and a hang bound (about 20 s in the release tree). Not in
# the sanitizer tree: ASan's shadow memory breaks the memory ceiling and
# its start-up makes the ~130 runs slow.
relief_add_test(hostile_inputs_test
  SOURCES hostile_inputs_test.cc
  LIBS relief_test_util
  LABELS e2e no-sanitizer
  TIMEOUT 300
)
add_dependencies(hostile_inputs_test relief)
