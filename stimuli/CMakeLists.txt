relief_add_library(relief_stimuli relief::stimuli
  SOURCES
    builtin_meshes.cc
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
    internal/kernels_avx2.cc
    internal/text.cc
  DEPS
    glm::glm
  PRIVATE_DEPS
    PkgConfig::OIIO
    TBB::tbb
    tinyobjloader::tinyobjloader
)
# The scalar kernels keep IEEE semantics but need no errno; the AVX2 kernels
# are compiled for AVX2 + FMA and only run after a runtime CPU check.
set_source_files_properties(internal/kernels.cc PROPERTIES
  COMPILE_OPTIONS "-fno-math-errno")
set_source_files_properties(internal/kernels_avx2.cc PROPERTIES
  COMPILE_OPTIONS "-mavx2;-mfma;-fno-math-errno")
