# relief::protocols — protocol schema and parser, trial lists, adaptive
# procedures, data logs, the session engine and simulated observers.
relief_add_library(relief_protocols relief::protocols
  SOURCES
    data_log.cc
    internal/durable_file.cc
    internal/schema_reader.cc
    internal/sha256.cc
    internal/text.cc
    observers.cc
    procedures.cc
    protocol.cc
    session.cc
    simulate.cc
    stimulus_spec.cc
    trial_list.cc
  DEPS
    relief::analysis
  PRIVATE_DEPS
    tomlplusplus::tomlplusplus
    nlohmann_json::nlohmann_json
)
