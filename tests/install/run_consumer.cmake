# cmake -P script of install_consumer_test (tests/install/CMakeLists.txt).
# Each step fails the test with what went wrong.
function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err WORKING_DIRECTORY ${WORK_DIR})
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
endfunction()

function(require path)
  if(NOT EXISTS ${PREFIX}/${path})
    message(FATAL_ERROR "not installed: ${path}")
  endif()
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
set(PREFIX ${WORK_DIR}/prefix)
# Nothing of the build tree may be found through the environment.
unset(ENV{LD_LIBRARY_PATH})
unset(ENV{PYTHONPATH})
unset(ENV{CMAKE_PREFIX_PATH})

run("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${PREFIX})

# The layout: executable, versioned libraries, public headers only, the
# package files.
require(bin/relief)
set(components base stimuli protocols analysis)
if(WITH_GL)
  list(APPEND components stimuli_gl)
endif()
foreach(c IN LISTS components)
  file(GLOB versioned ${PREFIX}/${LIBDIR}/librelief_${c}.so.*.*.*)
  if(NOT versioned)
    message(FATAL_ERROR "no versioned librelief_${c}.so.X.Y.Z in ${LIBDIR}")
  endif()
  require(${LIBDIR}/librelief_${c}.so)
  require(${LIBDIR}/cmake/Relief/Relief-${c}-targets.cmake)
endforeach()
require(${LIBDIR}/cmake/Relief/ReliefConfig.cmake)
require(${LIBDIR}/cmake/Relief/ReliefConfigVersion.cmake)
require(include/relief/analysis/analyse.h)
require(include/relief/stimuli/renderer.h)
require(include/relief/base/status.h)
file(GLOB_RECURSE internal ${PREFIX}/include/*/internal/*)
if(internal)
  message(FATAL_ERROR "internal headers installed: ${internal}")
endif()
run("readelf" readelf -d ${PREFIX}/${LIBDIR}/librelief_analysis.so)
if(NOT run_output MATCHES "SONAME\\)[^\n]*librelief_analysis\\.so\\.[0-9]+\\.[0-9]+\\]")
  message(FATAL_ERROR "librelief_analysis.so has no versioned SONAME:\n${run_output}")
endif()

# The installed executable runs from the prefix alone (RUNPATH).
run("installed relief --version" ${PREFIX}/bin/relief --version)
run("installed relief render"
    ${PREFIX}/bin/relief render --texture builtin:plaster --size 32x32
    --object sphere --out ${WORK_DIR}/sphere.png)

# A consumer project asking for analysis and stimuli: configured, built,
# run.
run("consumer configure" ${CMAKE_COMMAND} -S ${CONSUMER_DIR}
    -B ${WORK_DIR}/consumer -G ${GENERATOR} -DCMAKE_CXX_COMPILER=${CXX}
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${PREFIX})
run("consumer build" ${CMAKE_COMMAND} --build ${WORK_DIR}/consumer -j 2)
run("fit_consumer" ${WORK_DIR}/consumer/fit_consumer)
message(STATUS "fit_consumer: ${run_output}")
run("render_consumer" ${WORK_DIR}/consumer/render_consumer)
message(STATUS "render_consumer: ${run_output}")

# analysis alone: no glm, GL, window system or image library looked for
# (the consumer checks what was loaded; glm is made unfindable).
run("analysis-only configure" ${CMAKE_COMMAND} -S ${CONSUMER_DIR}
    -B ${WORK_DIR}/analysis-only -G ${GENERATOR} -DCMAKE_CXX_COMPILER=${CXX}
    -DCMAKE_PREFIX_PATH=${PREFIX} -DRELIEF_CONSUMER_COMPONENTS=analysis
    -DCMAKE_DISABLE_FIND_PACKAGE_glm=ON)

# A component that is not there is an error that names it.
execute_process(COMMAND ${CMAKE_COMMAND} -S ${CONSUMER_DIR}
    -B ${WORK_DIR}/missing -G ${GENERATOR} -DCMAKE_CXX_COMPILER=${CXX}
    -DCMAKE_PREFIX_PATH=${PREFIX} -DRELIEF_CONSUMER_COMPONENTS=nosuch
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "Relief component 'nosuch'")
  message(FATAL_ERROR "an unknown component was not refused:\n${out}\n${err}")
endif()

# The installed Python module, imported from outside the repository.
if(PYTHON)
  set(ENV{PYTHONPATH} ${PREFIX}/${PYTHON_DIR})
  run("installed Python module" ${PYTHON} -c [=[
import relief, sys
assert relief.__file__.startswith(sys.argv[1]), relief.__file__
image, mask = relief.render("builtin:plaster", mode="diffuse", size=(24, 16))
assert image.shape == (16, 24) and mask.all()
print("python", relief.__version__, image.dtype, float(image.mean()))
]=] ${PREFIX})
  message(STATUS "${run_output}")
endif()
