relief_add_library(relief_stimuli relief::stimuli
  SOURCES
    version.cc
  DEPS
    glm::glm
)
