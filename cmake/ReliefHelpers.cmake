# Shared build settings and the helpers every folder uses.
include(ReliefInstall)

# relief_set_warnings(TARGET): the project's warning set, errors under RELIEF_WERROR.
function(relief_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic
                         -Wno-missing-field-initializers)
  if(RELIEF_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  # GCC's flow analysis gives false -Wmaybe-uninitialized inside libstdc++
  # (std::regex's std::function states, -O1) once the sanitizers instrument
  # the code; GCC's manual warns of such false positives. The release tree
  # keeps the warning.
  if(RELIEF_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
endfunction()

if(RELIEF_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# relief_add_library(NAME ALIAS SOURCES... [DEPS ...] [PRIVATE_DEPS ...])
# One library per folder. Its public headers live in include/relief/<name>/
# under the folder and are included as "relief/<name>/file.h"; that include
# folder is the only one a library exports. Headers in the folder's
# internal/ are included relative to the including file ("internal/x.h"),
# so no other library can reach them through its include path.
#
# The library is shared (RELIEF_SHARED, the default; versioned, with an
# SONAME) and installed with its public headers as the component
# Relief::<name without relief_> of the CMake package (cmake/ReliefInstall.cmake).
# DEPS are its public interface: other Relief libraries and the packages its
# public headers include (each must be known to relief_package_of below, so
# that ReliefConfig.cmake can find it for consumers); everything else is
# PRIVATE_DEPS and is not needed by a consumer.
function(relief_add_library name alias)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  if(RELIEF_SHARED)
    add_library(${name} SHARED ${ARG_SOURCES})
  else()
    add_library(${name} STATIC ${ARG_SOURCES})
  endif()
  add_library(${alias} ALIAS ${name})
  string(REPLACE "relief::" "" component "${alias}")
  set_target_properties(${name} PROPERTIES
    EXPORT_NAME ${component}
    VERSION ${PROJECT_VERSION}
    SOVERSION ${RELIEF_SOVERSION}
    # Installed libraries find each other beside themselves.
    INSTALL_RPATH "$ORIGIN")
  if(RELIEF_PYTHON)  # static libraries too: the Python module links them
    set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  endif()
  target_include_directories(${name}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${PROJECT_BINARY_DIR}/generated)
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  target_compile_features(${name} PUBLIC cxx_std_20)
  if(RELIEF_SHARED)
    # Calls between the library's own functions need not go through the PLT
    # (nothing interposes them), so they inline as in a static library.
    target_compile_options(${name} PRIVATE -fno-semantic-interposition)
  endif()
  relief_set_warnings(${name})
  relief_install_library(${name} ${component} "${ARG_DEPS}")
endfunction()

# relief_package_of(TARGET OUT): the find_package arguments that give an
# imported TARGET of a library's public interface to a consumer of the
# installed package ("" for Relief's own libraries).
function(relief_package_of target out)
  if(target MATCHES "^relief::")
    set(${out} "" PARENT_SCOPE)
  elseif(target STREQUAL "glm::glm")
    set(${out} "glm CONFIG" PARENT_SCOPE)
  elseif(target STREQUAL "Threads::Threads")
    set(${out} "Threads" PARENT_SCOPE)
  else()
    message(FATAL_ERROR "${target} is a public dependency of a Relief "
      "library: add its package to relief_package_of in "
      "cmake/ReliefHelpers.cmake, or make it a PRIVATE_DEPS")
  endif()
endfunction()

# relief_add_test(NAME SOURCES... [LIBS ...] [XVFB] [FULL_LEAK_STACKS]
#                 [LABELS ...] [TIMEOUT s])
# A GoogleTest executable registered with CTest. XVFB runs it under
# xvfb-run so that it gets an X display with Mesa's llvmpipe.
# FULL_LEAK_STACKS (sanitizer builds): unwind malloc stacks fully, so that
# leaks inside system libraries built without frame pointers (OpenImageIO's
# PNG error path) are recognised by tests/lsan.supp. It is slow, so only
# tests that exercise those paths ask for it.
function(relief_add_test name)
  cmake_parse_arguments(ARG "XVFB;FULL_LEAK_STACKS" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gmock
                                        GTest::gtest_main)
  # Tests are white-box: they may include a library's internal headers as
  # "stimuli/internal/x.h" and the test helpers as "tests/...".
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  relief_set_warnings(${name})
  target_compile_definitions(${name} PRIVATE
    RELIEF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RELIEF_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(ARG_XVFB)
    # -noreset: Xvfb otherwise resets when its last client leaves and
    # refuses the next test's connection for a moment.
    add_test(NAME ${name}
             COMMAND xvfb-run -a -s "-screen 0 1920x1080x24 -noreset"
                     $<TARGET_FILE:${name}>)
    set_property(TEST ${name} APPEND PROPERTY ENVIRONMENT
                 "LIBGL_ALWAYS_SOFTWARE=1" "GALLIUM_DRIVER=llvmpipe")
  else()
    add_test(NAME ${name} COMMAND ${name})
  endif()
  if(ARG_FULL_LEAK_STACKS AND RELIEF_SANITIZE)
    set_property(TEST ${name} APPEND PROPERTY ENVIRONMENT
      "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:fast_unwind_on_malloc=0")
  endif()
  set(timeout 600)
  if(ARG_TIMEOUT)
    set(timeout ${ARG_TIMEOUT})
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout}
                       LABELS "${ARG_LABELS}")
endfunction()
