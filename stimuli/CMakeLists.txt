relief_add_library(relief_stimuli relief::stimuli
  SOURCES
    builtin_textures.cc
    image_io.cc
    mesh.cc
    random_field.cc
    renderer.cc
    scene.cc
    shading.cc
    statistics.cc
    tables.cc
    texture.cc
    internal/geometry.cc
    internal/kernels.cc
    internal/text.cc
  DEPS
    glm::glm
  PRIVATE_DEPS
    PkgConfig::OIIO
    TBB::tbb
    tinyobjloader::tinyobjloader
)
# The kernels vectorize sqrt only without errno semantics.
set_source_files_properties(internal/kernels.cc PROPERTIES
  COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
