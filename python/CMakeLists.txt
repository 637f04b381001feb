# The Python module `relief` (docs/PYTHON.md): the package python/relief/
# (the public API in pure Python, its type stubs) around the compiled
# relief._relief (pybind11). Built into ${PROJECT_BINARY_DIR}/python/relief,
# so that PYTHONPATH=build/release/python imports it from the build tree;
# `cmake --install` puts it into RELIEF_PYTHON_INSTALL_DIR under the prefix.
#
# The module compiles the CLI's flag checks (app/render_flags.cc,
# app/util.cc) so that relief.render takes exactly the values `relief
# render` takes, with the same messages.
set(RELIEF_PYTHON_BUILD_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "")

# Debian's python3 searches <prefix>/lib/python3.X/dist-packages for
# prefix /usr/local; other interpreters use site-packages.
if(Python3_SITEARCH MATCHES "dist-packages")
  set(relief_site dist-packages)
else()
  set(relief_site site-packages)
endif()
set(RELIEF_PYTHON_INSTALL_DIR
    ${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/${relief_site}
    CACHE STRING "Where the relief Python package is installed, relative to the prefix")

pybind11_add_module(relief_python MODULE NO_EXTRAS
  src/module.cc
  src/render.cc
  src/protocols.cc
  src/analysis.cc
  ${PROJECT_SOURCE_DIR}/app/render_flags.cc
  ${PROJECT_SOURCE_DIR}/app/util.cc
)
target_link_libraries(relief_python PRIVATE
  relief::stimuli relief::protocols relief::analysis
  CLI11::CLI11 nlohmann_json::nlohmann_json)
target_include_directories(relief_python PRIVATE
  ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
target_compile_definitions(relief_python PRIVATE
  RELIEF_WITH_GL=$<BOOL:${RELIEF_WITH_GL}>)
relief_relative_rpath(${RELIEF_PYTHON_INSTALL_DIR}/relief relief_python_rpath)
set_target_properties(relief_python PROPERTIES
  OUTPUT_NAME _relief
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${RELIEF_PYTHON_BUILD_DIR}/relief
  INSTALL_RPATH "${relief_python_rpath}")
relief_set_warnings(relief_python)
add_dependencies(relief_python relief)  # app/version.h is generated there

set(relief_python_files __init__.py __init__.pyi py.typed)
foreach(f IN LISTS relief_python_files)
  configure_file(relief/${f} ${RELIEF_PYTHON_BUILD_DIR}/relief/${f} COPYONLY)
endforeach()

if(RELIEF_SHARED)
  install(TARGETS relief_python
    LIBRARY DESTINATION ${RELIEF_PYTHON_INSTALL_DIR}/relief)
  list(TRANSFORM relief_python_files PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/relief/)
  install(FILES ${relief_python_files}
    DESTINATION ${RELIEF_PYTHON_INSTALL_DIR}/relief)
endif()
