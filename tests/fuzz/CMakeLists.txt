# libFuzzer targets (docs/PERFORMANCE.md "Fuzzing"), built only in the
# clang tree of scripts/fuzz.sh (-DRELIEF_FUZZ=ON), which builds nothing
# else but the libraries they need. Seed corpora: corpus/<target>/.
function(relief_add_fuzzer name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    RELIEF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  relief_set_warnings(${name})
endfunction()

relief_add_fuzzer(protocol_fuzzer relief::protocols)
relief_add_fuzzer(trial_log_fuzzer relief::protocols)
relief_add_fuzzer(table_fuzzer relief::analysis)
relief_add_fuzzer(image_fuzzer relief::stimuli)
relief_add_fuzzer(obj_fuzzer relief::stimuli)
