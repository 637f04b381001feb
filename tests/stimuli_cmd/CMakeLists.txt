# `relief stimuli` end to end through the executable: skip what is done,
# shards and merge, equality with `relief render`, interruptions, bad input,
# the progress bar, and the contrast observer of `relief simulate`.
relief_add_test(stimuli_cmd_cli_test
  SOURCES cli_test.cc ${PROJECT_SOURCE_DIR}/app/progress.cc
  LIBS relief::protocols relief::stimuli relief_test_util
  LABELS stimuli_cmd
  TIMEOUT 600
)
add_dependencies(stimuli_cmd_cli_test relief)

# `relief stimuli --export psychopy|jspsych` through the executable; the
# conditions files are read back as PsychoPy's loop reads them (pandas).
relief_add_test(stimuli_cmd_export_test
  SOURCES export_test.cc
  LIBS relief::protocols nlohmann_json::nlohmann_json PkgConfig::DEFLATE
       relief_test_util
  LABELS stimuli_cmd
  TIMEOUT 300
)
add_dependencies(stimuli_cmd_export_test relief)

# The README's rendering examples as written, and the built-in textures
# named by every texture flag's help and error.
relief_add_test(stimuli_cmd_readme_test
  SOURCES readme_test.cc
  LIBS relief::stimuli relief::base relief_test_util
  LABELS stimuli_cmd
  TIMEOUT 300
)
add_dependencies(stimuli_cmd_readme_test relief)
