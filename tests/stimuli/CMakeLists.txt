add_library(relief_test_util STATIC test_util.cc process.cc)
target_link_libraries(relief_test_util PUBLIC PkgConfig::OIIO)
target_include_directories(relief_test_util PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(relief_test_util PUBLIC
  RELIEF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RELIEF_BINARY_DIR="${PROJECT_BINARY_DIR}")
relief_set_warnings(relief_test_util)

relief_add_test(stimuli_test
  SOURCES
    caches_test.cc
    geometry_test.cc
    mesh_test.cc
    renderer_test.cc
    shading_test.cc
    statistics_test.cc
    texture_test.cc
  LIBS relief::stimuli relief_test_util TBB::tbb
  FULL_LEAK_STACKS
)
target_compile_definitions(stimuli_test PRIVATE
  RELIEF_PLASTER_HASH=8022038156717293357ull)

relief_add_test(stimuli_cli_test
  SOURCES cli_test.cc
  LIBS relief::stimuli relief_test_util nlohmann_json::nlohmann_json
)
add_dependencies(stimuli_cli_test relief)

relief_add_test(reference_test
  SOURCES
    calibration_test.cc
    normal_map_test.cc
    reference_test.cc
    rough_surface_test.cc
  LIBS relief::stimuli
)
target_compile_definitions(reference_test PRIVATE
  RELIEF_GAUSSIAN_LOW_HASH=5363880494085683673ull
  RELIEF_GAUSSIAN_HIGH_HASH=13274174926724598419ull)

relief_add_test(reference_cli_test
  SOURCES reference_cli_test.cc
  LIBS relief::stimuli relief_test_util nlohmann_json::nlohmann_json
)
add_dependencies(reference_cli_test relief)

# Image files against OpenImageIO (which read every image before), the
# encoder, the memory budget and hostile headers.
relief_add_test(image_io_test
  SOURCES image_io_test.cc
  LIBS relief::stimuli relief_test_util PkgConfig::SPNG PkgConfig::DEFLATE
  FULL_LEAK_STACKS
)

# Images encoded for a display (--encode): decoded with their tags, read
# from the chunk bytes, they give the linear values; and through the
# executable.
relief_add_test(image_encoding_test
  SOURCES image_encoding_test.cc
  LIBS relief::stimuli relief_test_util PkgConfig::DEFLATE
       nlohmann_json::nlohmann_json
)
add_dependencies(image_encoding_test relief)
