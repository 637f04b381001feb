# relief::protocols — protocol schema and parser, trial lists, adaptive
# procedures, data logs, the session engine, simulated observers, and the
# mapping of stimuli onto the renderer (relief::stimuli) with stimulus-set
# generation.
relief_add_library(relief_protocols relief::protocols
  SOURCES
    data_log.cc
    dataset.cc
    internal/schema_display.cc
    internal/schema_factors.cc
    internal/schema_intervals.cc
    internal/schema_parser.cc
    internal/schema_reader.cc
    internal/schema_session.cc
    internal/schema_staircase.cc
    internal/sha256.cc
    frame_record.cc
    observers.cc
    procedures.cc
    protocol.cc
    session.cc
    simulate.cc
    stimulus_export.cc
    stimulus_generate.cc
    stimulus_manifest.cc
    stimulus_render.cc
    stimulus_set.cc
    stimulus_spec.cc
    trial_list.cc
  DEPS
    relief::analysis
    relief::stimuli
  PRIVATE_DEPS
    OpenSSL::Crypto
    TBB::tbb
    tomlplusplus::tomlplusplus
    nlohmann_json::nlohmann_json
)
