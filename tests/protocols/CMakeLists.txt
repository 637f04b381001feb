# protocols tests: one file per library file it covers.
relief_add_test(protocols_test
  SOURCES
    data_log_test.cc
    frame_record_test.cc
    observers_test.cc
    procedures_test.cc
    protocol_test.cc
    session_test.cc
    stimulus_manifest_test.cc
    stimulus_render_test.cc
    stimulus_set_test.cc
    stimulus_spec_test.cc
    trial_list_test.cc
  LIBS relief::protocols nlohmann_json::nlohmann_json
  LABELS protocols
  TIMEOUT 300
)

# End to end through the `relief` executable: protocol check exit codes,
# relief simulate files, SIGKILL at many moments and resume.
relief_add_test(protocols_cli_test
  SOURCES cli_test.cc
  LIBS relief::protocols nlohmann_json::nlohmann_json
  LABELS protocols
  TIMEOUT 300
)
add_dependencies(protocols_cli_test relief)
