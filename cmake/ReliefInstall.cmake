# What `cmake --install` puts under the prefix, and the CMake package that
# lets other projects use the libraries:
#
#   bin/relief                               the executable
#   <libdir>/librelief_<name>.so.<version>   the libraries (SONAME .so.<major>.<minor>)
#   <libdir>/relief/                         modules the libraries load at run
#                                            time (relief_install_module)
#   include/relief/<name>/                   the public headers (internal/ ones stay)
#   <libdir>/cmake/Relief/                   ReliefConfig.cmake, its version file,
#                                            one Relief-<name>-targets.cmake per component
#   <python site>/relief/                    the Python module (python/)
#
# find_package(Relief [VERSION] [REQUIRED] [COMPONENTS base stimuli stimuli_gl
# protocols analysis]) loads only the asked-for components and the ones
# they need, and finds only the packages their public headers include.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# 0.x: every minor version may change the ABI.
set(RELIEF_SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
set(RELIEF_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/Relief)
# Run-time modules of the libraries (e.g. image-format plugins), found
# relative to the library that loads them: <libdir>/relief/. The build tree
# mirrors it: the libraries in ${PROJECT_BINARY_DIR}/lib, modules in
# ${PROJECT_BINARY_DIR}/lib/relief.
set(RELIEF_INSTALL_MODULEDIR ${CMAKE_INSTALL_LIBDIR}/relief)
set(RELIEF_BUILD_LIBDIR ${PROJECT_BINARY_DIR}/lib)
set(RELIEF_BUILD_MODULEDIR ${PROJECT_BINARY_DIR}/lib/relief)

# relief_relative_rpath(FROM_DIR OUT): "$ORIGIN/<path from FROM_DIR to the
# library folder>", both relative to the install prefix.
function(relief_relative_rpath from out)
  file(RELATIVE_PATH rel /prefix/${from} /prefix/${CMAKE_INSTALL_LIBDIR})
  if(rel STREQUAL "")
    set(${out} "$ORIGIN" PARENT_SCOPE)
  else()
    set(${out} "$ORIGIN/${rel}" PARENT_SCOPE)
  endif()
endfunction()

# relief_install_library(TARGET COMPONENT PUBLIC_DEPS): called by
# relief_add_library. Installs the library, its public headers and its
# export set, and records what the component needs for ReliefConfig.cmake.
function(relief_install_library target component public_deps)
  set_target_properties(${target} PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${RELIEF_BUILD_LIBDIR})
  set(relief_deps "")
  set(packages "")
  foreach(dep IN LISTS public_deps)
    if(dep MATCHES "^relief::(.*)$")
      list(APPEND relief_deps ${CMAKE_MATCH_1})
    else()
      relief_package_of(${dep} package)
      list(APPEND packages "${package}")
    endif()
  endforeach()
  set_property(GLOBAL APPEND PROPERTY RELIEF_COMPONENTS ${component})
  set_property(GLOBAL PROPERTY RELIEF_COMPONENT_${component}_DEPS "${relief_deps}")
  set_property(GLOBAL PROPERTY RELIEF_COMPONENT_${component}_PACKAGES "${packages}")
  if(NOT RELIEF_SHARED)
    return()  # static libraries are for in-tree use only
  endif()
  install(TARGETS ${target} EXPORT Relief-${component}-targets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  # include/relief/<component>/ only (with the shared sources the public
  # headers include): internal/ headers are not installed.
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
    FILES_MATCHING PATTERN "*.h" PATTERN "*.inc")
  install(EXPORT Relief-${component}-targets NAMESPACE Relief::
    DESTINATION ${RELIEF_INSTALL_CMAKEDIR})
endfunction()

# relief_install_module(TARGET): a MODULE library that a Relief library
# loads at run time (dlopen, found relative to the loading library through
# dladdr): built into ${RELIEF_BUILD_MODULEDIR}, installed into
# <libdir>/relief/, and finding the libraries one folder up.
function(relief_install_module target)
  set_target_properties(${target} PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${RELIEF_BUILD_MODULEDIR}
    INSTALL_RPATH "$ORIGIN/..")
  if(RELIEF_SHARED)
    install(TARGETS ${target} LIBRARY DESTINATION ${RELIEF_INSTALL_MODULEDIR})
  endif()
endfunction()

# relief_install_executable(TARGET): installed into bin/, finding the
# libraries relative to itself (a relocatable prefix).
function(relief_install_executable target)
  relief_relative_rpath(${CMAKE_INSTALL_BINDIR} rpath)
  set_target_properties(${target} PROPERTIES INSTALL_RPATH "${rpath}")
  install(TARGETS ${target} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

# relief_install_package(): ReliefConfig.cmake and its version file, from
# the components recorded by relief_add_library. Call once, after every
# library was added. DISABLED_COMPONENTS: components this configuration
# does not build, with the reason, e.g. "stimuli_gl=RELIEF_WITH_GL=OFF".
function(relief_install_package)
  cmake_parse_arguments(ARG "" "" "DISABLED_COMPONENTS" ${ARGN})
  if(NOT RELIEF_SHARED)
    return()
  endif()
  get_property(components GLOBAL PROPERTY RELIEF_COMPONENTS)
  # Dependency order, so that a component's needs load before it.
  set(ordered "")
  set(pending ${components})
  while(pending)
    set(progress FALSE)
    foreach(c IN LISTS pending)
      get_property(deps GLOBAL PROPERTY RELIEF_COMPONENT_${c}_DEPS)
      set(ready TRUE)
      foreach(d IN LISTS deps)
        if(NOT d IN_LIST ordered)
          set(ready FALSE)
        endif()
      endforeach()
      if(ready)
        list(APPEND ordered ${c})
        list(REMOVE_ITEM pending ${c})
        set(progress TRUE)
      endif()
    endforeach()
    if(NOT progress)
      message(FATAL_ERROR "Relief components depend on each other in a cycle: ${pending}")
    endif()
  endwhile()
  set(RELIEF_CONFIG_COMPONENTS "${ordered}")
  set(RELIEF_CONFIG_COMPONENT_DATA "")
  foreach(c IN LISTS ordered)
    get_property(deps GLOBAL PROPERTY RELIEF_COMPONENT_${c}_DEPS)
    get_property(packages GLOBAL PROPERTY RELIEF_COMPONENT_${c}_PACKAGES)
    string(APPEND RELIEF_CONFIG_COMPONENT_DATA
      "set(_Relief_${c}_deps \"${deps}\")\n"
      "set(_Relief_${c}_packages \"${packages}\")\n")
  endforeach()
  set(RELIEF_CONFIG_DISABLED "")
  foreach(entry IN LISTS ARG_DISABLED_COMPONENTS)
    string(FIND "${entry}" "=" eq)
    string(SUBSTRING "${entry}" 0 ${eq} c)
    math(EXPR start "${eq} + 1")
    string(SUBSTRING "${entry}" ${start} -1 why)
    list(APPEND RELIEF_CONFIG_DISABLED ${c})
    string(APPEND RELIEF_CONFIG_COMPONENT_DATA
      "set(_Relief_${c}_disabled \"${why}\")\n")
  endforeach()
  configure_package_config_file(
    ${PROJECT_SOURCE_DIR}/cmake/ReliefConfig.cmake.in
    ${PROJECT_BINARY_DIR}/cmake/ReliefConfig.cmake
    INSTALL_DESTINATION ${RELIEF_INSTALL_CMAKEDIR})
  write_basic_package_version_file(
    ${PROJECT_BINARY_DIR}/cmake/ReliefConfigVersion.cmake
    VERSION ${PROJECT_VERSION}
    COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/cmake/ReliefConfig.cmake
                ${PROJECT_BINARY_DIR}/cmake/ReliefConfigVersion.cmake
    DESTINATION ${RELIEF_INSTALL_CMAKEDIR})
endfunction()
