# The installed tree, used as another project would use it: `cmake
# --install` into a temporary prefix, then the consumer project of
# consumer/ configured, built (-j2) and run against it, the installed
# relief run, and the installed Python module imported from outside the
# repository (run_consumer.cmake). Release tree only (no-sanitizer).
if(NOT RELIEF_SHARED OR RELIEF_SANITIZE)
  return()
endif()
set(relief_install_python "")
if(RELIEF_PYTHON)
  set(relief_install_python ${Python3_EXECUTABLE})
endif()
add_test(NAME install_consumer_test
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
    -DGENERATOR=${CMAKE_GENERATOR}
    -DCXX=${CMAKE_CXX_COMPILER}
    -DLIBDIR=${CMAKE_INSTALL_LIBDIR}
    -DPYTHON=${relief_install_python}
    -DPYTHON_DIR=${RELIEF_PYTHON_INSTALL_DIR}
    -DWITH_GL=${RELIEF_WITH_GL}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(install_consumer_test PROPERTIES
  LABELS "no-sanitizer;install" TIMEOUT 300)
