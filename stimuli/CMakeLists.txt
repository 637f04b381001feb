# PNG files without OpenImageIO (docs/STIMULI.md, "Image files").
pkg_check_modules(SPNG REQUIRED IMPORTED_TARGET GLOBAL spng)
pkg_check_modules(DEFLATE REQUIRED IMPORTED_TARGET GLOBAL libdeflate)
# ISA-L's igzip: the default PNG level's compressor.
pkg_check_modules(ISAL REQUIRED IMPORTED_TARGET GLOBAL libisal)

relief_add_library(relief_stimuli relief::stimuli
  SOURCES
    builtin_meshes.cc
    builtin_textures.cc
    caches.cc
    calibration.cc
    image_encoding.cc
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
    internal/geometry_avx512.cc
    internal/image_headers.cc
    internal/image_module.cc
    internal/kernels.cc
    internal/kernels_avx2.cc
    internal/kernels_avx512.cc
    internal/png_codec.cc
    internal/png_fast_decode.cc
    internal/quantize_avx512.cc
    internal/shadow.cc
    internal/statistics_avx512.cc
  DEPS
    relief::base
    glm::glm
  PRIVATE_DEPS
    PkgConfig::SPNG
    PkgConfig::DEFLATE
    PkgConfig::ISAL
    ${CMAKE_DL_LIBS}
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
  "-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl;-mavx2;-mfma;-mf16c;-fno-math-errno;$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>")
set_source_files_properties(internal/quantize_avx512.cc PROPERTIES
  COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512vl;$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>")
# The analytic trace of spheres and cylinders: the same bits as the scalar
# code (geometry.cc), so no fused multiply-add either.
set_source_files_properties(internal/geometry_avx512.cc PROPERTIES
  COMPILE_OPTIONS
  "-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl;-ffp-contract=off;-fno-math-errno;$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>")
# The statistics passes: the same bits as the scalar ones, so no fused
# multiply-add (AVX-512F has it; -ffp-contract=off keeps a * b + c two
# roundings).
set_source_files_properties(internal/statistics_avx512.cc PROPERTIES
  COMPILE_OPTIONS
  "-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl;-ffp-contract=off;-fno-math-errno;$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>")
# (GCC 12's AVX-512 intrinsic headers start from _mm512_undefined_ps(), which
# -Wmaybe-uninitialized flags falsely in every caller.)

# Image files (docs/STIMULI.md, "Image files"): PNG (libspng, libdeflate) and
# PGM/PPM in the library; every other format through OpenImageIO in
# relief_image_oiio.so, a module loaded with dlopen when such a file is met,
# so that nothing else pays for OpenImageIO's start-up. The module links
# nothing of Relief's (a C interface, internal/image_module_abi.h).
add_library(relief_image_oiio MODULE image_oiio_module.cc)
set_target_properties(relief_image_oiio PROPERTIES PREFIX ""
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/relief
  CXX_VISIBILITY_PRESET hidden)
target_include_directories(relief_image_oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(relief_image_oiio PRIVATE PkgConfig::OIIO)
relief_set_warnings(relief_image_oiio)
if(RELIEF_FUZZ)
  # A crash inside the image library must reach the fuzzer's log.
  target_compile_definitions(relief_image_oiio PRIVATE RELIEF_KEEP_STDERR)
endif()
add_dependencies(relief_stimuli relief_image_oiio)
# Where internal/image_module.cc looks for it: this build tree's module
# (used when the running binary lies in this tree), then the install
# layout <libdir>/relief/.
include(GNUInstallDirs)
set_source_files_properties(internal/image_module.cc PROPERTIES
  COMPILE_DEFINITIONS
  "RELIEF_IMAGE_MODULE_BUILD_PATH=\"$<TARGET_FILE:relief_image_oiio>\";RELIEF_BUILD_TREE=\"${PROJECT_BINARY_DIR}\";RELIEF_INSTALL_LIBDIR=\"${CMAKE_INSTALL_LIBDIR}\";RELIEF_INSTALL_FULL_LIBDIR=\"${CMAKE_INSTALL_FULL_LIBDIR}\"")
