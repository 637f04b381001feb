# The Python module's tests (pytest, Debian's python3-pytest): every public
# function of `relief`, against the commands where they do the same job,
# and the example of docs/PYTHON.md. Release tree only (no-sanitizer: the
# interpreter is not built with the sanitizers).
if(RELIEF_SANITIZE)
  return()
endif()
add_test(NAME python_test
  COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
          ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python_test PROPERTIES
  LABELS "no-sanitizer;python" TIMEOUT 300
  ENVIRONMENT "PYTHONPATH=${RELIEF_PYTHON_BUILD_DIR};PYTHONDONTWRITEBYTECODE=1;RELIEF_BINARY_DIR=${PROJECT_BINARY_DIR};RELIEF_SOURCE_DIR=${PROJECT_SOURCE_DIR};MPLBACKEND=Agg")
