// The geometry pass's AVX-512 trace of spheres, cylinders and planes (off
// the plane contract) against its
// scalar trace (docs/PERFORMANCE.md "Geometry at kernel speed"): the same
// samples hit, with the same texel and the same normal bits, and the same
// spans and coverage, over cameras, rotations, sizes, supersampling, texture
// scales and offsets.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "relief/stimuli/scene.h"
#include "stimuli/internal/geometry.h"
#include "stimuli/internal/kernels.h"

namespace relief::stimuli {
namespace {

using internal::GBuffer;
using internal::Isa;

std::shared_ptr<const GBuffer> Build(const SceneOptions& scene, Isa isa) {
  internal::SetActiveIsa(isa);
  auto g = internal::BuildGBuffer(scene, scene.width, scene.height, 256, 128,
                                  nullptr);
  internal::SetActiveIsa(Isa::kAvx512);
  return g;
}

// Every hit sample (in a span) equal, bit for bit.
void ExpectSame(const GBuffer& a, const GBuffer& b, const std::string& what) {
  ASSERT_EQ(a.spans.size(), b.spans.size()) << what;
  for (size_t k = 0; k < a.spans.size(); ++k) {
    const internal::Span& s = a.spans[k];
    const internal::Span& t = b.spans[k];
    ASSERT_TRUE(s.row == t.row && s.x0 == t.x0 && s.count == t.count &&
                s.first == t.first)
        << what << ": span " << k;
    for (size_t i = s.first; i < s.first + size_t(s.count); ++i) {
      ASSERT_EQ(a.texel[i], b.texel[i]) << what << ": sample " << i;
      ASSERT_EQ(std::memcmp(&a.nx[i], &b.nx[i], 4), 0) << what << ": " << i;
      ASSERT_EQ(std::memcmp(&a.ny[i], &b.ny[i], 4), 0) << what << ": " << i;
      ASSERT_EQ(std::memcmp(&a.nz[i], &b.nz[i], 4), 0) << what << ": " << i;
    }
  }
  ASSERT_EQ(a.coverage->fraction(), b.coverage->fraction()) << what;
  ASSERT_EQ(a.coverage->mask(), b.coverage->mask()) << what;
  ASSERT_EQ(a.coverage->object_pixels, b.coverage->object_pixels) << what;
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
            SceneOptions scene;
            scene.object = object;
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
                " ry " + std::to_string(ry) + " ss " + std::to_string(ss);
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
  EXPECT_EQ(scenes, 192);
}

}  // namespace
}  // namespace relief::stimuli
