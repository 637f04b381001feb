// libFuzzer target: the OBJ reader (stimuli::LoadObjMesh) on any bytes. A
// mesh that loads has whole triangles, indices within its vertices, finite
// positions within the radius it is scaled to, unit normals and finite UVs;
// a refusal is one line that names the file. Where the CPU has AVX-512, the
// mesh is then rasterized at a small size by the vector and by the scalar
// geometry code, which must give the same spans, texels, normal bits and
// coverage (docs/PERFORMANCE.md "Geometry at kernel speed").
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "relief/stimuli/mesh.h"
#include "relief/stimuli/scene.h"
#include "stimuli/internal/kernels.h"
#include "tests/fuzz/fuzz_util.h"
#include "tests/stimuli/gbuffer_compare.h"

namespace {

using relief::stimuli::internal::Isa;

void RasterizeBothWays(const relief::stimuli::Mesh& mesh, size_t seed) {
  using relief::fuzz::Fail;
  using relief::stimuli::CameraKind;
  using relief::stimuli::Mapping;
  if (relief::stimuli::internal::BestIsa() != Isa::kAvx512) return;
  relief::stimuli::SceneOptions scene;
  scene.object = relief::stimuli::ObjectKind::kMesh;
  scene.mesh_path = "fuzzed";
  scene.width = 37;
  scene.height = 29;
  scene.camera =
      seed % 2 ? CameraKind::kPerspective : CameraKind::kOrthographic;
  scene.mapping = seed % 3 ? Mapping::kOrthographic : Mapping::kUv;
  scene.rotate_x_deg = 35;
  scene.rotate_y_deg = -20;
  const auto a = relief::testing::BuildOn(Isa::kAvx512, scene, 64, 32, &mesh);
  const auto b = relief::testing::BuildOn(Isa::kScalar, scene, 64, 32, &mesh);
  const std::string difference = relief::testing::GBufferDifference(*a, *b);
  if (!difference.empty()) {
    Fail("vector and scalar geometry differ: " + difference);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using relief::fuzz::Fail;
  const std::string path = relief::fuzz::WriteInput(data, size, "mesh.obj");
  std::string error;
  // A small triangle limit keeps every input's memory small.
  const auto mesh =
      relief::stimuli::LoadObjMesh(path, &error, 100000, /*use_cache=*/false);
  if (!mesh) {
    if (error.empty()) Fail("refused without a reason");
    if (error.find('\n') != std::string::npos) Fail("not one line: " + error);
    if (error.rfind(path, 0) != 0) Fail("does not name the file: " + error);
    return 0;
  }
  const size_t n = mesh->positions.size();
  if (mesh->indices.empty() || mesh->indices.size() % 3 != 0) {
    Fail("indices are not whole triangles");
  }
  if (mesh->normals.size() != n || mesh->uvs.size() != n) {
    Fail("attributes do not match the positions");
  }
  for (uint32_t i : mesh->indices) {
    if (i >= n) Fail("an index beyond the vertices");
  }
  for (size_t i = 0; i < n; ++i) {
    const auto& p = mesh->positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) ||
        std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z) > 0.9f * 1.001f) {
      Fail("a position is not finite or outside radius 0.9");
    }
    const auto& q = mesh->normals[i];
    const float len = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
    if (!(std::abs(len - 1) < 1e-3f)) Fail("a normal is not unit length");
    if (!std::isfinite(mesh->uvs[i].x) || !std::isfinite(mesh->uvs[i].y)) {
      Fail("a UV is not finite");
    }
  }
  RasterizeBothWays(*mesh, size);
  return 0;
}
