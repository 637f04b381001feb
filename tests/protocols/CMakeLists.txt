# protocols tests: one file per library file it covers.
relief_add_test(protocols_test
  SOURCES
    data_log_test.cc
    dataset_test.cc
    frame_record_test.cc
    observers_test.cc
    procedures_test.cc
    protocol_test.cc
    session_test.cc
    stimulus_export_test.cc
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
# relief simulate files, SIGKILL at many moments and resume, two processes
# on one session. About 3 minutes on a loaded 2-core machine (each of its
# ~250 runs pays the executable's start-up).
relief_add_test(protocols_cli_test
  SOURCES cli_test.cc
  LIBS relief::protocols nlohmann_json::nlohmann_json relief_test_util
  LABELS protocols
  TIMEOUT 900
)
add_dependencies(protocols_cli_test relief)

# The official BIDS validator (scripts/setup.sh installs it in build/tools)
# on datasets of every design written through `relief simulate`. Fails when
# the validator is missing unless RELIEF_SKIP_BIDS_VALIDATOR=1. Once, in the
# release tree: the dataset code runs under the sanitizers in protocols_test.
relief_add_test(protocols_bids_validator_test
  SOURCES bids_validator_test.cc
  LIBS relief::protocols nlohmann_json::nlohmann_json relief_test_util
  LABELS protocols bids no-sanitizer
  TIMEOUT 300
)
add_dependencies(protocols_bids_validator_test relief)
