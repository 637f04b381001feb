relief_add_library(relief_stimuli relief::stimuli
  SOURCES
    builtin_meshes.cc
    builtin_textures.cc
    calibration.cc
    image_io.cc
    mesh.cc
    random_field.cc
    reference.cc
    renderer.cc
    normal_map.cc
    rough_surface.cc
    scene.cc
    shading.cc
    statistics.cc
    tables.cc
    texture.cc
    internal/fft.cc
    internal/geometry.cc
    internal/kernels.cc
    internal/kernels_avx2.cc
    internal/kernels_avx512.cc
    internal/shadow.cc
    internal/statistics_avx512.cc
  DEPS
    relief::base
    glm::glm
  PRIVATE_DEPS
    PkgConfig::OIIO
    TBB::tbb
    tinyobjloader::tinyobjloader
)
# The scalar kernels keep IEEE semantics but need no errno; the AVX2 and
# AVX-512 kernels are compiled for their instruction sets and only run after
# a runtime CPU check (internal/kernels.cc).
set_source_files_properties(internal/kernels.cc PROPERTIES
  COMPILE_OPTIONS "-fno-math-errno")
set_source_files_properties(internal/kernels_avx2.cc PROPERTIES
  COMPILE_OPTIONS "-mavx2;-mfma;-mf16c;-fno-math-errno")
set_source_files_properties(internal/kernels_avx512.cc PROPERTIES
  COMPILE_OPTIONS
  "-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl;-mavx2;-mfma;-mf16c;-fno-math-errno;-Wno-maybe-uninitialized")
# The statistics passes: the same bits as the scalar ones, so no fused
# multiply-add (AVX-512F has it; -ffp-contract=off keeps a * b + c two
# roundings).
set_source_files_properties(internal/statistics_avx512.cc PROPERTIES
  COMPILE_OPTIONS
  "-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl;-ffp-contract=off;-fno-math-errno;-Wno-maybe-uninitialized")
# (GCC 12's AVX-512 intrinsic headers start from _mm512_undefined_ps(), which
# -Wmaybe-uninitialized flags falsely in every caller.)
