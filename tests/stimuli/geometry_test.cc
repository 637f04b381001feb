// The geometry pass's AVX-512 trace of spheres, cylinders, planes (off the
// plane contract) and tori, in both texture mappings, and its AVX-512 depth
// test and attributes of meshes, against the scalar code (docs/PERFORMANCE.md
// "Geometry at kernel speed"): the same samples hit, with the same texel and
// the same normal bits, and the same spans and coverage, over cameras,
// rotations, sizes, supersampling, texture scales and offsets. And the mesh
// rasterizer's order: the first of equal depths wins, in the mesh's order,
// across its bands of rows.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "relief/stimuli/builtin_meshes.h"
#include "relief/stimuli/mesh.h"
#include "relief/stimuli/scene.h"
#include "stimuli/internal/geometry.h"
#include "stimuli/internal/kernels.h"
#include "tests/stimuli/gbuffer_compare.h"

namespace relief::stimuli {
namespace {

using internal::GBuffer;
using internal::Isa;

std::shared_ptr<const GBuffer> Build(const SceneOptions& scene, Isa isa,
                                     const Mesh* mesh = nullptr) {
  return testing::BuildOn(isa, scene, 256, 128, mesh);
}

// Every hit sample (in a span) equal, bit for bit, and the coverage.
void ExpectSame(const GBuffer& a, const GBuffer& b, const std::string& what) {
  const std::string difference = testing::GBufferDifference(a, b);
  ASSERT_TRUE(difference.empty()) << what << ": " << difference;
}

TEST(GeometryTest, VectorTraceEqualsScalarTrace) {
  if (internal::BestIsa() != Isa::kAvx512) {
    GTEST_SKIP() << "no AVX-512 on this CPU: only the scalar trace runs";
  }
  int scenes = 0;
  for (ObjectKind object : {ObjectKind::kSphere, ObjectKind::kCylinder,
                            ObjectKind::kPlane, ObjectKind::kTorus}) {
    for (CameraKind camera :
         {CameraKind::kOrthographic, CameraKind::kPerspective}) {
      for (const double rx : {0.0, 25.0, 90.0, -130.0}) {
        for (const double ry : {0.0, 40.0, 180.0}) {
          for (const int ss : {1, 3}) {
            for (Mapping mapping : {Mapping::kOrthographic, Mapping::kUv}) {
              SceneOptions scene;
              scene.object = object;
              scene.mapping = mapping;
              scene.camera = camera;
              scene.rotate_x_deg = rx;
              scene.rotate_y_deg = ry;
              scene.supersample = ss;
              // Odd sizes: rows that end inside a vector.
              scene.width = 61 + int(rx == 25.0) * 40;
              scene.height = 47 + int(ry == 40.0) * 13;
              scene.texture_scale = ry == 180.0 ? 2.5 : ry == 40.0 ? 0.3 : 1.0;
              scene.offset_x = rx == 90.0 ? 17.25 : 0.0;
              scene.offset_y = rx == -130.0 ? -3.5 : 0.0;
              std::string why;
              ASSERT_TRUE(scene.IsValid(&why)) << why;
              const std::string what =
                  std::to_string(int(object)) + "/" +
                  std::to_string(int(camera)) + " rx " + std::to_string(rx) +
                  " ry " + std::to_string(ry) + " ss " + std::to_string(ss) +
                  " mapping " + std::to_string(int(mapping));
              const auto vector = Build(scene, Isa::kAvx512);
              const auto scalar = Build(scene, Isa::kScalar);
              // A plane turned by 90 degrees is seen edge on by the
              // orthographic camera: no sample hits it (|d.z| < 1e-15 in both
              // traces).
              const bool edge_on = object == ObjectKind::kPlane && rx == 90.0 &&
                                   camera == CameraKind::kOrthographic;
              ASSERT_EQ(vector->spans.empty(), edge_on) << what;
              ExpectSame(*vector, *scalar, what);
              ++scenes;
            }
          }
        }
      }
    }
  }
  EXPECT_EQ(scenes, 384);
}

TEST(GeometryTest, VectorRasterEqualsScalarRaster) {
  if (internal::BestIsa() != Isa::kAvx512) {
    GTEST_SKIP() << "no AVX-512 on this CPU: only the scalar test runs";
  }
  std::string error;
  const auto knot = BuiltinMesh("knot", &error);
  ASSERT_TRUE(knot) << error;
  int scenes = 0;
  for (CameraKind camera :
       {CameraKind::kOrthographic, CameraKind::kPerspective}) {
    for (const double rx : {0.0, 25.0, -130.0}) {
      for (const double ry : {0.0, 40.0}) {
        for (const int ss : {1, 3}) {
          for (Mapping mapping : {Mapping::kOrthographic, Mapping::kUv}) {
            SceneOptions scene;
            scene.object = ObjectKind::kMesh;
            scene.mesh_path = "knot";
            scene.camera = camera;
            scene.fov_deg = rx == 25.0 ? 70.0 : 30.0;
            scene.rotate_x_deg = rx;
            scene.rotate_y_deg = ry;
            scene.supersample = ss;
            scene.mapping = mapping;
            scene.texture_scale = ry == 40.0 ? 0.3 : rx == -130.0 ? 2.5 : 1.0;
            scene.offset_x = rx == 25.0 ? 17.25 : 0.0;
            scene.offset_y = ss == 3 ? -3.5 : 0.0;
            scene.width = 61 + int(rx == 25.0) * 40;
            scene.height = 47 + int(ry == 40.0) * 13;
            const std::string what =
                std::to_string(int(camera)) + " rx " + std::to_string(rx) +
                " ry " + std::to_string(ry) + " ss " + std::to_string(ss) +
                " mapping " + std::to_string(int(mapping));
            const auto vector = Build(scene, Isa::kAvx512, knot.get());
            const auto scalar = Build(scene, Isa::kScalar, knot.get());
            ASSERT_FALSE(vector->spans.empty()) << what;
            ExpectSame(*vector, *scalar, what);
            ++scenes;
          }
        }
      }
    }
  }
  EXPECT_EQ(scenes, 48);
}

// A square facing the camera drawn twice, as the same two triangles with
// a uv of each copy's own, and a smaller square nearer the camera drawn
// last. Each sample shows the nearest triangle and, of equal depths, the
// first in the mesh's order (the copies' weights and depths are the same
// bits), in every band of rows, on every ISA, with and without the bands'
// lists of triangles.
TEST(GeometryTest, MeshNearestThenFirstOfEqualDepthsWins) {
  // Texel columns 40, 200 and 120 of the 256 x 128 texture Build uses, at
  // their centres, all in row 63.
  constexpr float kV = (64 + 0.5f) / 128;
  auto u_of = [](int column) { return (column + 0.5f) / 256; };
  auto texel = [](int column) { return uint32_t(63 * 256 + column); };
  auto square = [&](Mesh* m, float half, float z, int column) {
    const uint32_t base = uint32_t(m->positions.size());
    for (const auto& [x, y] : {std::pair{-half, -half},
                               {half, -half},
                               {half, half},
                               {-half, half}}) {
      m->positions.push_back({x, y, z});
      m->normals.push_back({0.0f, 0.0f, 1.0f});
      m->uvs.push_back({u_of(column), kV});
    }
    for (uint32_t k : {0u, 1u, 2u, 0u, 2u, 3u}) m->indices.push_back(base + k);
  };
  SceneOptions scene;
  scene.object = ObjectKind::kMesh;
  scene.mesh_path = "squares";
  scene.mapping = Mapping::kUv;
  // 64 x 64: four bands of rows, each with its list of triangles; 512 x
  // 512: 32 bands, where the lists would be longer than the mesh, so that
  // each band goes through every triangle.
  for (const int n : {64, 512}) {
    scene.width = n;
    scene.height = n;
    for (Isa isa : {Isa::kScalar, Isa::kAvx512}) {
      if (isa == Isa::kAvx512 && internal::BestIsa() != Isa::kAvx512) continue;
      for (const int first : {40, 200}) {
        Mesh m;
        square(&m, 0.8f, 0.0f, first);
        square(&m, 0.8f, 0.0f, first == 40 ? 200 : 40);
        square(&m, 0.3f, 0.1f, 120);
        const auto g = Build(scene, isa, &m);
        size_t near = 0, far = 0;
        for (const internal::Span& span : g->spans) {
          for (int i = 0; i < span.count; ++i) {
            // The sample's point on the z = 0 plane, in object units.
            const double x = (span.x0 + i + 0.5) / n * 2 - 1;
            const double y = 1 - (span.row + 0.5) / n * 2;
            const uint32_t t = g->texel[span.first + size_t(i)];
            const std::string at = std::to_string(n) + " isa " +
                                   std::to_string(int(isa)) + " sample " +
                                   std::to_string(span.x0 + i) + "," +
                                   std::to_string(span.row);
            if (std::abs(x) < 0.25 && std::abs(y) < 0.25) {
              ASSERT_EQ(t, texel(120)) << at;
              ++near;
            } else if (std::abs(x) > 0.35 || std::abs(y) > 0.35) {
              ASSERT_EQ(t, texel(first)) << at;
              ++far;
            }
          }
        }
        EXPECT_GT(near, size_t(n) * n / 20);
        EXPECT_GT(far, size_t(n) * n / 3);
      }
    }
  }
}

}  // namespace
}  // namespace relief::stimuli
