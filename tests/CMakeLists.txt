# One subfolder per library; each registers its tests with relief_add_test.
add_subdirectory(base)
add_subdirectory(stimuli)
add_subdirectory(e2e)
add_subdirectory(analysis)
add_subdirectory(protocols)
add_subdirectory(stimuli_cmd)
add_subdirectory(gl)
add_subdirectory(run)
add_subdirectory(stress)
# The installed tree and the Python module (release tree only: labelled
# no-sanitizer).
add_subdirectory(install)
if(RELIEF_PYTHON)
  add_subdirectory(python)
endif()
